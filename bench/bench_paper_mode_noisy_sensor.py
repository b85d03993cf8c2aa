"""Paper mode with the distance-dependent camera model (issue 3): default rules against `CoreConfig.noisy_sensor`.

Prints, per run, the final HD (mm, all FLSs, dark included), the moves per FLS per second over the last 5 virtual
seconds, and how many FLSs end relating themselves to nobody. One simulation at a time; bounded by --duration.

    .venv/bin/python bench/bench_paper_mode_noisy_sensor.py PLAN [--duration 20] [--seed 0] [--technique isr]
"""

from __future__ import annotations

import argparse
import json

from agent.config import CoreConfig, WorldConfig
from orchestrator.metrics import hausdorff_chamfer
from orchestrator.simulate import SimConfig, Simulation
from planner.plan_file import load_plan

QUIET_WINDOW_S = 5


def run(plan, core: CoreConfig, duration_s: float, seed: int) -> dict:
    sim = Simulation(plan, core, WorldConfig(sensor="model"), SimConfig(duration_s=duration_s, seed=seed), None)
    moves_at: dict[int, int] = {}
    sim.run(lambda t: moves_at.__setitem__(round(t), sim.moves))
    end = round(duration_s)
    window = moves_at[end] - moves_at[end - QUIET_WINDOW_S]
    return {"hd_mm": round(hausdorff_chamfer(sim.positions, plan.positions)[0] * 1e3, 2),
            "moves_per_fls_s": round(window / plan.fls_count / QUIET_WINDOW_S, 3),
            "unrelated_fls": sum(1 for c in sim.cores if c.last_correction < 0),
            "epochs": sorted({c.epoch for c in sim.cores})}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("plan")
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--technique", default="isr")
    args = parser.parse_args()
    plan = load_plan(args.plan)
    for name, core in (("paper default", CoreConfig(technique=args.technique)),
                       ("noisy_sensor", CoreConfig.noisy_sensor(args.technique))):
        print(json.dumps({"rules": name, "technique": args.technique, "seed": args.seed,
                          "duration_s": args.duration, **run(plan, core, args.duration, args.seed)}))


if __name__ == "__main__":
    main()
