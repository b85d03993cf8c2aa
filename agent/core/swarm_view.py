"""What one FLS knows of its swarm-mates: their reported edges, who was heard in this epoch, their corrections and
announced moves. Only its own core writes it (or a batched delivery on its behalf, `SwarmRows`)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from agent.rules.heard_loss import LossRows
from agent.rules.latency_debounce import LatencyRows
from agent.tree_poses import SwarmTree, TreeLayouts
from agent.vectors import Vec


class SwarmRows:
    """The views of the members of one swarm that one runtime hosts, as rows of shared arrays: one row per core.

    A pose broadcast to a swarm reaches every hosted mate; with each view in lists and arrays of its own, that was one
    Python call and some twenty small updates per receiver (the largest share of a simulation's and of an agent
    process's time: docs/BENCHMARKS.md). With the views as rows of one array per field and swarm, a batched delivery
    (agent.core.pose_delivery) updates every receiver's row in one array operation per field. Nothing is shared
    between cores: row r belongs to one core, and whatever writes row r writes it for that core, as its own core
    would. The fields are those of `SwarmView` (per row r and member k), plus per row the core's epoch, its own local
    index (`member`), its latency watch (agent.rules.latency_debounce) and its loss counts (agent.rules.heard_loss);
    `row_of_fid` and `anchor_rows` say which rows a sighting of an FLS concerns (its own row; the rows of the primaries
    it anchors)."""

    def __init__(self, tree: SwarmTree, capacity: int) -> None:
        n = tree.size
        self.capacity, self.used = capacity, 0
        # member k's children: child_index[child_start[k]:child_start[k + 1]]
        self.child_start = np.cumsum([0] + [len(kids) for kids in tree.children]).astype(np.int64)
        self.child_index = np.concatenate([np.empty(0, dtype=np.int64), *tree.children]).astype(np.int64)
        self.rel = np.zeros((capacity, n, 3))
        self.measured_at = np.full((capacity, n), -math.inf)
        self.landed = np.zeros((capacity, n))
        self.landing = np.zeros((capacity, n))
        self.motion = np.zeros((capacity, n, 3))
        self.has_motion = np.zeros((capacity, n), dtype=bool)
        self.derived = np.zeros((capacity, n), dtype=bool)
        self.known = np.zeros((capacity, n), dtype=bool)
        self.heard = np.zeros((capacity, n), dtype=bool)
        self.corrections = np.zeros((capacity, n))
        self.astray_mates = np.zeros((capacity, n), dtype=bool)
        self.mate_seq = np.full((capacity, n), -1, dtype=np.int64)
        self.epoch = np.zeros(capacity, dtype=np.int64)
        self.member = np.full(capacity, -1, dtype=np.int64)
        self.parent_flight = np.ones(capacity, dtype=bool)  # the row's core applies "edge before the parent's flight"
        self.watches = np.zeros(capacity, dtype=bool)  # the row's core watches its mates' latency
        self.latency = LatencyRows(capacity, n)
        self.loss = LossRows(capacity, n)
        self.row_of_fid: dict[int, int] = {}
        self.anchor_rows: dict[int, list[int]] = {}
        self._blocks: dict[tuple[int, bool], tuple[SwarmTree, bool]] = {}
        # The arrays the compiled pose delivery reads and writes, in its arguments' order (agent.core.pose_delivery)
        self.screen_arrays = (self.member, self.epoch, self.mate_seq, self.loss.last, self.loss.heard, self.loss.missed)
        self.take_arrays = (self.mate_seq, self.heard, self.corrections, self.astray_mates, self.derived, self.known,
                            self.landing, self.rel, self.measured_at, self.has_motion, self.motion, self.landed,
                            self.parent_flight, self.watches, self.child_start, self.child_index, self.latency.floor,
                            self.latency.when, self.latency.latest)

    def block(self, tree: SwarmTree, tree_rule: bool) -> tuple[SwarmTree, bool]:
        """One token per (these rows, `tree`, `tree_rule`): cores holding the same token may take a pose in one batch
        (`FlsCore.deliver_pose` tests identity, not three attributes per receiver). It holds `tree`, so the id in
        its key is never reused while it is kept."""
        key = (id(tree), tree_rule)
        token = self._blocks.get(key)
        if token is None:
            token = self._blocks[key] = (tree, tree_rule)
        return token

    @staticmethod
    def join(layouts: TreeLayouts) -> tuple[SwarmRows, int]:
        """A row for one more hosted core of this swarm: in the swarm's current block (the runtime's `SwarmTrees`
        shares `layouts` between its cores), or in a new one when that is full (a block holds as many rows as the
        swarm has members; a test or a redrive may host one FLS twice)."""
        rows = layouts.view_rows
        if rows is None or rows.used == rows.capacity:
            rows = layouts.view_rows = SwarmRows(layouts.tree, layouts.tree.size)
        rows.used += 1
        return rows, rows.used - 1


@njit(cache=True)
def dead_reckon_row(rel: np.ndarray, measured_at: np.ndarray, child_start: np.ndarray, child_index: np.ndarray, r: int,
                    k: int, motion: np.ndarray, landed: float) -> None:
    """In row r's view (`SwarmRows` arrays), member k starts moving by `motion` (3,), landing at `landed`: its edge
    to its parent shortens by it, its children's edges lengthen, except an edge measured after the landing, which
    already includes the move (its news came later than the child's camera saw it: latency between processes longer
    than the flight). Compiled: it runs for every receiver of every announced move (agent.core.pose_delivery)."""
    for i in range(3):
        rel[r, k, i] -= motion[i]
    for j in range(child_start[k], child_start[k + 1]):
        c = child_index[j]
        if not measured_at[r, c] >= landed:
            for i in range(3):
                rel[r, c, i] += motion[i]


class SwarmView:
    """One core's row of its swarm's `SwarmRows`. Per member k of my swarm (local index): `rel[k]` its edge to its
    parent as last reported (dead-reckoned by announced moves), `known[k]` whether that edge is usable, `heard[k]`
    heard in this epoch, `corrections[k]` its last correction (negative: it relates itself to nobody), `landing[k]`
    when an announced move should have ended, its announced move (`SwarmRows.motion`), `astray_mates[k]` it says
    it is astray, `derived[k]` its edge was derived, not measured, `measured_at[k]` when its edge was measured and
    `landed[k]` when its announced move ended (both on the sender's clock, the pose's `at`)."""

    def __init__(self, tree: SwarmTree, me: int, rows: tuple[SwarmRows, int] | None = None, fid: int = -1, *,
                 parent_flight: bool = True, watches_latency: bool = False) -> None:
        """`parent_flight`, `watches_latency`: whether my core applies rule "edge before the parent's flight" and
        watches its mates' latency (what a batched delivery does for my row)."""
        n = tree.size
        self.size, self.me = n, me
        self.rows, self.row = rows if rows is not None else (SwarmRows(tree, 1), 0)
        r, block = self.row, self.rows
        self.rel, self.measured_at, self.landed = block.rel[r], block.measured_at[r], block.landed[r]
        self.landing, self.derived = block.landing[r], block.derived[r]
        self.known, self.heard = block.known[r], block.heard[r]
        self.corrections, self.astray_mates = block.corrections[r], block.astray_mates[r]
        self.mate_seq = block.mate_seq[r]  # the newest pose seq heard from each swarm-mate (rule "retries")
        block.member[r] = me
        block.parent_flight[r], block.watches[r] = parent_flight, watches_latency
        if fid >= 0:
            block.row_of_fid[fid] = r
        self.new_epoch(0)

    def new_epoch(self, epoch: int) -> None:
        """A FOLLOW moved the swarm (to epoch `epoch`): what was heard before describes the swarm where it was."""
        self.rows.epoch[self.row] = epoch
        self.known[:] = False
        self.heard[:] = False
        self.heard[self.me] = True
        self.corrections[:] = 0.0
        self.astray_mates[:] = False

    def take_slot(self, me: int) -> None:
        """A takeover (agent.standby_takeover) moved me to slot `me` of the same tree."""
        self.me = me
        self.rows.member[self.row] = me

    def anchored_on(self, anchor: int) -> None:
        """I am a primary anchored on FLS `anchor` (-1: not a primary, or no anchor): sightings of it concern me."""
        for rows in self.rows.anchor_rows.values():
            if self.row in rows:
                rows.remove(self.row)
        if anchor >= 0:
            self.rows.anchor_rows.setdefault(anchor, []).append(self.row)

    def set_motion(self, k: int, motion: Vec | None) -> None:
        """Member k (me, when k is my index) announced `motion`, or its move ended (None)."""
        self.rows.has_motion[self.row, k] = motion is not None
        if motion is not None:
            self.rows.motion[self.row, k] = motion

    def dead_reckon(self, k: int, motion: np.ndarray, landed: float = math.inf) -> None:
        """Member k starts moving by `motion` (3,), landing at `landed` (`SwarmRows.dead_reckon`)."""
        block = self.rows
        dead_reckon_row(block.rel, block.measured_at, block.child_start, block.child_index, self.row, k, motion, landed)
