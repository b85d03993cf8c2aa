"""Paper mode with the distance-dependent camera model and each camera's field of view, on our own line-of-sight chess
plan (454 FLSs, G = 50): the swarm reaches about the HD the sensor's error implies and goes quiet (docs/REPRODUCTION.md
section 4). Without the rules "seen by others" and "derived edge" the field of view leaves FLSs that deployment put
far off cut off from their swarms, and swarms that never localize against their anchors."""

from dataclasses import replace

import numpy as np
from sim_helpers import DATA

from agent.config import CoreConfig, WorldConfig
from orchestrator.metrics import hausdorff_chamfer
from orchestrator.shrink_model import estimated_hd_m
from orchestrator.simulate import SimConfig, Simulation
from planner.pipeline import PlanRequest, plan_from_input

DURATION_S = 16.0


def _chess_408():
    return plan_from_input(PlanRequest(input=str(DATA / "pointclouds" / "chess_408.xyz"), axes="zxy", scale=1.36,
                                       group=50)).plan


def _run(plan, core: CoreConfig) -> tuple[float, float]:
    sim = Simulation(plan, core, WorldConfig(sensor="model"), SimConfig(duration_s=DURATION_S, seed=0), None)
    moves_at: dict[int, int] = {}
    sim.run(lambda t: moves_at.__setitem__(round(t), sim.moves))
    end = round(DURATION_S)
    quiet = (moves_at[end] - moves_at[end - 4]) / plan.fls_count / 4
    return hausdorff_chamfer(sim.positions, plan.positions)[0], quiet


def test_the_model_sensor_swarm_reaches_the_sensors_own_hd_and_goes_quiet_and_needs_the_sight_rules():
    plan = _chess_408()
    hd_m, moves_per_fls_s = _run(plan, CoreConfig())
    # The sensor's mean range error at 7 cm (0.37 %) alone implies ~2.9 mm (the paper's shrink model).
    implied = estimated_hd_m(plan.positions, 0.37)
    assert hd_m < 1.5 * implied and moves_per_fls_s < 0.3
    blind_hd_m, _ = _run(plan, replace(CoreConfig(), sight_astray_mates=False, derive_edges=False))
    assert blind_hd_m > 3 * hd_m and np.isfinite(blind_hd_m)
