"""Dark standby FLSs (paper step 2, last paragraph): wherever a localizing→anchor link is longer than Tmax, insert
dark FLSs between them so that every link becomes shorter.

Two rules, one insertion routine:
  chain      (ours) n = ⌈d/Tmax⌉ − 1 dark FLSs on a circular arc over the link with n + 1 equal legs of length
             max((Tmin+Tmax)/2, d/(n+1)) ≤ Tmax; the arc's side is chosen among 12 rotations about the link to
             maximise clearance from every other FLS (≥ Tmin wherever possible).
  reference  the reference's single apex (SPEC 2.7): one dark FLS per long link at the apex of an isosceles triangle
             with legs max((Tmin+Tmax+slack)/2, d/2), off the link along a normal built from y/z only (for a link
             parallel to x, where the reference yields NaN, we use −y).
A dark FLS on an FLS-tree link joins that swarm; on a swarm-tree link it joins the anchor's (parent) swarm. New ids
are handed out from N upward, FLS-tree links first (in `fls_link_order`), then swarm-tree links.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from planner.layout import Layout

DARK_RULES = ("chain", "reference", "none")
REFERENCE_LEG_SLACK_PU = 0.1  # the reference adds 0.1 planner units to Tmin + Tmax before halving
_BOW_DIRECTIONS = 12

# (start, end) -> (k, 3) chain points from start toward end
ChainMaker = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class DarkReport:
    """What insertion did: dark FLSs added, and chain points that could not be kept Tmin clear of other FLSs."""

    added: int
    crowded: int


def insert_dark(layout: Layout, rule: str, tmin_m: float, tmax_m: float,
                leg_slack_m: float = 0.0) -> tuple[Layout, DarkReport]:
    """Apply dark-FLS `rule` ("chain", "reference" or "none") to every link longer than `tmax_m`."""
    if rule == "none":
        return layout, DarkReport(0, 0)
    crowded = 0
    if rule == "reference":
        def make_chain(a: np.ndarray, b: np.ndarray) -> np.ndarray:
            return _reference_apex(a, b, tmin_m, tmax_m, leg_slack_m)
    elif rule == "chain":
        illuminated, placed = cKDTree(layout.positions), _Placed()

        def make_chain(a: np.ndarray, b: np.ndarray) -> np.ndarray:
            nonlocal crowded
            points, clear = _clear_arc(a, b, illuminated, placed, tmin_m, tmax_m)
            crowded += int(not clear)
            return points
    else:
        raise ValueError(f"unknown dark rule {rule!r}")
    result = _insert(layout, tmax_m, make_chain)
    return result, DarkReport(result.fls_count - layout.fls_count, crowded)


def _insert(layout: Layout, tmax_m: float, make_chain: ChainMaker) -> Layout:
    swarm, parent, anchor = layout.swarm.copy(), layout.parent.copy(), layout.anchor.copy()
    added_points: list[np.ndarray] = []
    new_swarm: list[int] = []
    new_parent: list[int] = []
    n = layout.fls_count

    def position(fid: int) -> np.ndarray:
        return layout.positions[fid] if fid < n else added_points[fid - n]

    def add_chain(start: int, end: int, sid: int) -> int:
        """Dark FLSs from `start` toward `end` in swarm `sid`, linked end-ward; returns the id `start` now uses."""
        points = make_chain(position(start), position(end))
        ids = list(range(n + len(added_points), n + len(added_points) + len(points)))
        added_points.extend(points)
        new_swarm.extend([sid] * len(points))
        new_parent.extend([*ids[1:], end])
        return ids[0]

    for child in layout.fls_link_order:
        p = int(parent[child])
        if np.linalg.norm(position(p) - position(int(child))) > tmax_m:
            parent[child] = add_chain(int(child), p, int(swarm[child]))
    for primary in layout.swarm_link_order:
        a = int(anchor[primary])
        if np.linalg.norm(position(a) - position(int(primary))) > tmax_m:
            anchor[primary] = add_chain(int(primary), a, int(swarm[a]))
    added = len(added_points)
    return Layout(
        positions=np.vstack([layout.positions, np.array(added_points).reshape(-1, 3)]),
        dark=np.concatenate([layout.dark, np.ones(added, dtype=bool)]),
        swarm=np.concatenate([swarm, np.array(new_swarm, dtype=np.int32)]),
        parent=np.concatenate([parent, np.array(new_parent, dtype=np.int32)]),
        anchor=np.concatenate([anchor, np.full(added, -1, dtype=np.int32)]), swarm_parent=layout.swarm_parent,
        fls_link_order=np.concatenate([layout.fls_link_order, np.arange(n, n + added)]),
        swarm_link_order=layout.swarm_link_order,
    )


def _reference_apex(start: np.ndarray, end: np.ndarray, tmin_m: float, tmax_m: float,
                    slack_m: float) -> np.ndarray:
    d = end - start
    half = np.linalg.norm(d) / 2
    leg = max((tmin_m + tmax_m + slack_m) / 2, half)
    if abs(d[0]) < abs(d[1]) and abs(d[0]) < abs(d[2]):
        normal = np.array([0.0, -d[2], d[1]])
    else:
        normal = np.array([0.0, d[2], -d[1]])
    if not np.linalg.norm(normal) > 0:  # the reference divides by zero here (an x-parallel link); we bow along -y
        normal = np.array([0.0, -1.0, 0.0])
    normal /= np.linalg.norm(normal)
    return ((start + end) / 2 + normal * np.sqrt(leg * leg - half * half))[None, :]


def arc_points(start: np.ndarray, end: np.ndarray, legs: int, leg_m: float, bow: np.ndarray) -> np.ndarray:
    """The `legs - 1` interior points of a circular arc from start to end, bowed toward unit vector `bow` (⟂ the
    chord), cut into `legs` equal chords of length `leg_m` (≥ chord / legs)."""
    chord = np.linalg.norm(end - start)
    u = (end - start) / chord
    ratio = chord / leg_m  # = sin(legs·θ/2) / sin(θ/2), decreasing in θ on (0, 2π/legs)
    if ratio >= legs * (1 - 1e-12):
        return start + np.outer(np.arange(1, legs) / legs, end - start)
    lo, hi = 0.0, 2 * np.pi / legs
    for _ in range(60):
        theta = (lo + hi) / 2
        if np.sin(legs * theta / 2) / np.sin(theta / 2) > ratio:
            lo = theta
        else:
            hi = theta
    theta = (lo + hi) / 2
    radius = leg_m / (2 * np.sin(theta / 2))
    total = legs * theta
    centre = (start + end) / 2 - bow * radius * np.cos(total / 2)
    angles = -total / 2 + theta * np.arange(1, legs)
    return centre + radius * (np.outer(np.sin(angles), u) + np.outer(np.cos(angles), bow))


class _Placed:
    """Dark FLSs placed so far, for clearance queries: a KD-tree rebuilt every `batch` additions plus a short list."""

    def __init__(self, batch: int = 256) -> None:
        self.batch = batch
        self.indexed = np.empty((0, 3))
        self.tree: cKDTree | None = None
        self.recent: list[np.ndarray] = []

    def add(self, points: np.ndarray) -> None:
        self.recent.extend(points)
        if len(self.recent) >= self.batch:
            self.indexed = np.vstack([self.indexed, np.array(self.recent)])
            self.tree, self.recent = cKDTree(self.indexed), []

    def distance(self, points: np.ndarray) -> float:
        """Smallest distance from `points` to any placed dark FLS (inf if none)."""
        best = float(self.tree.query(points)[0].min()) if self.tree is not None else np.inf
        if self.recent:
            gaps = np.linalg.norm(points[:, None, :] - np.array(self.recent)[None, :, :], axis=2)
            best = min(best, float(gaps.min()))
        return best


def _clear_arc(start: np.ndarray, end: np.ndarray, illuminated: cKDTree, placed: _Placed, tmin_m: float,
               tmax_m: float) -> tuple[np.ndarray, bool]:
    chord = float(np.linalg.norm(end - start))
    legs = int(np.ceil(chord / tmax_m))
    leg = max((tmin_m + tmax_m) / 2, chord / legs)
    u = (end - start) / chord
    e1 = np.cross(u, np.eye(3)[int(np.argmin(np.abs(u)))])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(u, e1)
    best, best_clearance = None, -1.0
    for angle in np.arange(_BOW_DIRECTIONS) * (2 * np.pi / _BOW_DIRECTIONS):
        points = arc_points(start, end, legs, leg, np.cos(angle) * e1 + np.sin(angle) * e2)
        clearance = min(float(illuminated.query(points)[0].min()), placed.distance(points))
        if clearance > best_clearance + 1e-12:
            best, best_clearance = points, clearance
    placed.add(best)
    return best, best_clearance >= tmin_m * (1 - 1e-9)
