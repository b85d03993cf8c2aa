"""The paper's analytical model (Discussion, supplementary table): the HD a camera with ε % range error should give.

A camera that overestimates every distance by ε % makes the localized cloud shrink by ε %: the estimate is the
Hausdorff distance between the ground truth and its copy scaled by (1 − ε/100), centroids aligned (scaling about the
origin then aligning centroids equals scaling about the centroid, SPEC.md 5.2).
"""

from __future__ import annotations

import math

import numpy as np

from orchestrator.metrics import hausdorff_chamfer
from swarical.errors import UserError


def estimated_hd_m(points: np.ndarray, error_pct: float) -> float:
    """HD (metres) between `points` (n, 3) and the same points shrunk by `error_pct` %."""
    if not (math.isfinite(error_pct) and 0 <= error_pct < 100):
        raise UserError(f"--error-pct {error_pct}: expected a percentage in [0, 100)")
    pts = np.asarray(points, dtype=float)
    if pts.shape[0] < 2:
        raise UserError(f"the plan has {pts.shape[0]} FLS: the shrink model needs at least 2")
    shrunk = pts * (1.0 - error_pct / 100.0)
    hd, _cd2, _cd = hausdorff_chamfer(shrunk, pts)
    return hd
