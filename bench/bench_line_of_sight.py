"""Line of sight: unseen links, dark FLSs and planning time of the raw skateboard and the five meshes (1.5 m) under
the paper's trees with range-only dark FLSs (the old default), sighted trees, and sighted trees + detours (default).

Run from the repository root: `.venv/bin/python bench/bench_line_of_sight.py [--lens LENS]` (about a minute).
Prints one Markdown table; the bound is `planner.trees.unseen_lower_bound` of the illuminating FLSs; seconds are
the planner's own steps (trees + dark, and the whole plan without Python start-up), one run each on a shared machine.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from planner.pipeline import DEFAULT_LENS, PlanRequest, plan_from_input  # noqa: E402
from planner.stats import fls_tree_links, plan_statistics  # noqa: E402
from planner.trees import LineOfSight, unseen_lower_bound  # noqa: E402

DATA = ROOT / ".." / "shared" / "data"
MESHES = ("spot_triangulated.obj", "bunny_lowres_pybullet.obj", "chess_pawn_knotted_chalice.stl",
          "quaternius_racecar.obj", "teapot.obj")
RULES = (("paper trees, --dark chain (before)", {"trees": "mst", "dark": "chain"}),
         ("--trees sighted --dark chain", {"trees": "sighted", "dark": "chain"}),
         ("--trees sighted --dark sighted (default)", {"trees": "sighted", "dark": "sighted"}))


def inputs() -> list[tuple[str, dict]]:
    skateboard = {"input": str(DATA / "pointclouds" / "skateboard_1372.xyz"), "axes": "zxy", "scale": 3.4}
    return [("skateboard (raw, G = 50)", skateboard)] + [
        (mesh, {"input": str(DATA / "meshes" / mesh), "size_m": 1.5}) for mesh in MESHES]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lens", default=DEFAULT_LENS, help=f"lens preset (default {DEFAULT_LENS})")
    args = parser.parse_args()
    print(f"lens {args.lens}, range [60, 80] mm, seed 0")
    print("| input | rules | FLSs (dark) | swarms | unseen links (bound without dark FLSs) | dark not Tmin clear "
          "| FLS-tree link mm median/max | trees + dark s | plan s |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, source in inputs():
        for label, rules in RULES:
            outcome = plan_from_input(PlanRequest(**source, lens=args.lens, **rules))
            stats = plan_statistics(outcome.plan)
            links = 1000 * fls_tree_links(outcome.plan)
            steps = outcome.seconds
            plan = outcome.plan
            bound = unseen_lower_bound(plan.positions[~plan.dark], LineOfSight(plan.sensor.tmax_m, args.lens))
            print(f"| {name} | {label} | {stats['fls']} ({stats['dark']}) | {stats['swarms']} | "
                  f"{stats['unseen_links']} ({bound}) | {outcome.dark_crowded} | "
                  f"{np.median(links):.1f}/{links.max():.1f} | "
                  f"{steps['trees'] + steps['dark']:.2f} | {sum(steps.values()):.2f} |", flush=True)


if __name__ == "__main__":
    main()
