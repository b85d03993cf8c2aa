"""Camera type per FLS (top, side or bottom), chosen so the FLS's camera sees the FLS it localizes against.

Each localizing FLS has one target: its anchor if it is a primary of a non-root swarm, else its FLS-tree parent.
The root FLS of swarm 0 localizes against nobody and is given a side camera (as the reference counts it).
  fov        (ours) the first of side, top, bottom whose field of view (sensing.visibility, the plan's lens) holds the
             target; when none does, the type whose view axis is angularly closest, and the link is reported unseen
  reference  the dominant axis of the heading: +Z top, −Z bottom, X or Y side (SPEC 2.8; no field of view)
"""

from __future__ import annotations

import math

import numpy as np

from planner.layout import Layout
from planner.plan import CAMERA_TYPES, NO_FLS
from sensing.visibility import Lens, camera_sees, cosine_from_up, get_lens
from swarical.portable import arctan2

CAMERA_RULES = ("fov", "reference")
SIDE = CAMERA_TYPES.index("side")
TOP = CAMERA_TYPES.index("top")
BOTTOM = CAMERA_TYPES.index("bottom")


def link_targets(parent: np.ndarray, anchor: np.ndarray) -> np.ndarray:
    """(N,) the FLS each FLS localizes against (anchor for primaries, else parent; NO_FLS for the overall root)."""
    return np.where(anchor != NO_FLS, anchor, parent)


def headings(positions: np.ndarray, parent: np.ndarray, anchor: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(localizing FLS ids, (k, 3) vectors from each to its target)."""
    target = link_targets(parent, anchor)
    fids = np.flatnonzero(target != NO_FLS)
    return fids, positions[target[fids]] - positions[fids]


def assign_cameras(layout: Layout, rule: str, lens: str) -> tuple[np.ndarray, np.ndarray]:
    """(N,) int8 camera type per FLS and the ids of localizing FLSs whose target no camera type can see."""
    fids, vectors = headings(layout.positions, layout.parent, layout.anchor)
    camera = np.full(layout.fls_count, SIDE, dtype=np.int8)
    if rule == "reference":
        dominant = np.argmax(np.abs(vectors), axis=1)
        up = vectors[np.arange(len(fids)), dominant] > 0
        camera[fids] = np.where(dominant == 2, np.where(up, TOP, BOTTOM), SIDE)
        return camera, fids[~camera_sees(camera[fids], vectors, lens)]
    if rule != "fov":
        raise ValueError(f"unknown camera rule {rule!r}")
    chosen = np.full(len(fids), -1, dtype=np.int8)
    for kind in (SIDE, TOP, BOTTOM):
        free = chosen < 0
        sees = camera_sees(np.full(int(free.sum()), kind, dtype=np.int8), vectors[free], lens)
        chosen[np.flatnonzero(free)[sees]] = kind
    unseen = chosen < 0
    chosen[unseen] = _closest_view(vectors[unseen], get_lens(lens))
    camera[fids] = chosen
    return camera, fids[unseen]


def seen_by_some_camera(vectors: np.ndarray, lens: str | Lens) -> np.ndarray:
    """(n,) bool: whether some camera type (top, side or bottom) sees along each vector; the test is symmetric, so
    it says whether either end of a link can be given a camera that sees the other.

    The union of `camera_sees` over the three types, computed in one pass: the planner calls it once per link
    candidate, so `camera_sees`' per-call set-up was most of a plan's time (tests check both agree)."""
    lens = get_lens(lens)
    v = np.asarray(vectors, dtype=float).reshape(-1, 3)
    cos_up, seeable = cosine_from_up(v)
    top_or_bottom = np.abs(cos_up) >= math.cos(math.radians(lens.hfov_deg / 2))
    return (top_or_bottom | (np.abs(cos_up) <= math.sin(math.radians(lens.vfov_deg / 2)))) & seeable


def _closest_view(vectors: np.ndarray, lens: Lens) -> np.ndarray:
    """For targets no camera sees: the type whose field of view misses them by the smallest angle."""
    elevation = arctan2(vectors[:, 2], np.hypot(vectors[:, 0], vectors[:, 1]))
    half_h, half_v = np.radians(lens.hfov_deg / 2), np.radians(lens.vfov_deg / 2)
    miss = np.column_stack([np.abs(elevation) - half_v, np.pi / 2 - elevation - half_h,
                            np.pi / 2 + elevation - half_h])
    return np.array([SIDE, TOP, BOTTOM], dtype=np.int8)[np.argmin(miss, axis=1)]
