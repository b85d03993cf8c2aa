"""`hub metrics RUN.mcap`: Hausdorff and Chamfer over time, convergence, distance flown and message counts."""

from __future__ import annotations

import argparse

HELP = "measure a run (simulated or recorded) from its MCAP log: HD, CD, convergence, distance, messages"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("log", metavar="RUN.mcap", help="MCAP log of a run")
    parser.add_argument("--interval", metavar="S", type=float, default=0.25,
                        help="sampling interval of the series, seconds (default 0.25)")
    parser.add_argument("--no-dark", action="store_true", help="leave dark FLSs out (the reference includes them)")
    parser.add_argument("--sight", metavar="M", type=float, default=0.2,
                        help="distance within which an FLS counts as able to see its parent (default 0.2 m)")
    parser.add_argument("--json", action="store_true", help="print one JSON object (default: a summary line)")


def run(args: argparse.Namespace) -> int:
    import json

    from orchestrator.metrics import compute_metrics

    metrics, _plan = compute_metrics(args.log, args.interval, include_dark=not args.no_dark, sight_m=args.sight)
    out = metrics.as_json()
    if args.json:
        print(json.dumps(out))
        return 0
    f = out["final"]
    hd = "n/a" if f["hd_mm"] is None else f"{f['hd_mm']:.3f} mm"
    cd = "n/a" if f["cd_mm2"] is None else f"{f['cd_mm2']:.3f} mm²"
    if f["hd_mm"] is None:
        convergence = "n/a (no HD: a shape distance needs at least 2 landed FLSs)"
    elif out["convergence_s"] is None:
        convergence = "none (the HD was still changing at the end)"
    else:
        convergence = f"{out['convergence_s']:g} s"
    print(f"{args.log}: final HD {hd}, CD {cd}, convergence {convergence}, "
          f"distance total {out['distance_m']['total']:.2f} m, messages {sum(out['messages'].values())}")
    return 0
