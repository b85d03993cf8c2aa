"""Rule "long astray excused" (option `astray_excused_s`, 0 switches it off).

A primary moves its swarm against its anchor only once it relates itself to the whole swarm (`inter_min_related`):
otherwise the part it sees may be the part that is astray. But a member that deployment left far off, and that its
search does not bring back, then holds its swarm in place for the whole show, and with it, since ISR's anchors notify
only after their own swarm's round, every swarm below it (skateboard G = 10 seed 2: one member 213 mm sideways kept
swarm 21 and the five swarms below it where deployment put them; docs/REPRODUCTION.md "Small swarms", session 20).
By this rule a primary that relates itself to more than half of its swarm no longer waits for members that have said
they are astray for `astray_excused_s` or longer, nor for the FLS-subtrees below them. One that relates itself to
fewer keeps waiting: it is then itself the likelier one to have landed apart (G = 10 seed 2, swarm 41: the primary
21 cm above its four members, which therefore said they were astray).
"""

from __future__ import annotations

import numpy as np


class AstrayTimes:
    """A primary's record of since when each member has said it is astray."""

    def __init__(self) -> None:
        self.since: dict[int, float] = {}

    def long_astray(self, astray: np.ndarray, now: float, excused_s: float) -> frozenset[int]:
        """The slots that `astray` (bool by slot, as the members' last poses say) has held astray for `excused_s` or
        longer, as of `now`: a member that said it is not astray starts again."""
        since = self.since
        for k in np.flatnonzero(astray).tolist():
            since.setdefault(k, now)
        for k in [k for k in since if not astray[k]]:
            del since[k]
        return frozenset(k for k, t in since.items() if now - t >= excused_s)

