"""Simulator speed: wall time to simulate the skateboard (1412 FLSs) for 60 virtual seconds, and how it grows with
the number of FLSs (built-in grids planned by the planner, up to ≥ 10,000 FLSs). Prints one line per run.

    .venv/bin/python bench/bench_simulator.py                       # everything (a few minutes)
    .venv/bin/python bench/bench_simulator.py --skip-growth
    .venv/bin/python bench/bench_simulator.py --sizes 1000 4000 10000 --growth-duration 10
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from agent.config import CoreConfig, WorldConfig
from orchestrator.mcap_log import McapLog
from orchestrator.simulate import SimConfig, Simulation
from planner.pipeline import PlanRequest, plan_from_input

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "reference-plans"


def skateboard():
    return plan_from_input(PlanRequest(input=str(DATA / "skateboard_1372_50_spanning_2.txt"), scale=0.034,
                                       tmin_m=0.0612, tmax_m=0.0782, dark="reference", cameras="reference")).plan


def grid(target_fls: int):
    """The planner's built-in flat grid with about `target_fls` points 7 cm apart (G = 50; dispatcher at a corner)."""
    side = round(target_fls ** 0.5)
    return plan_from_input(PlanRequest(input="builtin:grid", size_m=0.07 * (side - 1), group=50)).plan


def run(label: str, plan, core: CoreConfig, world: WorldConfig, duration: float, log: bool) -> None:
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        if log:
            with McapLog(Path(tmp) / "run.mcap") as mcap:
                summary = Simulation(plan, core, world, SimConfig(duration_s=duration), mcap).run()
        else:
            summary = Simulation(plan, core, world, SimConfig(duration_s=duration), None).run()
    wall = time.perf_counter() - t0
    print(f"{label:34s} fls={plan.fls_count:6d} virtual={duration:5.0f}s wall={wall:7.2f}s "
          f"speed={duration / wall:6.2f}x realtime events={summary.events:9d} messages={summary.messages:8d} "
          f"moves={summary.moves:7d}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=60.0)
    parser.add_argument("--sizes", type=int, nargs="+", default=[1000, 3000, 10000])
    parser.add_argument("--growth-duration", type=float, default=20.0)
    parser.add_argument("--skip-growth", action="store_true")
    parser.add_argument("--skip-skateboard", action="store_true")
    args = parser.parse_args()
    if not args.skip_skateboard:
        plan = skateboard()
        for technique in ("isr", "hc", "rsf"):
            run(f"skateboard {technique} default +mcap", plan, CoreConfig(technique=technique), WorldConfig(),
                args.duration, True)
        run("skateboard isr reference +mcap", plan, CoreConfig.reference("isr", True),
            WorldConfig.reference("reference"), args.duration, True)
        run("skateboard isr reference no-log", plan, CoreConfig.reference("isr", True),
            WorldConfig.reference("reference"), args.duration, False)
    if not args.skip_growth:
        for n in args.sizes:
            g = grid(n)
            run("grid isr default +mcap", g, CoreConfig(), WorldConfig(), args.growth_duration, True)


if __name__ == "__main__":
    main()
