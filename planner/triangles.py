"""The closest point of a triangle to a point, for many pairs at once, the same to the last bit on every machine.

trimesh's `triangles.closest_point` takes its dot products with `np.dot(..., ones)`, that is through BLAS, whose
kernels (chosen by CPU: Haswell, SkylakeX, ...) round differently; a plan sampled from a mesh then differs in the
last bits between machines and every simulation of it differs entirely. This is the same method (Ericson, *Real-Time
Collision Detection*, 5.1.5: which Voronoi region of the triangle the point lies in) with row-wise products summed by
numpy's own loops (swarical.portable).
"""

from __future__ import annotations

import numpy as np

from swarical.portable import row_dots as _dot


def closest_points(triangles: np.ndarray, points: np.ndarray) -> np.ndarray:
    """triangles (n, 3, 3), points (n, 3) -> (n, 3): on triangle i, the point closest to points[i]."""
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    ab, ac = b - a, c - a
    ap, bp, cp = points - a, points - b, points - c
    d1, d2 = _dot(ab, ap), _dot(ac, ap)
    d3, d4 = _dot(ab, bp), _dot(ac, bp)
    d5, d6 = _dot(ab, cp), _dot(ac, cp)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):  # a region's ratio is used only where its region holds
        inside = va + vb + vc
        out = a + ab * (vb / inside)[:, None] + ac * (vc / inside)[:, None]
        # The regions in reverse order of Ericson's tests, so that where several hold, his first one is kept.
        regions = (
            ((va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0),
             b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)))[:, None]),  # edge BC
            ((vb <= 0) & (d2 >= 0) & (d6 <= 0), a + ac * (d2 / (d2 - d6))[:, None]),  # edge AC
            ((d6 >= 0) & (d5 <= d6), c),  # vertex C
            ((vc <= 0) & (d1 >= 0) & (d3 <= 0), a + ab * (d1 / (d1 - d3))[:, None]),  # edge AB
            ((d3 >= 0) & (d4 <= d3), b),  # vertex B
            ((d1 <= 0) & (d2 <= 0), a),  # vertex A
        )
        for where, point in regions:
            out[where] = point[where]
    return out
