"""Digests of the planner's output for a fixed set of inputs and options, to show a speed change left plans unchanged.

Run the same command on two versions of the code and compare the lines: `.venv/bin/python bench/plan_digests.py
[--quick]` (run from outside the repository with PYTHONPATH=<other checkout> for the other version). Every line is
`case<TAB>digest<TAB>FLSs<TAB>seconds`; the digest is `planner.plan_file.plan_digest` (positions, trees, cameras,
options), so equal digests mean byte-identical plans.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / ".." / "shared" / "data"
CLOUDS = DATA / "pointclouds"
MESHES = DATA / "meshes"
REFERENCE = DATA / "reference-plans"

OPTION_SETS = {
    "default": {},
    "mst-chain": {"trees": "mst", "dark": "chain"},
    "kmeans-mst": {"connect_swarms": False, "trees": "mst", "dark": "chain"},
}


def cases(quick: bool) -> list[tuple[str, dict]]:
    """(name, PlanRequest keyword arguments) of every case."""
    inputs: list[tuple[str, dict]] = [
        ("skateboard-raw", {"input": str(CLOUDS / "skateboard_1372.xyz"), "axes": "zxy", "scale": 3.4}),
        ("chess408-raw", {"input": str(CLOUDS / "chess_408.xyz"), "axes": "zxy", "scale": 1.36}),
        ("dragon-raw", {"input": str(CLOUDS / "dragon_1147.xyz"), "axes": "zxy", "scale": 3.4}),
        ("grid-3m", {"input": "builtin:grid", "size_m": 3.0}),
        ("bunny-mesh", {"input": str(MESHES / "bunny_lowres_pybullet.obj")}),
        ("torus-1m", {"input": "builtin:torus"}),
    ]
    if not quick:
        inputs += [
            ("palm-raw", {"input": str(CLOUDS / "palm_725.xyz"), "axes": "zxy", "scale": 3.4}),
            ("racecar-mesh", {"input": str(MESHES / "quaternius_racecar.obj")}),
            ("spot-mesh", {"input": str(MESHES / "spot_triangulated.obj")}),
            ("chess-1m", {"input": "builtin:chess"}),
            ("grid-8m-g20", {"input": "builtin:grid", "size_m": 8.0, "group": 20}),
        ]
    out = [(f"{name}/{opts}", {**kwargs, **extra}) for name, kwargs in inputs for opts, extra in OPTION_SETS.items()]
    for group in (5, 50, 200):
        out.append((f"reference-g{group}", {
            "input": str(REFERENCE / f"skateboard_1372_{group}_spanning_2.txt"), "group": group, "scale": 0.034,
            "tmin_m": 0.0612, "tmax_m": 0.0782, "dark": "reference", "cameras": "reference"}))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer inputs")
    args = parser.parse_args()
    from planner.pipeline import PlanRequest, plan_from_input
    from planner.plan_file import plan_digest

    print(f"# planner from {Path(sys.modules['planner.pipeline'].__file__).parent}", flush=True)
    for name, kwargs in cases(args.quick):
        start = time.perf_counter()
        plan = plan_from_input(PlanRequest(**kwargs)).plan
        print(f"{name}\t{plan_digest(plan)}\t{plan.fls_count}\t{time.perf_counter() - start:.2f}", flush=True)


if __name__ == "__main__":
    main()
