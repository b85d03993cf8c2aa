"""`hub inspect PLAN [--json]`: the statistics of a plan file."""

from __future__ import annotations

import argparse

HELP = "print a plan file's statistics (--json: one JSON object)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("plan", metavar="PLAN", help="plan file written by hub plan")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def run(args: argparse.Namespace) -> int:
    import json

    from planner.plan_file import load_plan
    from planner.stats import plan_statistics, summary_line

    stats = plan_statistics(load_plan(args.plan))
    if args.json:
        print(json.dumps(stats, sort_keys=True))
    else:
        print(f"{args.plan}: {summary_line(stats)}")
        for key in sorted(stats):
            print(f"  {key}: {stats[key]}")
    return 0
