"""`hub compare PLAN --techniques isr,swarmer --seeds K -o DIR`: techniques side by side on one plan (issue 9)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from orchestrator.compare import RunResult
    from planner.plan import Plan

HELP = "simulate several techniques on one plan with the same seeds and write a table (CSV, JSON) and an HD figure"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("plan", metavar="PLAN", help="plan file")
    parser.add_argument("-o", "--output", metavar="DIR", required=True, help="folder for compare.csv/.json/.png")
    parser.add_argument("--techniques", default="isr,swarmer", help="comma-separated (default isr,swarmer)")
    parser.add_argument("--sensor", default="none",
                        help="comma-separated sensor models: none (exact), reference, model (default none)")
    parser.add_argument("--duration", metavar="S", type=float, default=60.0, help="virtual seconds (default 60)")
    parser.add_argument("--seeds", metavar="K", type=int, default=3, help="seeds 0..K-1 (default 3)")
    parser.add_argument("--first-seed", metavar="N", type=int, default=0, help="first seed (default 0)")
    parser.add_argument("--sample", metavar="S", type=float, default=0.25, help="HD sampling step (default 0.25)")
    parser.add_argument("--thresholds-mm", default="0.7,1",
                        help="HD thresholds for the time-to columns, mm, comma-separated (default 0.7,1)")
    parser.add_argument("--sight", metavar="M", type=float, help="cameras see nothing farther (as hub simulate)")
    parser.add_argument("--core", metavar="NAME=VALUE", action="append", default=[],
                        help="set one option of the FLS core, as hub simulate --core; repeatable")
    parser.add_argument("--hosts", metavar="N", type=int, default=1,
                        help="emulated agent processes, whole swarms each (as hub simulate --hosts; default 1)")
    parser.add_argument("--host-cost", metavar="S", type=float, default=0.0,
                        help="seconds of its process's time each kernel event costs (as hub simulate --host-cost; "
                        "default 0: no load)")
    parser.add_argument("--jobs", metavar="N", type=int, default=1,
                        help="runs at once, one process each (default 1); the results do not depend on it")
    parser.add_argument("--quiet", action="store_true", help="no line per run on stderr")


def _names(text: str, allowed: tuple[str, ...], flag: str) -> list[str]:
    from swarical.errors import UserError

    names = [t.strip() for t in text.split(",") if t.strip()]
    bad = [t for t in names if t not in allowed]
    if not names or bad:
        raise UserError(f"{flag} {text!r}: expected a comma-separated list of {', '.join(allowed)}")
    return list(dict.fromkeys(names))


def _positive(value: float, flag: str) -> None:
    import math

    from swarical.errors import UserError

    if not (value > 0 and math.isfinite(value)):
        raise UserError(f"{flag} {value}: expected a positive number")


def run(args: argparse.Namespace) -> int:
    import json
    import sys
    from concurrent.futures import ProcessPoolExecutor
    from contextlib import nullcontext
    from functools import partial

    from agent.config import SENSORS, TECHNIQUES
    from orchestrator.compare_figure import hd_figure
    from planner.plan_file import load_plan
    from swarical.errors import UserError

    techniques = _names(args.techniques, TECHNIQUES, "--techniques")
    sensors = _names(args.sensor, SENSORS, "--sensor")
    _positive(args.duration, "--duration")
    _positive(args.sample, "--sample")
    if args.sight is not None:
        _positive(args.sight, "--sight")
    if args.seeds < 1 or args.first_seed < 0:
        raise UserError(f"--seeds {args.seeds} --first-seed {args.first_seed}: expected K ≥ 1 and N ≥ 0")
    try:
        thresholds = tuple(float(x) for x in args.thresholds_mm.split(",") if x.strip())
    except ValueError:
        thresholds = ()
    if not thresholds or not all(t > 0 for t in thresholds):
        raise UserError(f"--thresholds-mm {args.thresholds_mm!r}: expected positive millimetres, comma-separated")
    _check_run_options(args, techniques)
    plan = load_plan(args.plan)
    out = Path(args.output)
    runs = [(technique, sensor, seed) for sensor in sensors for technique in techniques
            for seed in range(args.first_seed, args.first_seed + args.seeds)]
    one = partial(_run, plan, args)
    results = []
    with ProcessPoolExecutor(args.jobs) if args.jobs > 1 else nullcontext() as pool:
        for r in (pool.map(one, runs) if pool is not None else map(one, runs)):
            results.append(r)
            report = _write_tables(out, args, thresholds, results)  # after every run: a long sweep cut short
            if not args.quiet:                                       # still leaves what it measured
                print(f"{r.technique} sensor={r.sensor} seed={r.seed}: final HD {r.final_hd_m * 1e3:.4g} mm, "
                      f"{r.wall_s:.1f} s wall", file=sys.stderr)
    hd_figure(results, out / "compare.png", Path(args.plan).stem)
    for line in report["summary"]:
        print(" ".join(f"{name.removesuffix('_median')}={_show(line[name])}" for name in SHOWN if name in line))
    print(json.dumps({"output": str(out), "runs": len(results)}))
    return 0


def _check_run_options(args: argparse.Namespace, techniques: list[str]) -> None:
    """--core, --hosts, --host-cost and --jobs checked before the first run (by the same checks as hub simulate's:
    the core's options, SimConfig's), each error in one line."""
    from agent.config import CoreConfig, with_options
    from orchestrator.simulate import SimConfig
    from swarical.errors import UserError

    try:
        with_options(CoreConfig(), args.core)
        SimConfig(duration_s=args.duration, hosts=args.hosts, host_cost_s=args.host_cost)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    if args.jobs < 1:
        raise UserError(f"--jobs {args.jobs}: expected at least 1")
    if args.host_cost > 0 and "swarmer" in techniques:
        raise UserError("--host-cost: not for --techniques swarmer yet (its runner has a loop of its own)")


def _run(plan: Plan, args: argparse.Namespace, run: tuple[str, str, int]) -> RunResult:
    """One run of the sweep (a top-level function: a pool's worker process runs it)."""
    from orchestrator.compare import run_one

    technique, sensor, seed = run
    return run_one(plan, technique, sensor, seed, args.duration, args.sample, args.sight, tuple(args.core),
                   args.hosts, args.host_cost)


def _write_tables(out: Path, args: argparse.Namespace, thresholds: tuple[float, ...],
                  results: list[RunResult]) -> dict:
    """compare.csv (one row per run) and compare.json (summary, rows, messages by kind, HD series); the report."""
    import csv
    import json

    from orchestrator.compare import summary
    from swarical.files import atomic_output

    rows = [r.row(thresholds) for r in results]
    with atomic_output(out / "compare.csv") as tmp, open(tmp, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    report = {"plan": str(args.plan), "duration_s": args.duration, "sample_s": args.sample, "sight_m": args.sight,
              "core": list(args.core), "hosts": args.hosts, "host_cost_s": args.host_cost,
              "seeds": list(range(args.first_seed, args.first_seed + args.seeds)), "thresholds_mm": thresholds,
              "time_to": "first sample from which the HD stays at or below the threshold until the end",
              "summary": summary(results, thresholds), "runs": rows,
              "messages_by_kind": [{"technique": r.technique, "sensor": r.sensor, "seed": r.seed, **r.messages}
                                   for r in results],
              "series": [{"technique": r.technique, "sensor": r.sensor, "seed": r.seed, "t_s": r.t_s.tolist(),
                          "hd_mm": [None if x != x else x * 1e3 for x in r.hd_m.tolist()]} for r in results]}
    with atomic_output(out / "compare.json") as tmp:
        tmp.write_text(json.dumps(report, indent=1))
    return report


SHOWN = ("technique", "sensor", "seeds", "final_hd_mm_median", "final_hd_mm_range", "t_hd_le_0.7mm_s_median",
         "t_hd_le_2x_final_s_median", "t_hd_le_final_plus_10pct_s_median", "distance_mean_m_median", "messages_median")


def _show(value: object) -> str:
    if isinstance(value, list):  # a range over seeds: min, max
        return "–".join(_show(v) for v in value)
    return f"{value:.4g}" if isinstance(value, float) else str(value)
