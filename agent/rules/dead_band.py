"""Rule "dead band" (options `settled_deadband_m`, `inter_deadband_m`, `deadband_moves`)."""

from __future__ import annotations

import numpy as np

from swarical.portable import length


class DeadBand:
    """A correction inside the band is flown only when the next one confirms it (they differ by less than half their
    mean; then their mean is flown), and at most `limit` times until a correction leaves the band. A real offset shows
    alike in every frame and goes away once flown; noise does not repeat, and the inconsistency of a distance-dependent
    bias around the tree's loops comes back however often it is flown."""

    def __init__(self, limit: int) -> None:
        self.limit = limit
        self.frame: np.ndarray | None = None  # the last in-band correction, awaiting confirmation
        self.moves = 0  # confirmed in-band moves since a correction last left the band

    def confirm(self, v: np.ndarray) -> tuple[np.ndarray, bool]:
        """(vector, fly it?) for an in-band correction `v`."""
        last, self.frame = self.frame, v
        if last is None or self.moves >= self.limit:
            return v, False
        mean = (v + last) / 2.0
        if length(v - last) < 0.5 * length(mean):
            self.frame = None
            self.moves += 1
            return mean, True
        return v, False
