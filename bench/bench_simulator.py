"""Simulator speed: wall time to simulate the skateboard (1412 FLSs) for 60 virtual seconds, our plan of the raw
skateboard with the model sensor for 30 (with and without rule "quiet poses"), and how it grows with the number of
FLSs (built-in grids planned by the planner, up to ≥ 10,000 FLSs). Prints one line per run, with the load average
(the machine is shared: compare runs made back to back) and the process's peak resident memory so far (sizes run in
ascending order, so it is the peak of the largest grid yet).

    .venv/bin/python bench/bench_simulator.py                       # everything (~15 minutes on a loaded machine)
    .venv/bin/python bench/bench_simulator.py --skip-growth --techniques isr hc rsf
    .venv/bin/python bench/bench_simulator.py --skip-skateboard --sizes 1000 3000 10000 --growth-duration 10
    .venv/bin/python bench/bench_simulator.py --skip-skateboard --sizes 1000 10000 100000    # the 100k report
    .venv/bin/python bench/bench_simulator.py --skip-growth --skip-before --segments 5       # where in a show
"""

from __future__ import annotations

import argparse
import os
import resource
import tempfile
import time
from contextlib import nullcontext
from dataclasses import replace
from pathlib import Path

from speed_probe import probe_ms

from agent.config import CoreConfig, WorldConfig
from orchestrator.simulate import SimConfig, Simulation
from planner.pipeline import PlanRequest, plan_from_input
from swarical.mcap_log import McapLog

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"


def skateboard():
    return plan_from_input(PlanRequest(input=str(DATA / "reference-plans" / "skateboard_1372_50_spanning_2.txt"),
                                       scale=0.034, tmin_m=0.0612, tmax_m=0.0782, dark="reference",
                                       cameras="reference")).plan


def raw_skateboard():
    """Our line-of-sight plan of the raw skateboard cloud (`hub plan skateboard_1372.xyz --axes zxy --scale 3.4
    --group 50`, 1412 FLSs): the model sensor's plan (on the reference plan children cannot see their parents)."""
    return plan_from_input(PlanRequest(input=str(DATA / "pointclouds" / "skateboard_1372.xyz"), axes="zxy",
                                       scale=3.4, group=50)).plan


def grid(target_fls: int):
    """The planner's built-in flat grid with about `target_fls` points 7 cm apart (G = 50; dispatcher at a corner)."""
    side = round(target_fls ** 0.5)
    return plan_from_input(PlanRequest(input="builtin:grid", size_m=0.07 * (side - 1), group=50)).plan


def run(label: str, plan, core: CoreConfig, world: WorldConfig, duration: float, log: bool,
        segment_s: float = 0.0) -> None:
    """One simulation, timed whole; with `segment_s` > 0 also each `segment_s` of virtual time, to show where in the
    show the wall time goes (the same run: `Simulation.run` is `start` and one `advance` when nothing fails)."""
    t0 = time.perf_counter()
    cpu0 = time.process_time()
    with tempfile.TemporaryDirectory() as tmp, McapLog(Path(tmp) / "run.mcap") if log else nullcontext() as mcap:
        sim = Simulation(plan, core, world, SimConfig(duration_s=duration), mcap)
        segments = advance(sim, duration, segment_s)
    wall = time.perf_counter() - t0
    cpu = time.process_time() - cpu0
    print(f"{label:36s} fls={plan.fls_count:6d} virtual={duration:5.0f}s wall={wall:7.2f}s cpu={cpu:7.2f}s "
          f"speed={duration / wall:6.2f}x realtime events={sim.kernel.events:9d} messages={sim.bus.messages:8d} "
          f"moves={sim.kernel.moves:7d} load={os.getloadavg()[0]:.2f} "
          f"peak_rss={resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f}MiB", flush=True)
    for line in segments:
        print(line, flush=True)


def advance(sim: Simulation, duration: float, segment_s: float) -> list[str]:
    """Run `sim` to `duration`, in steps of `segment_s` if positive; a line per step (virtual span, wall s, events,
    messages, moves in it)."""
    sim.start()
    if segment_s <= 0:
        sim.advance(duration)
        return []
    lines, t, k = [], 0.0, sim.kernel
    while t < duration:
        end = min(t + segment_s, duration)
        before, counts = time.perf_counter(), (k.events, sim.bus.messages, k.moves)
        sim.advance(end)
        events, messages, moves = (now - was for now, was in zip((k.events, sim.bus.messages, k.moves), counts,
                                                                 strict=True))
        lines.append(f"  {t:5.1f}-{end:5.1f}s wall={time.perf_counter() - before:6.2f}s events={events:8d} "
                     f"messages={messages:7d} moves={moves:6d}")
        t = end
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=60.0, help="skateboard runs, virtual s (default 60)")
    parser.add_argument("--model-duration", type=float, default=30.0,
                        help="our plan of the raw skateboard with the model sensor, virtual s (default 30, the "
                             "issue's 2x target; 0: skip)")
    parser.add_argument("--skip-before", action="store_true",
                        help="skip the model-sensor run with the old 0.1 mm pose rule (the baseline of rule quiet "
                             "poses)")
    parser.add_argument("--techniques", nargs="+", choices=("isr", "hc", "rsf"), default=["isr"])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1000, 3000, 10000])
    parser.add_argument("--growth-duration", type=float, default=10.0, help="grid runs, virtual s (default 10)")
    parser.add_argument("--skip-growth", action="store_true")
    parser.add_argument("--skip-skateboard", action="store_true")
    parser.add_argument("--segments", type=float, default=0.0, metavar="S",
                        help="also print the wall time of each S virtual seconds of every run (default 0: only totals)")
    args = parser.parse_args()
    print(f"speed probe before: {probe_ms():.1f} ms (bench/speed_probe.py)", flush=True)
    runs(args)
    print(f"speed probe after: {probe_ms():.1f} ms", flush=True)


def runs(args: argparse.Namespace) -> None:
    if not args.skip_skateboard:
        plan = skateboard()
        for technique in args.techniques:
            run(f"skateboard {technique} default +mcap", plan, CoreConfig(technique=technique), WorldConfig(),
                args.duration, True, args.segments)
        run("skateboard isr reference +mcap", plan, CoreConfig.reference("isr", True),
            WorldConfig.reference("reference"), args.duration, True, args.segments)
        if args.model_duration > 0:
            raw, model = raw_skateboard(), CoreConfig.for_sensor("model")
            run("raw skateboard isr model +mcap", raw, model, WorldConfig(sensor="model"), args.model_duration, True,
                args.segments)
            if not args.skip_before:
                run("raw skateboard isr model, 0.1 mm poses +mcap", raw,
                    replace(model, pose_change_m=CoreConfig().pose_change_m), WorldConfig(sensor="model"),
                    args.model_duration, True, args.segments)
    if not args.skip_growth:
        for n in args.sizes:
            g = grid(n)
            run("grid isr default +mcap", g, CoreConfig(), WorldConfig(), args.growth_duration, True, args.segments)


if __name__ == "__main__":
    main()
