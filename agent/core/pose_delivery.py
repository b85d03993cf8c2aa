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
from agent.vectors import Vec

if TYPE_CHECKING:
    from agent.core.fls import FlsCore
    from agent.core.swarm_view import SwarmRows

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
        first = cores[0]
        k = first.tree.index.get(msg.src)
        if k is None or msg.sid != first.sid:
            return []  # not of this swarm
        if not first.tree_rule:  # the reference only needs to know who was heard
            for core in cores:
                core._mark_heard(msg)
            return []
        rows = first.view.rows
        epoch, seq, rel, motion = msg.epoch, msg.seq, msg.rel, msg.motion
        every = np.array([core.view.row for core in cores])
        others = rows.member[every] != k
        again = rows.loss.saw(every[others], k, msg.nth, msg.resent)  # rule "heard loss"
        if again.size:  # k started again (a new core): its seq too begins anew
            rows.mate_seq[again, k] = -1
        epochs = rows.epoch[every]
        # Not from myself, not stale, not a copy (rule "retries") of what I heard.
        takes = others & (epochs <= epoch) & (rows.mate_seq[every, k] < seq)
        if not takes.any():
            return []
        for i in np.flatnonzero(takes & (epochs < epoch)).tolist():
            cores[i]._new_epoch(epoch)  # we missed our primary's FOLLOW; start this epoch's tree afresh
        positions = np.flatnonzero(takes)
        which = every[positions]
        landing, shift, landed = self.news
        rows.mate_seq[which, k] = seq
        rows.heard[which, k] = True
        rows.corrections[which, k] = msg.correction_m
        rows.astray_mates[which, k] = msg.astray
        rows.derived[which, k] = msg.derived
        rows.known[which, k] = rel is not None
        rows.landing[which, k] = landing if motion is not None else 0.0
        taking = [cores[i] for i in positions.tolist()]
        if k == first.tree.root:
            for core in taking:
                core.find_fid = msg.looking_for
                core.find_asked = core.find_asked or msg.looking_for >= 0
        if msg.sighted_fids:
            self._sightings(rows, k, cores, every, takes)
        at = now if msg.at is None else msg.at
        if rel is not None:
            self._edges(rows, k, which, taking, rel, at)
            rows.measured_at[which, k] = at
        rows.has_motion[which, k] = motion is not None
        if motion is not None:
            rows.motion[which, k] = motion
            for core in taking:
                sightings = core.sightings
                if sightings.of_me or sightings.of_anchor:
                    sightings.follow_move(k, shift)
            rows.dead_reckon(which, k, shift, landed)
            rows.landed[which, k] = landed
        else:
            rows.landed[which, k] = 0.0
        if msg.at is not None and msg.resent == 0:  # only first copies: a copy's delay includes its back-offs
            watching = [core.view.row for core in taking if core.watches_latency]  # only the latency rules read it
            if watching:
                saw_rows(rows.latency, which if len(watching) == len(which) else np.array(watching), k, msg.at, now)
        out: list[tuple[int, list[Action]]] = []
        for i, core in zip(positions.tolist(), taking, strict=True):
            if core.relocalizes and not core.debounce_armed and core.phase in IN_SHOW:
                core.debounce_armed = True
                c = core.config
                out.append((indices[i], [StartTimer(DEBOUNCE, core.latency.debounce_s(c.debounce_s,
                                                                                      c.debounce_per_latency))]))
        return out

    def _sightings(self, rows: SwarmRows, k: int, cores: list[FlsCore], every: np.ndarray, takes: np.ndarray) -> None:
        """Rule "seen by others": the receivers the pose's sightings concern (the sighted FLS itself, the primaries
        whose anchor it is) take them."""
        now, msg = self.now, self.msg
        concerned: set[int] = set()
        for f in set(msg.sighted_fids):
            r = rows.row_of_fid.get(f)
            if r is not None:
                concerned.add(r)
            concerned.update(rows.anchor_rows.get(f, ()))
        if not concerned:
            return
        for i, r in enumerate(every.tolist()):
            if r not in concerned or not takes[i]:
                continue
            core = cores[i]
            anchor = core.assignment.anchor if core.is_primary else -1
            mine_valid = not core.moving and now >= core.landed_at + LANDING_MARGIN_S
            core.sightings.take(now, k, msg, core.fid, mine_valid, anchor)

    @staticmethod
    def _edges(rows: SwarmRows, k: int, which: np.ndarray, taking: list[FlsCore], rel: Vec, at: float) -> None:
        """k's reported edge into the receivers' views. Rule "edge before the parent's flight"
        (agent.rules.parent_flight): an edge measured (its own time, not its arrival) before its parent's announced
        move ended gets that move again."""
        up = int(taking[0].tree.parent[k])
        flight = np.zeros(len(which), dtype=bool)
        if up >= 0:
            flight = at < rows.landed[which, up] + LANDING_MARGIN_S
            for j in np.flatnonzero(rows.member[which] == up).tolist():  # k's parent itself, if it receives
                flight[j] |= taking[j].moving
            config = taking[0].config
            if not all(core.config is config for core in taking):
                flight &= np.array([core.config.parent_flight for core in taking])
            elif not config.parent_flight:
                flight[:] = False
        if not flight.any():
            rows.rel[which, k] = rel
            return
        rows.rel[which[~flight], k] = rel
        for r in which[flight].tolist():
            rows.rel[r, k] = edge_with_parent_flight(rel, rows.motion_of(r, up))

