"""`hub estimate-hd PLAN --error-pct E`: the paper's shrink model of the HD a camera error should produce."""

from __future__ import annotations

import argparse

HELP = "estimate the Hausdorff distance a camera error of E percent gives (the paper's shrink model)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("plan", metavar="PLAN", help="plan file")
    parser.add_argument("--error-pct", metavar="E", type=float, required=True,
                        help="average range overestimate of the camera, percent (the paper: 1.15)")
    parser.add_argument("--no-dark", action="store_true", help="leave dark FLSs out (the paper includes them)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def run(args: argparse.Namespace) -> int:
    import json

    from orchestrator.shrink_model import estimated_hd_m
    from planner.plan_file import load_plan

    plan = load_plan(args.plan)
    points = plan.positions[~plan.dark] if args.no_dark else plan.positions
    hd_mm = estimated_hd_m(points, args.error_pct) * 1e3
    if args.json:
        print(json.dumps({"hd_mm": hd_mm, "error_pct": args.error_pct, "fls": int(points.shape[0])}))
    else:
        print(f"{args.plan}: estimated HD {hd_mm:.3f} mm at {args.error_pct} % error ({points.shape[0]} FLSs)")
    return 0
