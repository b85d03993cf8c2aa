"""Paper step 1: a mesh (metres) becomes an FLS point cloud whose nearest-neighbour spacing lies in [Tmin, Tmax].

1. Densities from the sensor (paper 3.1): D_min = 1/(π·max(Tmax/2, R)²), D_max = 1/(π·max(Tmin/2, R)²); times the
   surface area they bound the FLS count, which we report.
2. Constrained Poisson-disk sampling (the paper's choice) with the budget ⌈area · D_min⌉ and the constraint that no
   two FLSs are closer than r = max(Tmin, 2R)·(1 + margin): a dense area-weighted random oversample thinned to a
   maximal independent set of the "closer than r" graph (Luby's rounds, vectorised). On real surfaces the constraint
   binds first (62–73 % of the budget fits on our meshes), so the count is what fits; the report gives both.
3. Relaxation: pairs closer than the band's low end are pushed apart, the ends of every link of the cloud's Euclidean
   MST longer than the band's high end are pulled together (so gaps close and fewer dark FLSs are needed), and every
   point is projected back onto the surface; repeated until ≥ 99.9 % of nearest-neighbour spacings are inside
   [Tmin, Tmax] and no MST link is longer than Tmax, or the iteration budget is spent.
All randomness comes from the generator passed in, so a seed gives the same cloud.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial import cKDTree

from planner.plan import TrackingSensor
from planner.spanning import euclidean_mst
from planner.triangles import closest_points

if TYPE_CHECKING:  # imported where a mesh is sampled: `nearest_spacing` (statistics of any plan) needs no trimesh
    import trimesh

RADIUS_MARGIN = 0.02
BAND_MARGIN = 0.01  # relaxation aims inside [Tmin·(1+m), Tmax·(1−m)] so float noise stays in [Tmin, Tmax]
OVERSAMPLE = 6.0  # random candidates per r² of area
MAX_ITERATIONS = 40
GOAL_FRACTION = 0.999
CANDIDATE_FACES = 8


@dataclass(frozen=True)
class SamplingReport:
    """What sampling achieved: the count, the paper's count bounds, and the nearest-neighbour spacing."""

    count: int
    area_m2: float
    count_min: float  # area · D_min
    count_max: float  # area · D_max
    iterations: int
    nn_in_range: float  # fraction of points whose nearest-neighbour distance lies in [Tmin, Tmax]
    mst_links_over_tmax: int  # links of the whole cloud's Euclidean MST longer than Tmax (each would need dark FLSs)
    nn_min_m: float
    nn_median_m: float
    nn_max_m: float


def densities(sensor: TrackingSensor) -> tuple[float, float]:
    """(D_min, D_max) in FLSs per m² (paper 3.1)."""
    r = sensor.fls_radius_m
    return (1.0 / (np.pi * max(sensor.tmax_m / 2, r) ** 2), 1.0 / (np.pi * max(sensor.tmin_m / 2, r) ** 2))


def nearest_spacing(points: np.ndarray) -> np.ndarray:
    """(n,) distance from each point to its nearest other point."""
    if len(points) < 2:
        return np.full(len(points), np.inf)
    return cKDTree(points).query(points, k=2)[0][:, 1]


def sample_mesh(mesh: trimesh.Trimesh, sensor: TrackingSensor,
                rng: np.random.Generator) -> tuple[np.ndarray, SamplingReport]:
    """FLS positions (n, 3) on `mesh` and the sampling report."""
    tmin, tmax = sensor.tmin_m, sensor.tmax_m
    surface = _Surface(mesh, max_edge=tmax)
    radius = max(tmin, 2 * sensor.fls_radius_m) * (1 + RADIUS_MARGIN)
    d_min, d_max = densities(sensor)
    area = float(surface.areas.sum())
    points = _poisson_disk(surface, radius, int(np.ceil(area * d_min)), rng)
    lo, hi = tmin * (1 + BAND_MARGIN), tmax * (1 - BAND_MARGIN)
    iterations = 0
    while True:
        moved, in_band, long_links = _relax(points, lo, hi, tmin, tmax)
        if (in_band >= GOAL_FRACTION and long_links == 0) or iterations == MAX_ITERATIONS:
            break
        points = surface.project(moved)
        iterations += 1
    spacing = nearest_spacing(points)
    return points, SamplingReport(
        count=len(points), area_m2=area, count_min=area * d_min, count_max=area * d_max, iterations=iterations,
        nn_in_range=in_band, mst_links_over_tmax=long_links, nn_min_m=float(spacing.min()),
        nn_median_m=float(np.median(spacing)), nn_max_m=float(spacing.max()))


class _Surface:
    """Uniform sampling of, and closest-point projection onto, a triangle mesh (no spatial-index dependency)."""

    def __init__(self, mesh: trimesh.Trimesh, max_edge: float) -> None:
        import trimesh

        vertices, faces = trimesh.remesh.subdivide_to_size(mesh.vertices, mesh.faces, max_edge=max_edge,
                                                           max_iter=20)
        self.triangles = np.asarray(vertices)[faces]
        cross = np.cross(self.triangles[:, 1] - self.triangles[:, 0], self.triangles[:, 2] - self.triangles[:, 0])
        self.areas = 0.5 * np.linalg.norm(cross, axis=1)
        self.centroids = self.triangles.mean(axis=1)
        self.kd = cKDTree(self.centroids)

    def random_points(self, count: int, rng: np.random.Generator) -> np.ndarray:
        face = rng.choice(len(self.areas), size=count, p=self.areas / self.areas.sum())
        u, v = rng.random(count), rng.random(count)
        flip = u + v > 1
        u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
        tri = self.triangles[face]
        return tri[:, 0] + u[:, None] * (tri[:, 1] - tri[:, 0]) + v[:, None] * (tri[:, 2] - tri[:, 0])

    def project(self, points: np.ndarray) -> np.ndarray:
        k = min(CANDIDATE_FACES, len(self.centroids))
        _dist, faces = self.kd.query(points, k=k)
        faces = faces.reshape(len(points), k)
        candidates = closest_points(self.triangles[faces.ravel()], np.repeat(points, k, axis=0))
        candidates = candidates.reshape(len(points), k, 3)
        gap = np.linalg.norm(candidates - points[:, None, :], axis=2)
        return candidates[np.arange(len(points)), np.argmin(gap, axis=1)]


def _poisson_disk(surface: _Surface, radius: float, target: int, rng: np.random.Generator) -> np.ndarray:
    """A maximal subset of a dense random oversample with no two points closer than `radius`, at most `target`."""
    count = max(16, int(np.ceil(OVERSAMPLE * surface.areas.sum() / radius**2)), 4 * target)
    candidates = surface.random_points(count, rng)
    pairs = cKDTree(candidates).query_pairs(radius, output_type="ndarray")
    priority = rng.permutation(count)
    state = np.zeros(count, dtype=np.int8)  # 0 undecided, 1 chosen, 2 dropped
    while (state == 0).any():
        live = pairs[(state[pairs[:, 0]] == 0) & (state[pairs[:, 1]] == 0)]
        best = np.full(count, -1)
        np.maximum.at(best, live[:, 0], priority[live[:, 1]])
        np.maximum.at(best, live[:, 1], priority[live[:, 0]])
        chosen = (state == 0) & (priority > best)
        state[chosen] = 1
        touched = pairs[chosen[pairs[:, 0]] | chosen[pairs[:, 1]]].ravel()
        state[touched[state[touched] == 0]] = 2
    chosen = candidates[state == 1]
    if len(chosen) > target:  # more fit than the density budget: keep a random `target` of them
        chosen = chosen[np.sort(rng.choice(len(chosen), size=target, replace=False))]
    return chosen


def _relax(points: np.ndarray, lo: float, hi: float, tmin: float,
           tmax: float) -> tuple[np.ndarray, float, int]:
    """One relaxation step: push pairs closer than `lo` apart and pull together the ends of every link of the cloud's
    Euclidean MST longer than `hi` (this closes gaps the swarm-tree and FLS-trees would otherwise bridge with dark
    FLSs). Returns the moved points, and for the input points the fraction of nearest-neighbour spacings in
    [tmin, tmax] and the number of MST links longer than tmax."""
    moved = points.copy()
    pairs = cKDTree(points).query_pairs(lo, output_type="ndarray")
    if len(pairs):
        _spring(points, moved, pairs[:, 0], pairs[:, 1], lo)
    rows, cols = euclidean_mst(points)
    length = np.linalg.norm(points[rows] - points[cols], axis=1)
    far = length > hi
    _spring(points, moved, rows[far], cols[far], hi)
    spacing = nearest_spacing(points)
    in_band = float(np.mean((spacing >= tmin) & (spacing <= tmax)))
    return moved, in_band, int((length > tmax).sum())


def _spring(points: np.ndarray, moved: np.ndarray, a: np.ndarray, b: np.ndarray, rest: float) -> None:
    """Move both ends of each pair (a, b) half-way toward distance `rest` (accumulated into `moved`)."""
    delta = points[a] - points[b]
    dist = np.maximum(np.linalg.norm(delta, axis=1), 1e-12)
    step = delta * ((rest - dist) / (2 * dist))[:, None]
    np.add.at(moved, a, step)
    np.add.at(moved, b, -step)
