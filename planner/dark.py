"""Dark standby FLSs (paper step 2, last paragraph): wherever a localizing→anchor link is longer than Tmax, insert
dark FLSs between them so that every link becomes shorter.

Rules, one insertion routine:
  chain      (ours) n = ⌈d/Tmax⌉ − 1 dark FLSs on a circular arc over the link with n + 1 equal legs of length
             max((Tmin+Tmax)/2, d/(n+1)) ≤ Tmax; the arc's side is chosen among 12 rotations about the link to
             maximise clearance from every other FLS (≥ Tmin wherever possible).
  sighted    (ours, default) chain, with the arc's side chosen first for clearance ≥ Tmin, then for the most legs some
             camera type sees (`planner.cameras.seen_by_some_camera`, the plan's lens); then every link that no camera
             type sees gets one dark FLS off it whose two legs lie in [Tmin, Tmax] and are both seen (of 7 × 7 leg
             lengths × 48 directions: Tmin clear of other FLSs, then shortest legs, then most clear), where such a
             point exists; links where none does stay as they are.
  reference  the reference's single apex (SPEC 2.7): one dark FLS per long link at the apex of an isosceles triangle
             with legs max((Tmin+Tmax+slack)/2, d/2), off the link along a normal built from y/z only (for a link
             parallel to x, where the reference yields NaN, we use −y).
A dark FLS on an FLS-tree link joins that swarm; on a swarm-tree link it joins the anchor's (parent) swarm. New ids
are handed out from N upward, FLS-tree links first (in `fls_link_order`), then swarm-tree links (sighted: one such
pass for long links, then one for unseen links).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from planner.cameras import seen_by_some_camera
from planner.layout import Layout
from swarical.portable import length

DARK_RULES = ("sighted", "chain", "reference", "none")
REFERENCE_LEG_SLACK_PU = 0.1  # the reference adds 0.1 planner units to Tmin + Tmax before halving
_BOW_DIRECTIONS = 12
_DETOUR_DIRECTIONS = 48
_DETOUR_LEGS = np.linspace(0.05, 0.95, 7)  # leg lengths tried (each leg), as fractions of the way from Tmin to Tmax

# (start, end) -> (k, 3) chain points from start toward end (k = 0: leave the link as it is)
ChainMaker = Callable[[np.ndarray, np.ndarray], np.ndarray]
# (starts (k, 3), ends (k, 3)) -> (k,) bool: which links need dark FLSs (all links at once: one call, not k)
LinkTest = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class DarkReport:
    """What insertion did: dark FLSs added, and chain points that could not be kept Tmin clear of other FLSs."""

    added: int
    crowded: int


def insert_dark(layout: Layout, rule: str, tmin_m: float, tmax_m: float, leg_slack_m: float = 0.0,
                lens: str | None = None) -> tuple[Layout, DarkReport]:
    """Apply dark-FLS `rule` ("sighted", "chain", "reference" or "none") to every link longer than `tmax_m` (and,
    for "sighted", which needs `lens`, to every link no camera type sees)."""
    if rule == "none":
        return layout, DarkReport(0, 0)
    crowded = 0

    def long_link(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.linalg.norm(b - a, axis=1) > tmax_m

    if rule == "reference":
        def make_chain(a: np.ndarray, b: np.ndarray) -> np.ndarray:
            return _reference_apex(a, b, tmin_m, tmax_m, leg_slack_m)
    elif rule in ("chain", "sighted"):
        if rule == "sighted" and lens is None:
            raise ValueError("the sighted dark rule needs a lens")
        illuminated, placed = cKDTree(layout.positions), _Placed()
        chain_lens = lens if rule == "sighted" else None

        def make_chain(a: np.ndarray, b: np.ndarray) -> np.ndarray:
            nonlocal crowded
            points, clear = _clear_arc(a, b, illuminated, placed, tmin_m, tmax_m, chain_lens)
            crowded += int(not clear)
            return points
    else:
        raise ValueError(f"unknown dark rule {rule!r}")
    result = _insert(layout, long_link, make_chain)
    if rule == "sighted":
        around = cKDTree(result.positions)

        def unseen_link(a: np.ndarray, b: np.ndarray) -> np.ndarray:
            return ~seen_by_some_camera(b - a, lens)

        def make_detour(a: np.ndarray, b: np.ndarray) -> np.ndarray:
            nonlocal crowded
            points, clear = _seen_detour(a, b, around, placed, tmin_m, tmax_m, lens)
            crowded += int(not clear)
            return points

        result = _insert(result, unseen_link, make_detour)
    return result, DarkReport(result.fls_count - layout.fls_count, crowded)


def _insert(layout: Layout, needs_dark: LinkTest, make_chain: ChainMaker) -> Layout:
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
        if not len(points):
            return end
        ids = list(range(n + len(added_points), n + len(added_points) + len(points)))
        added_points.extend(points)
        new_swarm.extend([sid] * len(points))
        new_parent.extend([*ids[1:], end])
        return ids[0]

    # every link's ends are FLSs of `layout` (a link is only re-pointed when it is visited), so test them all at once
    children, primaries = layout.fls_link_order, layout.swarm_link_order
    fls_dark = needs_dark(layout.positions[children], layout.positions[parent[children]])
    swarm_dark = needs_dark(layout.positions[primaries], layout.positions[anchor[primaries]])
    for child in children[fls_dark]:
        parent[child] = add_chain(int(child), int(parent[child]), int(swarm[child]))
    for primary in primaries[swarm_dark]:
        a = int(anchor[primary])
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
    half = length(d) / 2
    leg = max((tmin_m + tmax_m + slack_m) / 2, half)
    if abs(d[0]) < abs(d[1]) and abs(d[0]) < abs(d[2]):
        normal = np.array([0.0, -d[2], d[1]])
    else:
        normal = np.array([0.0, d[2], -d[1]])
    if not length(normal) > 0:  # the reference divides by zero here (an x-parallel link); we bow along -y
        normal = np.array([0.0, -1.0, 0.0])
    normal /= length(normal)
    return ((start + end) / 2 + normal * np.sqrt(leg * leg - half * half))[None, :]


def arc_points(start: np.ndarray, end: np.ndarray, legs: int, leg_m: float, bow: np.ndarray) -> np.ndarray:
    """The `legs - 1` interior points of a circular arc from start to end, bowed toward unit vector `bow` (⟂ the
    chord), cut into `legs` equal chords of length `leg_m` (≥ chord / legs)."""
    chord = length(end - start)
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

    def distances(self, points: np.ndarray) -> np.ndarray:
        """(k,) distance from each of `points` to the nearest placed dark FLS (inf if none)."""
        best = self.tree.query(points)[0] if self.tree is not None else np.full(len(points), np.inf)
        if self.recent:
            best = np.minimum(best, cKDTree(np.array(self.recent)).query(points)[0])
        return best

    def distance(self, points: np.ndarray) -> float:
        """Smallest distance from `points` to any placed dark FLS (inf if none)."""
        return float(self.distances(points).min())


def _perpendicular_frame(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors perpendicular to unit vector `u` and to each other."""
    e1 = np.cross(u, np.eye(3)[int(np.argmin(np.abs(u)))])
    e1 /= length(e1)
    return e1, np.cross(u, e1)


def _clear_arc(start: np.ndarray, end: np.ndarray, illuminated: cKDTree, placed: _Placed, tmin_m: float,
               tmax_m: float, lens: str | None = None) -> tuple[np.ndarray, bool]:
    """The arc of most clearance; with `lens`: of clearance ≥ Tmin first, then of the most legs some camera sees."""
    chord = length(end - start)
    legs = int(np.ceil(chord / tmax_m))
    leg = max((tmin_m + tmax_m) / 2, chord / legs)
    e1, e2 = _perpendicular_frame((end - start) / chord)
    best, best_score = None, (-1.0,)
    for angle in np.arange(_BOW_DIRECTIONS) * (2 * np.pi / _BOW_DIRECTIONS):
        points = arc_points(start, end, legs, leg, np.cos(angle) * e1 + np.sin(angle) * e2)
        clearance = min(float(illuminated.query(points)[0].min()), placed.distance(points))
        score: tuple[float, ...] = (clearance,)
        if lens is not None:
            path = np.vstack([start, points, end])
            score = (float(clearance >= tmin_m * (1 - 1e-9)), float(seen_by_some_camera(np.diff(path, axis=0),
                                                                                           lens).sum()), clearance)
        if _better(score, best_score):
            best, best_score = points, score
    placed.add(best)
    return best, best_score[-1] >= tmin_m * (1 - 1e-9)


def _better(score: tuple[float, ...], best: tuple[float, ...]) -> bool:
    """Lexicographically larger, the last entry (a clearance) by more than 1e-12 m."""
    if score[:-1] != best[:-1]:
        return score[:-1] > best[:-1]
    return score[-1] > best[-1] + 1e-12


def _seen_detour(start: np.ndarray, end: np.ndarray, around: cKDTree, placed: _Placed, tmin_m: float, tmax_m: float,
                 lens: str) -> tuple[np.ndarray, bool]:
    """(1, 3) one dark FLS with both legs in [Tmin, Tmax] and seen by some camera type, and whether it is Tmin clear of
    every other FLS; (0, 3) and True when no candidate has both legs seen. Candidates: every pair of leg lengths of
    `_DETOUR_LEGS` × `_DETOUR_DIRECTIONS` points on the circle where spheres of those radii about the ends meet.
    Preference: Tmin clear, then the shortest pair of legs (the sensor's error grows with distance), then the most
    clearance."""
    chord = length(end - start)
    u = (end - start) / chord
    leg = tmin_m + (tmax_m - tmin_m) * _DETOUR_LEGS
    near, far = (g.ravel() for g in np.meshgrid(leg, leg, indexing="ij"))
    along = (chord * chord + near * near - far * far) / (2 * chord)
    lift_sq = near * near - along * along
    fits = lift_sq > 0
    near, far, along, lift = near[fits], far[fits], along[fits], np.sqrt(lift_sq[fits])
    e1, e2 = _perpendicular_frame(u)
    angles = np.arange(_DETOUR_DIRECTIONS) * (2 * np.pi / _DETOUR_DIRECTIONS)
    bows = np.outer(np.cos(angles), e1) + np.outer(np.sin(angles), e2)
    candidates = (start + along[:, None, None] * u + lift[:, None, None] * bows[None, :, :]).reshape(-1, 3)
    total = np.repeat(near + far, len(bows))
    ok = seen_by_some_camera(candidates - start, lens) & seen_by_some_camera(end - candidates, lens)
    if not ok.any():
        return np.empty((0, 3)), True
    candidates, total = candidates[ok], total[ok]
    clearance = np.minimum(around.query(candidates)[0], placed.distances(candidates))
    clear = clearance >= tmin_m * (1 - 1e-9)
    best = int(np.lexsort((-clearance, total, ~clear))[0])
    placed.add(candidates[best:best + 1])
    return candidates[best:best + 1], bool(clear[best])
