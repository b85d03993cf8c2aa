"""Paper mode with the distance-dependent camera model and each camera's field of view (issue 3): the default rules,
and the same with each of the rules that cope with the field of view and the noise switched off (an ablation).

Prints, per run, the final HD (mm, all FLSs, dark included), the moves per FLS per second over the last 5 virtual
seconds, how many FLSs end astray, and the swarms' inter-swarm round counts (epochs). One simulation at a time.

    .venv/bin/python bench/bench_paper_mode_model_sensor.py PLAN [--duration 20] [--seed 0] [--technique isr]
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace

from agent.config import CoreConfig, WorldConfig
from orchestrator.metrics import hausdorff_chamfer
from orchestrator.simulate import SimConfig, Simulation
from planner.plan_file import load_plan

QUIET_WINDOW_S = 5
ABLATIONS = {
    "default": {},
    "no 'seen by others'": {"sight_astray_mates": False},
    "no 'derived edge'": {"derive_edges": False},
    "no 'search'": {"search_step_m": 0.0},
    "none of these three": {"sight_astray_mates": False, "derive_edges": False, "search_step_m": 0.0},
    "no 'dead band'": {"settled_deadband_m": 0.0, "inter_deadband_m": 0.0},
    "no 'landmarks'": {"landmarks": False},
    "no 'hold at the parent'": {"search_holds_at_parent": False},
    "no 'recentre'": {"recentre_swarm": False},
    "no 'long astray excused'": {"astray_excused_s": 0.0},
    "no 'leash'": {"leash_reach": 0.0},
}


def run(plan, core: CoreConfig, duration_s: float, seed: int) -> dict:
    sim = Simulation(plan, core, WorldConfig(sensor="model"), SimConfig(duration_s=duration_s, seed=seed), None)
    moves_at: dict[int, int] = {}
    sim.run(lambda t: moves_at.__setitem__(round(t), sim.moves))
    end = round(duration_s)
    window = moves_at[end] - moves_at[end - QUIET_WINDOW_S]
    return {"hd_mm": round(hausdorff_chamfer(sim.positions, plan.positions)[0] * 1e3, 2),
            "moves_per_fls_s": round(window / plan.fls_count / QUIET_WINDOW_S, 3),
            "astray_fls": sum(1 for c in sim.cores if c.astray),
            "epochs": sorted({c.epoch for c in sim.cores})}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("plan")
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--technique", default="isr")
    parser.add_argument("--only", nargs="*", choices=list(ABLATIONS), help="run only these rows")
    args = parser.parse_args()
    plan = load_plan(args.plan)
    for name, changes in ABLATIONS.items():
        if args.only and name not in args.only:
            continue
        core = replace(CoreConfig.for_sensor("model", args.technique), **changes)
        print(json.dumps({"rules": name, "technique": args.technique, "seed": args.seed,
                          "duration_s": args.duration, **run(plan, core, args.duration, args.seed)}), flush=True)


if __name__ == "__main__":
    main()
