"""Rule "landmarks" (option `landmarks`; which FLSs a primary gets as landmarks: orchestrator.landmarks).

Paper ISR and HC place a swarm through its primary's sight of its anchor alone. In a plan of small swarms,
deployment often leaves a primary off its anchor's elevation band, and its few members see the anchor no better: the
swarm is never placed, and in ISR neither is any swarm below it in the swarm-tree (docs/REPRODUCTION.md section 4).
Such a primary often sees some other FLS of the swarms above its own, placed before its anchor notified it.
So when it sees neither its anchor nor a swarm-mate that does, it takes a frame of those landmarks and places its
swarm through the nearest it sees: where that landmark is, less where it is planned relative to me.
"""

from __future__ import annotations

import numpy as np


def landmark_correction(vectors: np.ndarray, targets: np.ndarray, my_target: np.ndarray) -> np.ndarray | None:
    """The move to my target as the nearest landmark seen puts it: `vectors` (n, 3) my camera frame of the landmarks
    (NaN rows: not seen), `targets` (n, 3) where they are planned. None when the frame saw none."""
    seen = np.flatnonzero(~np.isnan(vectors[:, 0]))
    if not seen.size:
        return None
    k = int(seen[np.argmin(np.einsum("ij,ij->i", vectors[seen], vectors[seen]))])
    return vectors[k] - (targets[k] - my_target)
