"""What one FLS knows of its swarm-mates: their reported edges, who was heard in this epoch, their corrections and
announced moves. Only its own core writes it."""

from __future__ import annotations

import numpy as np

from agent.tree_poses import SwarmTree
from agent.vectors import Vec


class SwarmView:
    """Per member k of my swarm (local index): `rel[k]` its edge to its parent as last reported (dead-reckoned by
    announced moves), `known[k]` whether that edge is usable, `heard[k]` heard in this epoch, `corrections[k]` its last
    correction (negative: it relates itself to nobody), `landing[k]` when an announced move should have ended,
    `motion[k]` that move, `astray_mates[k]` it says it is astray, `derived[k]` its edge was derived, not measured.
    Plain lists where one item is set per received pose (cheaper than numpy arrays)."""

    def __init__(self, tree: SwarmTree, me: int) -> None:
        n = tree.size
        self.size, self.me = n, me
        self.rel = np.zeros((n, 3))
        self.landing = [0.0] * n
        self.motion: list[Vec | None] = [None] * n
        self.derived = [False] * n
        self.child_lists = [[int(c) for c in kids] for kids in tree.children]
        self.new_epoch()

    def new_epoch(self) -> None:
        """A FOLLOW moved the swarm: what was heard before describes the swarm where it was."""
        n = self.size
        self.known = [False] * n
        self.heard = [k == self.me for k in range(n)]
        self.corrections = [0.0] * n
        self.astray_mates = [False] * n

    def dead_reckon(self, k: int, motion: np.ndarray) -> None:
        """Member k starts moving by `motion` (3,): its edge to its parent shortens by it, its children's edges
        lengthen."""
        rel = self.rel
        edge = rel[k]
        edge -= motion
        for c in self.child_lists[k]:
            edge = rel[c]
            edge += motion
