"""One received pose into the views of its receivers: the hot path of every runtime (a pose reaches each of its
sender's hosted swarm-mates; docs/BENCHMARKS.md). The checks and the scalar fields are per receiver; the edges, their
times, the dead reckoning and the latency watches are rows of the swarm's `SwarmRows`, updated in one array operation
for all receivers. `FlsCore.handle` of a single pose goes through the same code with one receiver."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from agent.core.states import IN_SHOW
from agent.events import Action, StartTimer
from agent.protocol import Pose
from agent.rules.latency_debounce import saw_rows
from agent.rules.parent_flight import edge_with_parent_flight

if TYPE_CHECKING:
    from agent.core.fls import FlsCore

DEBOUNCE = "debounce"
LANDING_MARGIN_S = 0.02

# (when I expect the sender to land, its announced move as an array, when it lands on the sender's clock)
PoseNews = tuple[float, np.ndarray | None, float]


class PoseDelivery:
    """Pose `msg` received at `now`, with `news` (what depends on the message only, `FlsCore._pose_news`)."""

    def __init__(self, now: float, msg: Pose, news: PoseNews) -> None:
        self.now, self.msg, self.news = now, msg, news

    def to(self, cores: list[FlsCore], indices: list[int]) -> list[tuple[int, list[Action]]]:
        """Deliver to `cores` (all with rows in one `SwarmRows`, so of one swarm); returns (index, actions) for those
        with actions, `indices` giving each core's index."""
        now, msg = self.now, self.msg
        landing, shift, landed = self.news
        tree = cores[0].tree
        k = tree.index.get(msg.src)
        if k is None:
            return []  # not of this swarm
        epoch, seq, rel, motion = msg.epoch, msg.seq, msg.rel, msg.motion
        at = now if msg.at is None else msg.at
        latency_sample = msg.at is not None and msg.resent == 0
        from_root = k == tree.root
        sighted = set(msg.sighted_fids) if msg.sighted_fids else None
        up = int(tree.parent[k])
        taken: list[int] = []  # rows of the receivers that take the pose
        plain: list[int] = []  # ... whose copy of k's edge is the reported one
        watching: list[int] = []  # ... whose latency watch it feeds
        debounced: list[tuple[int, FlsCore]] = []
        for i, core in zip(indices, cores, strict=True):
            if not core.tree_rule:  # the reference only needs to know who was heard
                core._mark_heard(msg)
                continue
            if msg.sid != core.sid or k == core.me or epoch < core.epoch or seq <= core.mate_seq[k]:
                continue  # not of my swarm, stale, or a copy (rule "retries") of what I heard
            core.mate_seq[k] = seq
            if epoch > core.epoch:  # we missed our primary's FOLLOW; start this epoch's tree afresh
                core._new_epoch(epoch)
            view = core.view
            view.heard[k] = True
            view.corrections[k] = msg.correction_m
            view.astray_mates[k] = msg.astray
            view.derived[k] = msg.derived
            if from_root:
                core.find_fid = msg.looking_for
                core.find_asked = core.find_asked or msg.looking_for >= 0
            if sighted is not None:
                anchor = core.assignment.anchor if core.is_primary else -1
                if core.fid in sighted or (anchor >= 0 and anchor in sighted):
                    mine_valid = not core.moving and now >= core.landed_at + LANDING_MARGIN_S
                    core.sightings.take(now, k, msg, core.fid, mine_valid, anchor)
            if rel is None:
                view.known[k] = False
            else:
                view.known[k] = True
                # Rule "edge before the parent's flight" (agent.rules.parent_flight): the edge's own time, not its
                # arrival, says whether it was measured before the parent landed.
                if core.config.parent_flight and up >= 0 and ((up == core.me and core.moving)
                                                              or at < view.landed[up] + LANDING_MARGIN_S):
                    view.rel[k] = edge_with_parent_flight(rel, view.motion[up])
                else:
                    plain.append(view.row)
            view.motion[k] = motion
            if motion is not None:
                sightings = core.sightings
                if sightings.of_me or sightings.of_anchor:
                    sightings.follow_move(k, shift)
                view.landing[k] = landing
            else:
                view.landing[k] = 0.0
            taken.append(view.row)
            if latency_sample and core.watches_latency:  # only the two latency rules read the watch
                watching.append(view.row)
            if core.relocalizes and not core.debounce_armed and core.phase in IN_SHOW:
                core.debounce_armed = True
                debounced.append((i, core))
        if not taken:
            return []
        rows = cores[0].view.rows
        which = np.array(taken)
        if rel is not None:
            if plain:
                rows.rel[plain if len(plain) < len(taken) else which, k] = rel
            rows.measured_at[which, k] = at
        if motion is not None:
            rows.dead_reckon(which, k, shift, landed)
            rows.landed[which, k] = landed
        else:
            rows.landed[which, k] = 0.0
        if watching:
            saw_rows(rows.latency, which if len(watching) == len(taken) else np.array(watching), k, msg.at, now)
        return [(i, [StartTimer(DEBOUNCE, core.latency.debounce_s(core.config.debounce_s,
                                                                  core.config.debounce_per_latency))])
                for i, core in debounced]
