"""RSF rule `rsf_placed` (on by default): a member localizes relative to a swarm-mate it sees that is placed.

The paper's RSF has each FLS localize relative to its FLS-tree parent when the parent's round reaches it. With a
camera's field of view, deployment leaves many members unable to see their parent, and such a member passes no round
on, so its whole subtree stays where deployment put it (docs/REPRODUCTION.md section 4). Here, on its turn, a member
looks at the swarm-mates placed in this round and localizes relative to the one it sees along the shortest sight line
(`v = m_k - (target_k - target_me)`):
- its ancestors, except those the round's notices name as not placed (`RoundNotify.unplaced`): each took its turn
  before mine in this round and rests;
- swarm-mates above me in the tree whose poses say they are placed (not astray) and at rest;
- swarm-mates above me that saw me and said where (rule "seen by others").
Failing those, a placed mate below me places me, but I stay astray, so that nobody leans on me. A member that sees
none of them says it is astray and searches by height (rule "search"); its round passes on all the same, naming it,
so that nobody below leans on it. Placed members tell astray swarm-mates, and their primary its anchor, where they see
them. A settled member flies a correction inside the dead band only when the next frame confirms it (rule "dead
band", as ISR's members: the paper's RSF flies every correction, which on the skateboard was six times the moves for
the same HD). An astray member stays out of its swarm's FOLLOWs, and a primary moves its swarm only once every member
took its turn and is settled (RandomSwarmFollower).

Why each part (the skateboard G = 50, docs/REPRODUCTION.md section 4): an FLS that did not localize sits where
deployment put it, tens of centimetres off, and a member that followed it took its error, and so did its subtree; two
members that follow each other, round after round, drift away together, so references are always above me; members
not yet placed when their swarm moved were left behind for good.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from agent.core.states import UNKNOWN_CORRECTION, Look
from agent.events import Action
from agent.protocol import Notify, RoundNotify
from agent.rules.seen_by_others import Sighted
from swarical.portable import length

if TYPE_CHECKING:
    from agent.core.fls import FlsCore


class PlacedRounds:
    """One member's part in the rounds of `rsf_placed` (its `RandomSwarmFollower` holds one)."""

    def __init__(self) -> None:
        self.unplaced_above: tuple[int, ...] = ()  # my ancestors not placed in this round (my parent's notice)
        self.unplaced: tuple[int, ...] = ()  # what my round passes on: those, and me if I am not placed
        self.rows = (0, 0)  # my frame: placed mates above me [:rows[0]], below me [rows[0]:rows[1]], then to report

    def took_notice(self, msg: Notify) -> None:
        """My parent's round reached me."""
        if isinstance(msg, RoundNotify):
            self.unplaced_above = msg.unplaced

    def notice(self, core: FlsCore, child: int) -> RoundNotify:
        """My round passes on to FLS-tree child `child` (a primary is where its swarm's rounds start: placed)."""
        unplaced = () if core.is_primary else self.unplaced
        return RoundNotify(core.fid, core._next_seq(), child, "internal", unplaced)

    def look(self, core: FlsCore, now: float) -> list[Action]:
        """My turn: a frame of the placed swarm-mates (those above me in the tree first), then of the astray ones and
        of my primary's anchor (to report where they are)."""
        view, tree, members, me = core.view, core.tree, core.tree.members, core.me
        ancestors = tuple(f for f in ancestors_of(core) if f not in self.unplaced_above)
        heard_at_rest = view.heard & (view.landing <= now)
        heard_at_rest[me] = False
        placed = heard_at_rest & ~view.astray_mates
        above = tree.depth < tree.depth[me]
        shallower = ancestors + tuple(f for f in (members[k] for k in np.flatnonzero(placed & above))
                                      if f not in ancestors)
        deeper = tuple(members[k] for k in np.flatnonzero(placed & ~above))
        report: tuple[int, ...] = ()
        if core.config.sight_astray_mates:
            report = tuple(members[k] for k in np.flatnonzero(heard_at_rest & view.astray_mates)
                           if members[k] not in shallower)
            if core.find_fid >= 0:
                report += (core.find_fid,)
        self.rows = (len(shallower), len(shallower) + len(deeper))
        targets = shallower + deeper + report
        if not targets:
            core.measured_targets = ()
            return self.on_frame(core, now, np.empty((0, 3)))
        return core.measure(Look.RSF_PARENT, targets)

    def on_frame(self, core: FlsCore, now: float, vectors: np.ndarray) -> list[Action]:
        """Localize relative to the placed swarm-mate above me seen along the shortest sight line; failing that,
        relative to one below me (still astray then: nobody leans on me, no cycle of FLSs following each other);
        failing that, say I am not placed."""
        tree, (n, m) = core.tree, self.rows
        depth, astray = tree.depth, core.view.astray_mates
        fids = core.measured_targets
        above: list[tuple[np.ndarray, np.ndarray]] = []
        below: list[tuple[np.ndarray, np.ndarray]] = []
        for i in range(m):
            if not math.isnan(vectors[i, 0]):
                (above if i < n else below).append((vectors[i], tree.targets[tree.index[fids[i]]]))
        for k, vec in core.sightings.of_me.items():
            if not astray[k]:
                (above if depth[k] < depth[core.me] else below).append((vec, tree.targets[k]))
        seen = above or below
        first_class = bool(above)
        self.unplaced = self.unplaced_above if first_class else (*self.unplaced_above, core.fid)
        core.astray = not first_class
        if not seen:  # rule "search": a zigzag of heights until I see a placed swarm-mate or one sees me
            core.last_correction = UNKNOWN_CORRECTION
            out = core._pose(now, None) + core.notify_down(now, internal=True, force=True)
            step = core.search.step(now)
            return out if step is None else out + core.move(step, now)
        core.search.reset()
        vec, target = min(seen, key=lambda row: float(row[0] @ row[0]))
        v = vec - (target - core.target)
        core.last_correction = size = length(v)
        sighted = sighted_in(fids[m:], vectors[m:]) if first_class else []
        v, move = core._dead_band(v, size, 0.0, size < core.config.threshold_m)  # rule "dead band", as ISR's
        if not move:
            return core._pose(now, None, sighted=sighted) + core.notify_down(now, internal=True, force=True)
        core.after_move_notify = True  # my round passes on once I rest again
        motion = (float(v[0]), float(v[1]), float(v[2]))
        return core._pose(now, None, motion=motion, sighted=sighted) + core.move(v, now)

    @staticmethod
    def anchor_via_mates(core: FlsCore, since: float) -> np.ndarray | None:
        """(Primary) my vector to my anchor through the nearest placed swarm-mate that saw it at or after `since`."""
        tree, astray = core.tree, core.view.astray_mates
        fresh = [(k, vec) for k, (vec, t) in core.sightings.of_anchor.items() if t >= since and not astray[k]]
        if not fresh:
            return None
        k, vec = min(fresh, key=lambda kv: length(kv[1]))
        return tree.targets[k] - core.target + vec


def sighted_in(fids: tuple[int, ...], vectors: np.ndarray) -> Sighted:
    """The FLSs a frame of `fids` showed, with the vectors to them (what rule "seen by others" passes on)."""
    return [(f, (float(x[0]), float(x[1]), float(x[2]))) for f, x in zip(fids, vectors, strict=True)
            if not math.isnan(x[0])]


def ancestors_of(core: FlsCore) -> tuple[int, ...]:
    """My FLS-tree ancestors, my parent first."""
    tree, out = core.tree, []
    k = int(tree.parent[core.me])
    while k >= 0:
        out.append(tree.members[k])
        k = int(tree.parent[k])
    return tuple(out)
