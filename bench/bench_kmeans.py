"""k-means on a 100k-FLS cloud: the large-input path before (full KMeans from random seeds) and now (MiniBatchKMeans);
with --small, the paper's clouds: scikit-learn's KMeans (what plans use) against scipy's kmeans2 (k-means++ seeds,
Lloyd's until no label changes), which would spare `hub plan` the import of scikit-learn.

Run from the repository root: `.venv/bin/python bench/bench_kmeans.py [--size 22] [--skip-before] [--small]`. Both
large runs go in this process on `builtin:grid` (99,225 FLSs at --size 22, G = 50, seed 0), one after the other; it
prints wall and CPU seconds, inertia (m²) and the spread of swarm sizes, then the before/after ratio. The full KMeans
takes minutes on a busy machine: --skip-before leaves it out. --small prints the same columns for the raw skateboard
and chess 408 clouds (seeds 0-4), then the import time of each k-means beside the planner in fresh interpreters.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from functools import partial
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from planner import shapes, swarms
from planner.builtins import grid_points
from planner.pipeline import DEFAULT_RANGE_M

CLOUDS = Path(__file__).resolve().parents[2] / "shared" / "data" / "pointclouds"
SMALL = (("skateboard 1372 raw", CLOUDS / "skateboard_1372.xyz", 3.4),
         ("chess 408 raw", CLOUDS / "chess_408.xyz", 1.36))  # name, cloud, --scale (with --axes zxy)
IMPORTS = {"planner + scikit-learn KMeans": "import planner.pipeline, sklearn.cluster",
           "planner + scipy kmeans2": "import planner.pipeline, scipy.cluster.vq",
           "planner alone": "import planner.pipeline"}


def before(points: np.ndarray, k: int, seed: int) -> np.ndarray:
    """The large-input path before: Lloyd's iterations from k random FLSs (what `kmeans_swarms` did above the limit)."""
    from sklearn.cluster import KMeans

    return KMeans(n_clusters=k, random_state=seed, n_init=1, init="random").fit(points).labels_


def after(points: np.ndarray, group: int, seed: int) -> np.ndarray:
    return swarms.kmeans_swarms(points, group, seed).labels


def sklearn_kmeans(points: np.ndarray, k: int, seed: int) -> np.ndarray:
    from sklearn.cluster import KMeans

    return KMeans(n_clusters=k, random_state=seed, n_init=1, init="k-means++").fit(points).labels_


def scipy_kmeans2(points: np.ndarray, k: int, seed: int) -> np.ndarray:
    """kmeans2 runs a fixed number of Lloyd's steps: one step at a time until no label changes (≤ 300, as KMeans)."""
    from scipy.cluster.vq import kmeans2

    centres, labels = kmeans2(points, k, iter=1, minit="++", seed=np.random.default_rng(seed), missing="raise")
    for _ in range(300):
        centres, new = kmeans2(points, centres, iter=1, minit="matrix", missing="raise")
        if np.array_equal(new, labels):
            break
        labels = new
    return labels


def import_seconds(code: str, runs: int) -> tuple[float, float]:
    """Best of `runs` fresh interpreters running `code`: its wall seconds, and its CPU seconds less a bare one's."""
    def once(c: str) -> tuple[float, float]:
        probe = (f"import time, resource; t = time.perf_counter(); {c}; w = time.perf_counter() - t; "
                 "u = resource.getrusage(resource.RUSAGE_SELF); print(w, u.ru_utime + u.ru_stime)")
        out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True,
                             cwd=Path(__file__).resolve().parents[1]).stdout.split()
        return float(out[0]), float(out[1])

    best = [float("inf"), float("inf")]
    for _ in range(runs):
        (w, c), (_w0, c0) = once(code), once("pass")
        best = [min(best[0], w), min(best[1], c - c0)]
    return best[0], best[1]


def small_inputs(group: int) -> None:
    print("| cloud, seed | k-means | wall s | CPU s | inertia m² | swarm size min/median/max |")
    print("|---|---|---|---|---|---|")
    for name, path, scale in SMALL:
        points = shapes.load_shape(str(path), size_m=None, scale=scale, axes="zxy", grid_spacing_m=0.07).points
        k = swarms.swarm_count(len(points), group)
        for seed in range(5):
            for label, run in (("scikit-learn KMeans", sklearn_kmeans), ("scipy kmeans2", scipy_kmeans2)):
                measure(f"{name}, {seed} | {label}", partial(run, points, k, seed), points)
    print("\nimports in a fresh interpreter, best of 7: wall s / CPU s beyond a bare interpreter's")
    for name, code in IMPORTS.items():
        wall, cpu = import_seconds(code, 7)
        print(f"  {name}: {wall:.3f} / {cpu:.3f}")


def measure(name: str, run, points: np.ndarray) -> float:
    """Time `run()` (labels of `points`), print a table row, return the wall seconds."""
    wall, cpu = time.perf_counter(), time.process_time()
    labels = run()
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    sizes = np.bincount(labels)
    centres = np.array([points[labels == k].mean(axis=0) if sizes[k] else np.zeros(3) for k in range(len(sizes))])
    inertia = float(((points - centres[labels]) ** 2).sum())
    print(f"| {name} | {wall:.3f} | {cpu:.3f} | {inertia:.1f} | {sizes.min()}/{int(np.median(sizes))}/{sizes.max()} |",
          flush=True)
    return wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=float, default=22.0, help="grid side in metres (22: 99,225 FLSs)")
    parser.add_argument("--group", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--skip-before", action="store_true", help="leave out the full KMeans (minutes)")
    parser.add_argument("--small", action="store_true", help="the paper's clouds: KMeans against scipy's kmeans2")
    args = parser.parse_args()
    if args.small:
        sklearn_kmeans(np.random.default_rng(0).random((100, 3)), 2, 0)  # imports out of the timings
        scipy_kmeans2(np.random.default_rng(0).random((100, 3)), 2, 0)
        print(f"load average {' '.join(f'{x:.1f}' for x in os.getloadavg())}")
        small_inputs(args.group)
        print(f"load average at the end {' '.join(f'{x:.1f}' for x in os.getloadavg())}")
        return
    points = grid_points(args.size, sum(DEFAULT_RANGE_M) / 2)
    k = swarms.swarm_count(len(points), args.group)
    swarms.kmeans_swarms(points[:100], args.group, args.seed)  # scikit-learn's imports out of the timings
    print(f"{len(points)} FLSs, {k} swarms, {os.cpu_count()} CPUs, load average "
          f"{' '.join(f'{x:.1f}' for x in os.getloadavg())}")
    print("| k-means | wall s | CPU s | inertia m² | swarm size min/median/max |")
    print("|---|---|---|---|---|")
    new = measure("MiniBatchKMeans (now, above KMEANS_PP_LIMIT)", lambda: after(points, args.group, args.seed), points)
    if not args.skip_before:
        old = measure("KMeans, random seeds (before)", lambda: before(points, k, args.seed), points)
        print(f"\nwall ratio before / now: {old / new:.1f}×")
    print(f"load average at the end {' '.join(f'{x:.1f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
