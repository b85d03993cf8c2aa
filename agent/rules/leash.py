"""Rule "leash" (option `leash_reach`).

Dead reckoning bounds where a member can truly be. It landed within L tan 5° of its target (L: its deployment flight),
and so did each of its swarm-mates; localizing inside the swarm moves it into the frame of its swarm's members (the mean
over those it relates itself to), so once settled the sum of its own moves (`FlsCore.own_moves`: its intra-swarm
corrections and search steps, not the swarm's FOLLOWs) is the swarm's mean landing error minus its own, at most about
that bound (landing errors spread evenly out to it: a swarm's mean minus one member's stays under 1.5 bounds in 2
million draws, swarms of 3 to 50); in converged skateboard runs the sum ended under 1.33 L tan 5° for every member (G =
10 and G = 50, docs/REPRODUCTION.md section 4). Own moves far beyond it are wrong by construction: two astray FLSs that
can see only each other place themselves against each other, half the discrepancy each, and search in turn, and their
heights walk off by up to a metre (G = 10 seed 4, FLSs 338 and 339), out of every swarm-mate's sight for good. An astray
member (nothing it sees relates it to its primary) cuts any own move short where it would take the sum beyond
`leash_reach` L tan 5°. One that relates itself to its primary is not held: its moves come from the tree, and under load
their transients go farther (leashing every member held FLS 785 of a loaded G = 50 run at the bound, and its swarm 132
mm off its parent). Nor is a primary: its own moves are searches for its anchor, and its swarm's are FOLLOWs.
"""

from __future__ import annotations

import numpy as np

from swarical.portable import length


def leashed(own_moves: np.ndarray, v: np.ndarray, bound_m: float) -> np.ndarray:
    """The move to fly instead of `v`, my own moves since I landed summing to `own_moves`: `v` itself if the sum stays
    within `bound_m`, else the move that ends on the bound's sphere where the ray of the new sum crosses it."""
    ahead = own_moves + v
    n = length(ahead)
    if n <= bound_m:
        return v
    return ahead * (bound_m / n) - own_moves
