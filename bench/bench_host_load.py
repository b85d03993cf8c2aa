"""The networked skateboard's show under load, in the simulator: `bench_network.py skateboard`'s plan and placement (2
agent processes, whole swarms each) with every kernel event costing `--costs` seconds of its process's time
(`hub simulate --host-cost`, agent/runtime/host_load.py), with rule "debounce by lateness" on (the default) and off.
Deterministic, so unlike the networked show it gives the same figures at any minute of this shared machine; the wall
time is the only thing that varies. Prints one line per run: the final HD and CD, the convergence time, moves and
kernel events, and the timer lateness (p50/p99, ms) as an agent's `--report` gives it.

    .venv/bin/python bench/bench_host_load.py                                  # exact sensor, ~6 minutes
    .venv/bin/python bench/bench_host_load.py --sensor model --costs 1e-5 2e-5
    .venv/bin/python bench/bench_host_load.py --costs 1.5e-5 --seeds 0 1 2 --rule on
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from bench_network import plan_skateboard

from agent.config import CoreConfig
from agent.runtime.kernel import lateness_ms
from agent.show_config import ShowConfig
from orchestrator.metrics import compute_metrics
from orchestrator.simulate import SimConfig, Simulation
from planner.plan_file import load_plan
from swarical.mcap_log import McapLog

RULE = {"on": CoreConfig().debounce_per_lateness, "off": 0.0}


def run(plan_path: Path, sensor: str, cost_s: float, rule: str, seed: int, duration_s: float, hosts: int,
        work: Path) -> None:
    plan = load_plan(plan_path)
    show = ShowConfig(sensor=sensor, lens=plan.sensor.camera, seed=seed,
                      core=(f"debounce_per_lateness={RULE[rule]}",))  # as `hub serve PLAN --sensor S` flies it
    log_path = work / "run.mcap"
    t0 = time.perf_counter()
    with McapLog(log_path) as log:
        log.attach_plan(plan_path.read_bytes())
        sim = Simulation(plan, show.core_config(), show.world(),
                         SimConfig(duration_s=duration_s, seed=seed, hosts=hosts, host_cost_s=cost_s), log,
                         lens=show.lens)
        summary = sim.run()
    wall = time.perf_counter() - t0
    metrics, _ = compute_metrics(str(log_path))
    final = metrics.as_json()["final"]
    late = lateness_ms(sim.load.lateness_s) if sim.load is not None else {"p50": 0.0, "p99": 0.0}
    print(f"sensor={sensor:5s} cost={cost_s * 1e6:5.1f}us/event rule={rule:3s} seed={seed} "
          f"HD={final['hd_mm']:8.2f}mm CD={final['cd_mm2']:8.1f}mm2 converged={metrics.convergence_s()}s "
          f"moves={summary.moves:6d} events={summary.events:8d} "
          f"lateness_p50={late['p50']:6.1f}ms p99={late['p99']:6.1f}ms wall={wall:6.1f}s", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sensor", choices=("none", "model"), default="none",
                        help="none: exact, on the reference plan; model: our plan of the raw cloud (as bench_network)")
    parser.add_argument("--costs", type=float, nargs="+", default=[0.0, 1e-5, 1.5e-5],
                        help="seconds of CPU per kernel event (0: the plain simulator; default 0 1e-5 1.5e-5)")
    parser.add_argument("--rule", choices=("on", "off", "both"), default="both",
                        help='rule "debounce by lateness" (default both)')
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--duration", type=float, default=30.0, help="virtual s (default 30, as bench_network)")
    parser.add_argument("--hosts", type=int, default=2, help="emulated agent processes (default 2)")
    args = parser.parse_args()
    rules = ("on", "off") if args.rule == "both" else (args.rule,)
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        plan_path = plan_skateboard(work, args.sensor)
        for seed in args.seeds:
            for cost in args.costs:
                for rule in rules:
                    run(plan_path, args.sensor, cost, rule, seed, args.duration, args.hosts, work)


if __name__ == "__main__":
    main()
