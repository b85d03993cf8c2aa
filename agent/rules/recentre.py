"""Rule "recentre" (option `recentre_swarm`).

Dead reckoning leaves each FLS of a swarm off its target by its own error; localizing inside the swarm then moves every
member into its primary's frame, so the whole swarm ends where its primary's error put it. Two swarms are then off
each other by the difference of two single FLSs' errors, which for small swarms is often beyond what a camera sees
(skateboard G = 5: median 108 mm, 80 of 274 swarm-tree edges over 150 mm; the range is 290 mm and the side camera's
band narrow). The mean of the members' errors is better by the square root of the swarm's size (the same edges
between the swarms' centroids: median 46 mm, 6 over 150 mm; docs/REPRODUCTION.md). Every member knows how far it
flew on its own since it landed (`Pose.own_moves`: its intra-swarm corrections and searches, not the swarm's
FOLLOWs) and says so in its poses; once the swarm is settled, all members in the primary's frame, member k has flown
its primary's error minus its own, so the swarm's centroid of dead-reckoned positions lies `-mean(own_moves)` from
where the swarm is. A primary that cannot see its anchor moves its swarm there before it searches: its search then
starts from the likelier place, and the swarms below it, doing the same, are nearer to it.
"""

from __future__ import annotations

import numpy as np

from swarical.portable import length


class Recentre:
    """A primary's record of its members' own moves, and of the shift it already gave its swarm."""

    def __init__(self) -> None:
        self.own_moves: dict[int, np.ndarray] = {}  # member slot -> the sum of its own moves, as it says
        self.shifted = np.zeros(3)  # the recentring FOLLOWs sent so far (their sum)

    def heard(self, k: int, own_moves: tuple[float, float, float]) -> None:
        self.own_moves[k] = np.array(own_moves, dtype=float)

    def shift(self, me: int, own: np.ndarray, counted: np.ndarray, least_m: float) -> np.ndarray | None:
        """The move that puts my swarm on its members' mean dead-reckoned position, not yet given, over the members
        `counted` (bool by slot: heard and not astray) that said what their own moves sum to, and me (`own`); None if
        shorter than `least_m`."""
        sums = [own] + [v for k, v in self.own_moves.items() if k != me and counted[k]]
        if len(sums) < 2:  # alone, my centroid is where I landed, and going back there undoes my own search
            return None
        v = -np.mean(sums, axis=0) - self.shifted
        if length(v) <= least_m:  # (not `v @ v`: BLAS rounds by CPU, swarical.portable)
            return None
        self.shifted = self.shifted + v
        return v
