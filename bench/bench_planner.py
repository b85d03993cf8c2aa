"""Planner timing: seconds per step for the skateboard (1372 FLSs), the race car mesh (≈3700) and 100k FLSs.

Run from the repository root: `.venv/bin/python bench/bench_planner.py [--quick]` (--quick skips the 100k cases).
Prints one Markdown table (best of --repeat runs for the small cases, one run for the large ones) plus the wall time
of the whole `hub plan` command for the skateboard, Python start-up included.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from planner.pipeline import PlanRequest, plan_from_input  # noqa: E402
from planner.stats import plan_statistics  # noqa: E402

DATA = ROOT / ".." / "shared" / "data"
SKATEBOARD = DATA / "pointclouds" / "skateboard_1372.xyz"
REFERENCE = DATA / "reference-plans" / "skateboard_1372_50_spanning_2.txt"
RACECAR = DATA / "meshes" / "quaternius_racecar.obj"
RACECAR_SIZE_M = 3.76  # longest side giving ≈ 3700 illuminating FLSs at [6, 8] cm
STEPS = ("load", "sample", "swarms", "trees", "dark", "cameras", "check")

SMALL = (
    ("skateboard 1372, reference import + rules", PlanRequest(str(REFERENCE), scale=0.034, tmin_m=0.0612,
                                                              tmax_m=0.0782, dark="reference", cameras="reference")),
    ("skateboard 1372 raw cloud, our rules", PlanRequest(str(SKATEBOARD), axes="zxy", scale=3.4)),
    (f"race car mesh at {RACECAR_SIZE_M} m, our rules", PlanRequest(str(RACECAR), size_m=RACECAR_SIZE_M)),
)
LARGE = (
    ("builtin:grid 22 m (99,225 points), our rules", PlanRequest("builtin:grid", size_m=22.0)),
    ("builtin:sphere 14.6 m (sampled), our rules", PlanRequest("builtin:sphere", size_m=14.6)),
)


def best_run(request: PlanRequest, repeat: int):
    runs = [plan_from_input(request) for _ in range(repeat)]
    return min(runs, key=lambda outcome: sum(outcome.seconds.values()))


def hub_plan_wall_seconds(repeat: int) -> tuple[float, float]:
    """(whole `hub plan` on the raw skateboard, `python -c pass`), best of `repeat`, seconds."""
    hub = [str(ROOT / ".venv" / "bin" / "hub"), "plan", str(SKATEBOARD), "--axes", "zxy", "--scale", "3.4"]
    with tempfile.TemporaryDirectory() as tmp:
        def wall(cmd: list[str]) -> float:
            best = float("inf")
            for _ in range(repeat):
                start = time.perf_counter()
                subprocess.run(cmd, check=True, capture_output=True)
                best = min(best, time.perf_counter() - start)
            return best

        return wall([*hub, "-o", os.path.join(tmp, "sk.plan")]), wall([sys.executable, "-c", "pass"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="skip the 100k-FLS cases")
    parser.add_argument("--repeat", type=int, default=5, help="runs of each small case (best is reported)")
    args = parser.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, Python "
          f"{platform.python_version()}")
    print("| case | FLSs (dark) | swarms | " + " | ".join(STEPS) + " | total s |")
    print("|---|---|---|" + "---|" * (len(STEPS) + 1))
    cases = [(name, request, args.repeat) for name, request in SMALL]
    if not args.quick:
        cases += [(name, request, 1) for name, request in LARGE]
    for name, request, repeat in cases:
        outcome = best_run(request, repeat)
        stats = plan_statistics(outcome.plan)
        cells = [f"{outcome.seconds[s]:.3f}" if s in outcome.seconds else "–" for s in STEPS]
        print(f"| {name} | {stats['fls']} ({stats['dark']}) | {stats['swarms']} | " + " | ".join(cells)
              + f" | {sum(outcome.seconds.values()):.3f} |", flush=True)
    hub, bare = hub_plan_wall_seconds(3)
    print(f"\n`hub plan` raw skateboard, whole command: {hub:.2f} s; bare Python start-up: {bare:.2f} s (best of 3)")


if __name__ == "__main__":
    main()
