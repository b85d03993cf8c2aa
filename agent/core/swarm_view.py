"""What one FLS knows of its swarm-mates: their reported edges, who was heard in this epoch, their corrections and
announced moves. Only its own core writes it (or a batched delivery on its behalf, `SwarmRows`)."""

from __future__ import annotations

import math

import numpy as np

from agent.rules.latency_debounce import LatencyRows
from agent.tree_poses import SwarmTree, TreeLayouts
from agent.vectors import Vec


class SwarmRows:
    """The array parts of the views of the members of one swarm that one runtime hosts: one row per core.

    A pose broadcast to a swarm reaches every hosted mate; with each view's edges in its own array, that was one
    Python call and a few small-array operations per receiver (the largest share of a simulation's and of an agent
    process's time: docs/BENCHMARKS.md). With the views as rows of one array per swarm, a batched delivery
    (`FlsCore.deliver_pose`) updates every receiver's row in one array operation. Nothing is shared between cores:
    row r belongs to one core, and whatever writes row r writes it for that core, as its own core would.

    Per row and member k: `rel[r, k]` k's edge to its parent as last reported (dead-reckoned by announced moves),
    `measured_at[r, k]` when that edge was measured and `landed[r, k]` when k's announced move ended (both on the
    sender's clock), and row r of the latency watches (agent.rules.latency_debounce)."""

    def __init__(self, tree: SwarmTree, capacity: int) -> None:
        n = tree.size
        self.capacity, self.used = capacity, 0
        self.child_lists = [[int(c) for c in kids] for kids in tree.children]
        self.rel = np.zeros((capacity, n, 3))
        self.measured_at = np.full((capacity, n), -math.inf)
        self.landed = np.zeros((capacity, n))
        self.latency = LatencyRows(capacity, n)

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

    def dead_reckon(self, rows: np.ndarray, k: int, motion: np.ndarray, landed: float = math.inf) -> None:
        """In the views of `rows` (an index array), member k starts moving by `motion` (3,), landing at `landed`: its
        edge to its parent shortens by it, its children's edges lengthen, except an edge measured after the landing,
        which already includes the move (its news came later than the child's camera saw it: latency between
        processes longer than the flight)."""
        rel = self.rel
        rel[rows, k] -= motion
        measured_at = self.measured_at
        for c in self.child_lists[k]:
            lengthen = ~(measured_at[rows, c] >= landed)
            if lengthen.all():
                rel[rows, c] += motion
            elif lengthen.any():
                rel[rows[lengthen], c] += motion


class SwarmView:
    """Per member k of my swarm (local index): `rel[k]` its edge to its parent as last reported (dead-reckoned by
    announced moves), `known[k]` whether that edge is usable, `heard[k]` heard in this epoch, `corrections[k]` its last
    correction (negative: it relates itself to nobody), `landing[k]` when an announced move should have ended,
    `motion[k]` that move, `astray_mates[k]` it says it is astray, `derived[k]` its edge was derived, not measured,
    `measured_at[k]` when its edge was measured and `landed[k]` when its announced move ended (both on the sender's
    clock, the pose's `at`). Plain lists where one item is set per received pose and read one by one (cheaper than
    numpy arrays); `rel`, `measured_at` and `landed` are this core's row of its swarm's `SwarmRows`."""

    def __init__(self, tree: SwarmTree, me: int, rows: tuple[SwarmRows, int] | None = None) -> None:
        n = tree.size
        self.size, self.me = n, me
        self.rows, self.row = rows if rows is not None else (SwarmRows(tree, 1), 0)
        self.row_index = np.array([self.row])
        self.rel = self.rows.rel[self.row]
        self.measured_at = self.rows.measured_at[self.row]
        self.landed = self.rows.landed[self.row]
        self.landing = [0.0] * n
        self.motion: list[Vec | None] = [None] * n
        self.derived = [False] * n
        self.new_epoch()

    def new_epoch(self) -> None:
        """A FOLLOW moved the swarm: what was heard before describes the swarm where it was."""
        n = self.size
        self.known = [False] * n
        self.heard = [k == self.me for k in range(n)]
        self.corrections = [0.0] * n
        self.astray_mates = [False] * n

    def dead_reckon(self, k: int, motion: np.ndarray, landed: float = math.inf) -> None:
        """Member k starts moving by `motion` (3,), landing at `landed` (`SwarmRows.dead_reckon`)."""
        self.rows.dead_reckon(self.row_index, k, motion, landed)
