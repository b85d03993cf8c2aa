"""Edge-fit corner refinement: each side of the marker's black square is located where the image crosses the level
halfway between the marker's black and the paper's white, a straight line is fitted to those crossings, and the
corners are the lines' intersections.

Why: on a real photograph (OpenCV's `choriginal.jpg`, docs/SENSING.md) the ArUco contour corners sit 0.79 px and
CORNER_REFINE_SUBPIX's 0.43 px inside the corners that the board's chessboard saddles predict, so every marker looks
2-4 % small and far. A corner of a black square is not a saddle: blur rounds it, and a threshold below the half level
or a gradient window that takes in the rounded tip pulls it into the black. The half-level crossing of a straight,
symmetrically blurred edge has no such bias, and the sides are long enough to average the JPEG's noise. The half
level is taken in light: a gamma-encoded photograph needs its gamma (on that photograph 1.6 takes out the 0.17 px that
markers and black squares still share, which is probably the tone curve).
"""

from __future__ import annotations

import cv2
import numpy as np

_MIN_MODULE_PX = 1.5  # below this a marker cell is too thin to hold a profile inside the black border
_STEP_PX = 0.2
_SPAN = (0.2, 0.8)  # the part of each side sampled: away from the rounded corners
_MAX_REACH_PX = 4.0  # profiles reach this far either side of the current side: the start is within 2 px
_MAX_STATIONS = 64


def refine_edges(gray: np.ndarray, corners: np.ndarray, cells: float, iterations: int = 2,
                 gamma: float = 1.0) -> np.ndarray:
    """(4, 2) corners refined by edge fitting, in ArUco order; the input corners if the marker is too small or a side
    yields no straight edge (a refinement that cannot measure must not move them). `gamma`: the image's tone curve,
    pixel value proportional to light^(1/gamma); the half level is taken in light (1: linear, as rendered)."""
    start = np.asarray(corners, dtype=np.float64).reshape(4, 2)
    module = _side_px(start) / cells
    if module < _MIN_MODULE_PX:
        return start
    # work on a crop around the marker: the cost is the marker's, not the frame's
    pad = 4 * module + 2
    x0, y0 = np.maximum(np.floor(start.min(axis=0) - pad).astype(int), 0)
    x1, y1 = np.ceil(start.max(axis=0) + pad).astype(int) + 1
    image = gray[y0:y1, x0:x1].astype(np.float32)
    origin = np.array([x0, y0], dtype=np.float64)
    quad = start - origin
    for _ in range(iterations):
        module = _side_px(quad) / cells
        level = _half_level(image, quad, cells, gamma)
        lines = _fit_sides(image, quad, module, level)
        if lines is None:
            return start
        quad = np.array([_intersect(lines[k - 1], lines[k]) for k in range(4)])
        if not np.all(np.isfinite(quad)) or np.abs(quad + origin - start).max() > module:
            return start
    return quad + origin


def _side_px(quad: np.ndarray) -> float:
    return float(np.linalg.norm(quad - np.roll(quad, 1, axis=0), axis=1).mean())


def _half_level(image: np.ndarray, quad: np.ndarray, cells: float, gamma: float) -> float:
    """The pixel value halfway in light between the marker's black (10th percentile inside) and the paper's white
    (90th percentile of a ring half a cell to 1.5 cells outside the square)."""
    centre = quad.mean(axis=0)

    def polygon(scale: float) -> np.ndarray:
        return np.round(centre + (quad - centre) * scale).astype(np.int32)

    inside = np.zeros(image.shape, np.uint8)
    cv2.fillConvexPoly(inside, polygon(0.9), 1)
    ring = np.zeros(image.shape, np.uint8)
    cv2.fillConvexPoly(ring, polygon(1 + 3.0 / cells), 1)
    cv2.fillConvexPoly(ring, polygon(1 + 1.0 / cells), 0)
    if not inside.any() or not ring.any():
        return float("nan")
    black, white = _quantile(image[inside > 0], 0.1), _quantile(image[ring > 0], 0.9)
    if gamma == 1.0:
        return 0.5 * (black + white)
    return 255.0 * (0.5 * ((black / 255.0) ** gamma + (white / 255.0) ** gamma)) ** (1.0 / gamma)


def _quantile(values: np.ndarray, q: float) -> float:
    """np.percentile's lower value without its overhead (it costs half a millisecond a call)."""
    k = int(q * (len(values) - 1))
    return float(np.partition(values, k)[k])


def _fit_sides(image: np.ndarray, quad: np.ndarray, module: float,
               level: float) -> list[tuple[np.ndarray, np.ndarray]] | None:
    """(point, direction) of the line through each side's dark-to-bright half-level crossings (side k runs from
    corner k to k + 1); None if a side has fewer than three crossing profiles. All four sides are sampled in one
    remap: the cost is numpy's per-call overhead more than the arithmetic."""
    if not np.isfinite(level):
        return None
    reach = min(0.9 * module, _MAX_REACH_PX)  # inward, this stays inside the one-cell black border
    offsets = np.arange(-reach, reach + 1e-9, min(_STEP_PX, module / 10))
    ends = np.roll(quad, -1, axis=0)
    along = (ends - quad) / np.linalg.norm(ends - quad, axis=1, keepdims=True)
    normals = np.column_stack([along[:, 1], -along[:, 0]])
    outward = np.einsum("ij,ij->i", normals, (quad + ends) / 2 - quad.mean(axis=0)) >= 0
    normals[~outward] *= -1
    counts = [min(_MAX_STATIONS, max(6, int(np.linalg.norm(b - a) * 1.2))) for a, b in zip(quad, ends, strict=True)]
    side = np.repeat(np.arange(4), counts)
    stations = np.concatenate([np.linspace(*_SPAN, n) for n in counts])
    feet = quad[side] + (ends - quad)[side] * stations[:, None]
    normal = normals[side]
    height, width = image.shape
    inside = np.ones(len(feet), dtype=bool)
    for end in (feet - reach * normal, feet + reach * normal):  # a profile is a segment: its ends decide
        inside &= (end[:, 0] >= 0) & (end[:, 0] <= width - 1) & (end[:, 1] >= 0) & (end[:, 1] <= height - 1)
    map_x = (feet[:, 0:1] + offsets * normal[:, 0:1]).astype(np.float32)
    map_y = (feet[:, 1:2] + offsets * normal[:, 1:2]).astype(np.float32)
    profiles = cv2.remap(image, map_x, map_y, cv2.INTER_LINEAR)
    bright = profiles >= level
    rises = ~bright[:, :-1] & bright[:, 1:]
    nearest = np.where(rises, np.abs(offsets[:-1]), np.inf).argmin(axis=1)  # the rise nearest the current side
    rows = np.flatnonzero(inside & rises[np.arange(len(rises)), nearest])
    j = nearest[rows]
    low, high = profiles[rows, j], profiles[rows, j + 1]
    crossing = offsets[j] + (level - low) / (high - low) * (offsets[j + 1] - offsets[j])
    points = (feet[rows] + crossing[:, None] * normal[rows]).astype(np.float32)
    lines = []
    for k in range(4):
        mine = points[side[rows] == k]
        if len(mine) < 3:
            return None
        vx, vy, x0, y0 = cv2.fitLine(mine, cv2.DIST_HUBER, 0, 0.01, 0.01).ravel()
        lines.append((np.array([x0, y0], dtype=np.float64), np.array([vx, vy], dtype=np.float64)))
    return lines


def _intersect(first: tuple[np.ndarray, np.ndarray], second: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    (p, d), (q, e) = first, second
    try:
        t = np.linalg.solve(np.column_stack([d, -e]), q - p)
    except np.linalg.LinAlgError:
        return np.full(2, np.nan)
    return p + t[0] * d
