"""One received pose into the views of its receivers: the hot path of every runtime (a pose reaches each of its
sender's hosted swarm-mates; docs/BENCHMARKS.md). The checks and the scalar fields are per receiver; the edges, their
times, the dead reckoning and the latency watches are rows of the swarm's `SwarmRows`, updated in one call for all
receivers, by compiled loops (numba). `FlsCore.handle` of a single pose goes through the same code with one
receiver."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from agent.compiled import frame_rows
from agent.core.states import IN_SHOW
from agent.core.swarm_view import SwarmRows, SwarmView, dead_reckon_row
from agent.events import Action
from agent.protocol import Pose
from agent.rules.heard_loss import count_heard
from agent.rules.latency_debounce import saw_row
from agent.rules.parent_flight import take_edge
from agent.rules.seen_by_others import SightedIn
from agent.tree_poses import NO_MATES, SwarmTree, TreeLayouts, tree_path_correction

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
        first = cores[0]
        k = first.tree.index.get(msg.src)
        if k is None or msg.sid != first.sid:
            return []  # not of this swarm
        if not first.tree_rule:  # the reference only needs to know who was heard
            for core in cores:
                core._mark_heard(msg)
            return []
        rows = first.view.rows
        epoch, rel, motion = msg.epoch, msg.rel, msg.motion
        every = np.array([core.view.row for core in cores])
        positions, which, renew = _screen(*rows.screen_arrays, every, k, msg.nth, msg.resent, epoch, msg.seq)
        if not len(positions):
            return []
        for i in renew.tolist():
            cores[i]._new_epoch(epoch)  # we missed our primary's FOLLOW; start this epoch's tree afresh
        taking = [cores[i] for i in positions.tolist()]
        if k == first.tree.root:
            for core in taking:
                core.find_fid = msg.looking_for
                core.find_asked = core.find_asked or msg.looking_for >= 0
        if msg.sighted_fids:
            self._sightings(rows, k, taking, which)
        if msg.own_moves is not None:  # rule "recentre": k's own moves, for my swarm's primary (the taker at its root)
            for i in np.flatnonzero(rows.member[which] == first.tree.root).tolist():
                taking[i].recentre.heard(k, msg.own_moves)
        landing, shift, landed = self.news
        up = int(first.tree.parent[k])
        at = now if msg.at is None else msg.at
        # k's parent itself, if it receives and k's edge was measured before its body landed (rule "edge before the
        # parent's flight"; a loaded process hears of the landing late, so `moving` alone would say so of edges
        # measured after it)
        moving_up = NO_ROWS
        if rel is not None and up >= 0:
            parents = np.flatnonzero(rows.member[which] == up).tolist()  # (takers that are k's parent)
            flying = [int(which[i]) for i in parents if taking[i].moving and at < taking[i].flight_ends]
            if flying:
                moving_up = np.array(flying, dtype=np.int64)
        _take(*rows.take_arrays, which, k, up, msg.seq, msg.correction_m, msg.astray, msg.derived, rel is not None,
              NO_VECTOR if rel is None else np.array(rel, dtype=float), at, moving_up, motion is not None,
              NO_VECTOR if shift is None else shift, landing, landed,
              msg.at is not None and msg.resent == 0, now)  # latency: first copies only (a copy's delay has back-offs)
        if motion is not None:
            for core in taking:
                sightings = core.sightings
                if sightings.of_me or sightings.of_anchor:
                    sightings.follow_move(k, shift)
        out: list[tuple[int, list[Action]]] = []
        for i, core in zip(positions.tolist(), taking, strict=True):
            if core.relocalizes and not core.debounce_armed and core.phase in IN_SHOW:
                c = core.config
                wait = core.lateness.debounce_s(core.latency.debounce_s(c.debounce_s, c.debounce_per_latency),
                                                c.debounce_per_lateness)
                out.append((indices[i], [core.arm_debounce(self.now, wait)]))
        return out

    def _sightings(self, rows: SwarmRows, k: int, taking: list[FlsCore], which: np.ndarray) -> None:
        """Rule "seen by others": of the receivers that take the pose (`taking`, their rows `which`), those its
        sightings concern (the sighted FLS itself, the primaries whose anchor it is) take them."""
        now, msg = self.now, self.msg
        concerned: set[int] = set()
        for f in set(msg.sighted_fids):
            r = rows.row_of_fid.get(f)
            if r is not None:
                concerned.add(r)
            concerned.update(rows.anchor_rows.get(f, ()))
        if not concerned:
            return
        seen = SightedIn(msg)
        for core, r in zip(taking, which.tolist(), strict=True):
            if r not in concerned:
                continue
            anchor = core.assignment.anchor if core.is_primary else -1
            mine_valid = not core.moving and now >= core.landed_at + LANDING_MARGIN_S
            core.sightings.take(now, k, seen, core.fid, mine_valid, anchor)


NO_ROWS = np.empty(0, dtype=np.int64)
NO_VECTOR = np.zeros(3)


def warm_up() -> None:
    """Load (or compile) the compiled loops of the hot path now, with the argument types a show gives them: the first
    call of each in a process costs up to a few tenths of a second (about 2 s on a machine that has not compiled them
    yet), which an agent process would otherwise spend in the first seconds of its show, its timers late."""
    tree = SwarmTree((0, 1), (-1, 0), np.zeros((2, 3)))
    layouts = TreeLayouts(tree)
    rows, _ = SwarmRows.join(layouts)
    every = np.array([0, 1])
    _screen(*rows.screen_arrays, every, 1, 1, 0, 0, 1)
    for moving_up in (NO_ROWS, np.array([0], dtype=np.int64)):
        _take(*rows.take_arrays, every, 1, 0, 1, 0.0, False, False, True, np.zeros(3), 0.0, moving_up, True,
              np.zeros(3), 1.0, 1.0, True, 0.0)
    SwarmView(tree, 1, (rows, 0)).dead_reckon(1, np.zeros(3))  # (an FLS's own move)
    known = np.ones(2, dtype=bool)
    for mates in (NO_MATES, (np.array([0], dtype=np.int64), np.zeros((1, 3)))):
        tree_path_correction(layouts, 1, rows.rel[0], known, mates)
    frame_rows(np.array([1, 0]), np.zeros((2, 3)), tree.sorted_fids, tree.fid_slots, 0, -1, ~known, *NO_MATES)


@njit(cache=True)
def _screen(member: np.ndarray, epochs: np.ndarray, mate_seq: np.ndarray, last: np.ndarray, heard: np.ndarray,
            missed: np.ndarray, every: np.ndarray, k: int, nth: int, resent: int, epoch: int,
            seq: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Which of rows `every` take member k's pose (not from myself, not stale, not a copy, rule "retries", of what I
    heard), and which of those learn of a newer epoch from it (they missed their primary's FOLLOW). Every row but the
    sender's counts it first (rule "heard loss": a sender that started again begins its seq anew too). Returns the
    positions in `every` and the rows of those that take it, and the positions that renew."""
    n = every.shape[0]
    taken = np.empty(n, dtype=np.int64)
    rows = np.empty(n, dtype=np.int64)
    renew = np.empty(n, dtype=np.int64)
    t = 0
    u = 0
    for i in range(n):
        r = every[i]
        if member[r] == k:
            continue
        if count_heard(last, heard, missed, r, k, nth, resent):
            mate_seq[r, k] = -1
        if epochs[r] <= epoch and mate_seq[r, k] < seq:
            taken[t] = i
            rows[t] = r
            t += 1
            if epochs[r] < epoch:
                renew[u] = i
                u += 1
    return taken[:t], rows[:t], renew[:u]


@njit(cache=True)
def _take(mate_seq, heard, corrections, astray_mates, derived, known, landing, rel, measured_at, has_motion, motion,
          landed, parent_flight, watches, child_start, child_index, floor, when, latest,
          which, k, up, seq, correction, astray, is_derived, has_edge, edge, at, moving_up, moves, shift, landing_at,
          landed_at, first_copy, now):  # (`SwarmRows.take_arrays`, then the pose's fields: `PoseDelivery.to`)
    """Member k's pose into the views of rows `which`: its seq, flags and correction; its edge (`has_edge`), measured
    at `at`, with rule "edge before the parent's flight" (agent.rules.parent_flight: k's parent `up`, the receiving
    rows that are that parent in flight `moving_up`); its announced move (`moves`: by `shift`, ending at `landed_at` on
    its clock, `landing_at` on mine), dead-reckoned; and the latency watches of the rows that keep one (a
    `first_copy` only). Compiled: one call for all the receivers of a pose instead of some twenty array operations
    (docs/BENCHMARKS.md, "Compiled hot path")."""
    for r in which:
        mate_seq[r, k] = seq
        heard[r, k] = True
        corrections[r, k] = correction
        astray_mates[r, k] = astray
        derived[r, k] = is_derived
        known[r, k] = has_edge
        landing[r, k] = landing_at if moves else 0.0
        if has_edge:
            take_edge(rel, motion, has_motion, landed, parent_flight[r], r, k, up, edge, at, moving_up,
                      LANDING_MARGIN_S)
            measured_at[r, k] = at
        has_motion[r, k] = moves
        if moves:
            for i in range(3):
                motion[r, k, i] = shift[i]
            dead_reckon_row(rel, measured_at, child_start, child_index, r, k, shift, landed_at)
            landed[r, k] = landed_at
        else:
            landed[r, k] = 0.0
        if first_copy and watches[r]:
            saw_row(floor, when, latest, r, k, at, now)
