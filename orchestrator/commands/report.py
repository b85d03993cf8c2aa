"""`hub report RUN.mcap [RUN2.mcap ...] -o DIR`: PNG plots comparing runs."""

from __future__ import annotations

import argparse

HELP = "plot runs: HD and CD over time, distance flown, final 3D snapshot against the ground truth"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("logs", metavar="RUN.mcap", nargs="+", help="MCAP logs of runs")
    parser.add_argument("-o", "--output", metavar="DIR", required=True, help="directory for the PNG files")
    parser.add_argument("--labels", nargs="+", help="one label per run (default: the file names)")
    parser.add_argument("--interval", metavar="S", type=float, default=0.25, help="sampling interval (default 0.25)")


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from orchestrator.metrics import compute_metrics
    from orchestrator.report import write_report
    from swarical.errors import UserError
    from swarical.files import staged_directory

    labels = args.labels or [Path(p).stem for p in args.logs]
    if len(labels) != len(args.logs):
        raise UserError(f"--labels: {len(labels)} labels for {len(args.logs)} runs")
    runs = [(label, *compute_metrics(path, args.interval)) for label, path in zip(labels, args.logs, strict=True)]
    with staged_directory(args.output) as stage:  # all plots or none
        names = [p.name for p in write_report(runs, stage)]
    for name in names:
        print(Path(args.output) / name)
    return 0
