"""What one FLS knows of its swarm-mates: their reported edges, who was heard in this epoch, their corrections and
announced moves. Only its own core writes it."""

from __future__ import annotations

import math

import numpy as np

from agent.tree_poses import SwarmTree
from agent.vectors import Vec


class SwarmView:
    """Per member k of my swarm (local index): `rel[k]` its edge to its parent as last reported (dead-reckoned by
    announced moves), `known[k]` whether that edge is usable, `heard[k]` heard in this epoch, `corrections[k]` its last
    correction (negative: it relates itself to nobody), `landing[k]` when an announced move should have ended,
    `motion[k]` that move, `astray_mates[k]` it says it is astray, `derived[k]` its edge was derived, not measured,
    `measured_at[k]` when its edge was measured and `landed[k]` when its announced move ended (both on the sender's
    clock, the pose's `at`). Plain lists where one item is set per received pose (cheaper than numpy arrays)."""

    def __init__(self, tree: SwarmTree, me: int) -> None:
        n = tree.size
        self.size, self.me = n, me
        self.rel = np.zeros((n, 3))
        self.landing = [0.0] * n
        self.motion: list[Vec | None] = [None] * n
        self.derived = [False] * n
        self.measured_at = [-math.inf] * n
        self.landed = [0.0] * n
        self.child_lists = [[int(c) for c in kids] for kids in tree.children]
        self.new_epoch()

    def new_epoch(self) -> None:
        """A FOLLOW moved the swarm: what was heard before describes the swarm where it was."""
        n = self.size
        self.known = [False] * n
        self.heard = [k == self.me for k in range(n)]
        self.corrections = [0.0] * n
        self.astray_mates = [False] * n

    def dead_reckon(self, k: int, motion: np.ndarray, landed: float = math.inf) -> None:
        """Member k starts moving by `motion` (3,), landing at `landed`: its edge to its parent shortens by it, its
        children's edges lengthen, except an edge measured after the landing, which already includes the move (its
        news came later than the child's camera saw it: latency between processes longer than the flight)."""
        rel = self.rel
        edge = rel[k]
        edge -= motion
        measured_at = self.measured_at
        for c in self.child_lists[k]:
            if measured_at[c] >= landed:
                continue
            edge = rel[c]
            edge += motion
