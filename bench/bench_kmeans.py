"""k-means on a 100k-FLS cloud: the large-input path before (full KMeans from random seeds) and now (MiniBatchKMeans).

Run from the repository root: `.venv/bin/python bench/bench_kmeans.py [--size 22] [--skip-before]`. Both run in this
process on `builtin:grid` (99,225 FLSs at --size 22, G = 50, seed 0), one after the other; it prints wall and CPU
seconds, inertia (m²) and the spread of swarm sizes, then the before/after ratio. The full KMeans takes minutes on a
busy machine: --skip-before leaves it out.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from planner import swarms
from planner.builtins import grid_points
from planner.pipeline import DEFAULT_RANGE_M


def before(points: np.ndarray, k: int, seed: int) -> np.ndarray:
    """The large-input path before: Lloyd's iterations from k random FLSs (what `kmeans_swarms` did above the limit)."""
    from sklearn.cluster import KMeans

    return KMeans(n_clusters=k, random_state=seed, n_init=1, init="random").fit(points).labels_


def after(points: np.ndarray, group: int, seed: int) -> np.ndarray:
    return swarms.kmeans_swarms(points, group, seed).labels


def measure(name: str, run, points: np.ndarray) -> float:
    """Time `run()` (labels of `points`), print a table row, return the wall seconds."""
    wall, cpu = time.perf_counter(), time.process_time()
    labels = run()
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    sizes = np.bincount(labels)
    centres = np.array([points[labels == k].mean(axis=0) if sizes[k] else np.zeros(3) for k in range(len(sizes))])
    inertia = float(((points - centres[labels]) ** 2).sum())
    print(f"| {name} | {wall:.1f} | {cpu:.1f} | {inertia:.1f} | {sizes.min()}/{int(np.median(sizes))}/{sizes.max()} |",
          flush=True)
    return wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=float, default=22.0, help="grid side in metres (22: 99,225 FLSs)")
    parser.add_argument("--group", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--skip-before", action="store_true", help="leave out the full KMeans (minutes)")
    args = parser.parse_args()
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
