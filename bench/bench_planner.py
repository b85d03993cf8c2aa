"""Planner timing: seconds per step for the skateboard (1372 FLSs), the race car mesh (≈3700) and 100k FLSs.

Run from the repository root: `.venv/bin/python bench/bench_planner.py [--quick] [--sampled] [--compare DIR]`
(--quick skips the 100k cases; --sampled adds the 100k-FLS sampled sphere, minutes of mesh sampling). Prints one
Markdown table (best of --repeat runs for the small cases, one run for the large ones; wall seconds per planner step,
then the case's CPU seconds and the statistics + plan-file seconds `hub plan` adds), then the whole `hub plan` command
on the raw skateboard against `hub --help`, run alternately (best of --runs each), and with --compare the same
`hub plan` from the checkout DIR (e.g. `git worktree add /tmp/main main`), alternating with this one, as a ratio.
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from planner.pipeline import PlanRequest, plan_from_input  # noqa: E402
from planner.plan_file import save_plan  # noqa: E402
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
LARGE = (("builtin:grid 22 m (99,225 points), our rules", PlanRequest("builtin:grid", size_m=22.0)),)
SAMPLED = (("builtin:sphere 14.6 m (sampled), our rules", PlanRequest("builtin:sphere", size_m=14.6)),)
HUB_PLAN = ["plan", str(SKATEBOARD), "--axes", "zxy", "--scale", "3.4"]


def best_run(request: PlanRequest, repeat: int):
    """(outcome of the fastest of `repeat` runs, its CPU seconds, statistics + plan-file seconds)."""
    best = None
    for _ in range(repeat):
        cpu = time.process_time()
        outcome = plan_from_input(request)
        cpu = time.process_time() - cpu
        if best is None or sum(outcome.seconds.values()) < sum(best[0].seconds.values()):
            best = (outcome, cpu)
    outcome, cpu = best
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        plan_statistics(outcome.plan)
        save_plan(outcome.plan, os.path.join(tmp, "case.plan"))
        return outcome, cpu, time.perf_counter() - start


def command_seconds(cmd: list[str], env: dict[str, str] | None = None) -> tuple[float, float]:
    """(wall, CPU user + system) seconds of one run of `cmd`; CPU time is what to compare on a machine other work
    shares (the wall time then mostly measures waiting for a core)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, env=env, cwd=tempfile.gettempdir())
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def hub_commands(tmp: str) -> dict[str, list[str]]:
    hub = str(ROOT / ".venv" / "bin" / "hub")
    return {"hub --help": [hub, "--help"], "hub plan": [hub, *HUB_PLAN, "-o", os.path.join(tmp, "sk.plan")],
            "python -c pass": [sys.executable, "-c", "pass"]}


def compare_hub_plan(runs: int, other: Path | None) -> None:
    """`hub plan` against `hub --help` (and, with `other`, against `hub plan` of that checkout), alternating runs."""
    with tempfile.TemporaryDirectory() as tmp:
        commands = {name: (cmd, None) for name, cmd in hub_commands(tmp).items()}
        if other is not None:
            env = {**os.environ, "PYTHONPATH": str(other)}
            commands[f"hub plan of {other}"] = ([sys.executable, "-m", "orchestrator.cli", *HUB_PLAN, "-o",
                                                os.path.join(tmp, "other.plan")], env)
            commands["hub plan (this checkout, python -m)"] = ([sys.executable, "-m", "orchestrator.cli", *HUB_PLAN,
                                                               "-o", os.path.join(tmp, "this.plan")],
                                                              {**os.environ, "PYTHONPATH": str(ROOT)})
        wall, cpu = dict.fromkeys(commands, float("inf")), dict.fromkeys(commands, float("inf"))
        for _ in range(runs):
            for name, (cmd, env) in commands.items():
                w, c = command_seconds(cmd, env)
                wall[name], cpu[name] = min(wall[name], w), min(cpu[name], c)
    print(f"\nwhole commands, best of {runs} alternating runs: wall s / CPU s")
    for name in commands:
        print(f"  {name}: {wall[name]:.3f} / {cpu[name]:.3f}")
    print(f"  `hub plan` beyond `hub --help`: {wall['hub plan'] - wall['hub --help']:.3f} s wall, "
          f"{cpu['hub plan'] - cpu['hub --help']:.3f} s CPU")
    if other is not None:
        this, base = "hub plan (this checkout, python -m)", f"hub plan of {other}"
        print(f"  ratio {other} / this checkout: {wall[base] / wall[this]:.2f}× wall, {cpu[base] / cpu[this]:.2f}× CPU")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="skip the 100k-FLS cases")
    parser.add_argument("--sampled", action="store_true", help="add the 100k-FLS sampled sphere (slow)")
    parser.add_argument("--repeat", type=int, default=5, help="runs of each small case (best is reported)")
    parser.add_argument("--runs", type=int, default=5, help="alternating runs of each whole command")
    parser.add_argument("--compare", type=Path, metavar="DIR", help="another checkout to time `hub plan` against")
    parser.add_argument("--commands-only", action="store_true", help="only the whole-command timings")
    args = parser.parse_args()
    if args.commands_only:
        compare_hub_plan(args.runs, args.compare)
        return
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, Python "
          f"{platform.python_version()}, load average {' '.join(f'{x:.1f}' for x in os.getloadavg())}")
    print("| case | FLSs (dark) | swarms | " + " | ".join(STEPS) + " | total s | CPU s | stats + file s |")
    print("|---|---|---|" + "---|" * (len(STEPS) + 3))
    cases = [(name, request, args.repeat) for name, request in SMALL]
    if not args.quick:
        cases += [(name, request, 1) for name, request in LARGE]
    if args.sampled:
        cases += [(name, request, 1) for name, request in SAMPLED]
    plan_from_input(SMALL[1][1])  # imports (k-means, trimesh) out of the first timed case
    for name, request, repeat in cases:
        outcome, cpu, after = best_run(request, repeat)
        stats = plan_statistics(outcome.plan)
        cells = [f"{outcome.seconds[s]:.3f}" if s in outcome.seconds else "–" for s in STEPS]
        print(f"| {name} | {stats['fls']} ({stats['dark']}) | {stats['swarms']} | " + " | ".join(cells)
              + f" | {sum(outcome.seconds.values()):.3f} | {cpu:.3f} | {after:.3f} |", flush=True)
    compare_hub_plan(args.runs, args.compare)
    print(f"load average at the end {' '.join(f'{x:.1f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
