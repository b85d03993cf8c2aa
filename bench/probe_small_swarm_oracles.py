"""What the small swarms lack (issue 13): their model-sensor runs again, with oracles that hand an FLS what it cannot
see.

Two kinds of FLS leave the small-swarm runs of docs/REPRODUCTION.md (section 4, "Small swarms") off the sensor floor:
primaries that cannot see their anchors, and members astray from their swarms. Each oracle replaces one kind's
blindness by the truth the simulator holds, which no FLS has, so the runs say which of them, if some rule solved it,
would be enough:

- `anchor`: a primary whose look at its anchor finds nothing gets the true vector to its anchor instead (it then
  moves its swarm as if it had measured it);
- `members`: each search step of an astray member becomes the move that puts it at its planned offset from where its
  FLS-tree parent truly is;
- `landmarks`: as `members`, but through the nearest FLS of another swarm, within the camera's range of its target,
  that a real camera frame from where it is sees (no step where it sees none): the best a rule could do with other
  swarms' FLSs, with the field of view that makes a member astray in the first place.

A probe, not a rule: it wraps methods of the cores it runs (`FlsCore._inter`, each member's `HeightSearch.step`).
The `landmarks` frames draw from the cameras' noise streams, so those runs part from the plain ones everywhere. Prints
one JSON line per run (final HD in mm as `hub compare` samples it, how many times each oracle acted). One run at a
time, about a minute each for the 1412-FLS skateboard plans at 60 virtual s on this machine:

    .venv/bin/python bench/probe_small_swarm_oracles.py PLAN [--seeds 0 1] [--duration 60] [--technique isr|hc]
        [--oracles none anchor members anchor+members anchor+landmarks]
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np
from scipy.spatial import cKDTree

from agent.config import CAMERA_RANGE_M
from agent.core.fls import FlsCore
from agent.show_config import ShowConfig
from orchestrator.compare import CountingLog, shape_error
from orchestrator.simulate import SimConfig, Simulation
from planner.plan import Plan
from planner.plan_file import load_plan

ORACLES = ("anchor", "members", "landmarks")
NEAREST = 16  # other swarms' FLSs a member may take as landmarks, nearest first (as a primary's rule "landmarks")


def run(plan: Plan, seed: int, duration_s: float, oracles: frozenset[str], technique: str = "isr") -> dict:
    show = ShowConfig(technique=technique, sensor="model", lens=plan.sensor.camera, seed=seed)
    sim = Simulation(plan, show.core_config(), show.world(), SimConfig(duration_s=duration_s, seed=seed),
                     CountingLog())
    sim.start()
    acted = {name: 0 for name in oracles}
    near = _other_swarms_near(plan) if "landmarks" in oracles else None
    for core in sim.cores:
        if core.is_primary and "anchor" in oracles:
            _tell_anchor(core, sim, acted)
        elif not core.is_primary and oracles & {"members", "landmarks"}:
            _tell_place(core, sim, acted, near)
    sim.advance(duration_s)
    return {"technique": technique, "seed": seed, "oracles": "+".join(sorted(oracles)) or "none",
            "duration_s": duration_s, "hd_mm": round(shape_error(sim)[0] * 1e3, 2), "acted": acted}


def _where(sim: Simulation, fid: int, now: float) -> np.ndarray:
    return np.asarray(sim.kernel.bodies[fid].position_at(now), dtype=float)


def _tell_anchor(core: FlsCore, sim: Simulation, acted: dict[str, int]) -> None:
    inner = core._inter

    def inter(now: float, m: np.ndarray, looked_around: bool = False) -> list:
        if math.isnan(m[0]) and core.has_anchor:
            m = _where(sim, core.assignment.anchor, now) - _where(sim, core.fid, now)
            acted["anchor"] += 1
        return inner(now, m, looked_around)

    core._inter = inter


def _tell_place(core: FlsCore, sim: Simulation, acted: dict[str, int], near: list[tuple[int, ...]] | None) -> None:
    inner, fid, targets = core.search.step, core.fid, sim.plan.positions

    def step(now: float) -> np.ndarray | None:
        v = inner(now)
        if v is None:
            return None
        if near is None:  # oracle "members": my parent's true position
            parent = core.assignment.parent
            acted["members"] += 1
            return _where(sim, parent, now) - _where(sim, fid, now) - (targets[parent] - targets[fid])
        if not near[fid]:
            return v
        seen = sim.kernel.measure(fid, near[fid], now)
        visible = np.flatnonzero(~np.isnan(seen[:, 0]))
        if not len(visible):
            return v
        k = int(visible[0])
        acted["landmarks"] += 1
        return seen[k] - (targets[near[fid][k]] - targets[fid])

    core.search.step = step


def _other_swarms_near(plan: Plan) -> list[tuple[int, ...]]:
    """For each FLS, the FLSs of other swarms within the camera's range of its target, nearest first."""
    tree = cKDTree(plan.positions)
    out = []
    for fid, target in enumerate(plan.positions):
        found = tree.query_ball_point(target, CAMERA_RANGE_M)
        others = [f for f in found if plan.swarm[f] != plan.swarm[fid]]
        others.sort(key=lambda f: float(np.linalg.norm(plan.positions[f] - target)))
        out.append(tuple(others[:NEAREST]))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("plan")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--duration", type=float, default=60.0)
    parser.add_argument("--technique", choices=("isr", "hc"), default="isr")
    parser.add_argument("--oracles", nargs="+", default=["none", "anchor", "members", "anchor+members"],
                        help="runs, each 'none' or oracles joined by '+': " + ", ".join(ORACLES))
    args = parser.parse_args()
    runs = [frozenset() if spec == "none" else frozenset(spec.split("+")) for spec in args.oracles]
    for spec, oracles in zip(args.oracles, runs, strict=True):
        if not oracles <= set(ORACLES) or {"members", "landmarks"} <= oracles:
            parser.error(f"--oracles {spec}: expected 'none' or a '+'-joined set of {', '.join(ORACLES)} "
                         "('members' and 'landmarks' exclude each other)")
    plan = load_plan(args.plan)
    for seed in args.seeds:
        for oracles in runs:
            result = run(plan, seed, args.duration, oracles, args.technique)
            print(json.dumps({"plan": args.plan, **result}), flush=True)


if __name__ == "__main__":
    main()
