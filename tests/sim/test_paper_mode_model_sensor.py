"""Paper mode with the distance-dependent camera model and each camera's field of view, on our own line-of-sight chess
plan (454 FLSs, G = 50): the swarm reaches about the HD the sensor's error implies and goes quiet (docs/REPRODUCTION.md
section 4). Without the rules "seen by others", "derived edge" and "search" the field of view leaves FLSs that
deployment put far off cut off from their swarms, and swarms that never localize against their anchors."""

from dataclasses import replace

from sim_helpers import DATA

from agent.config import CoreConfig, WorldConfig
from orchestrator.metrics import hausdorff_chamfer
from orchestrator.shrink_model import estimated_hd_m
from orchestrator.simulate import SimConfig, Simulation
from planner.pipeline import PlanRequest, plan_from_input

DURATION_S = 20.0
MODEL = CoreConfig.for_sensor("model")


def _our_plan(name: str, scale: float):
    """Our planner's line-of-sight plan of a paper cloud (`hub plan CLOUD --axes zxy --scale S --group 50`)."""
    return plan_from_input(PlanRequest(input=str(DATA / "pointclouds" / f"{name}.xyz"), axes="zxy", scale=scale,
                                       group=50)).plan


def _run(plan, core: CoreConfig, duration_s: float = DURATION_S) -> tuple[float, float]:
    sim = Simulation(plan, core, WorldConfig(sensor="model"), SimConfig(duration_s=duration_s, seed=0), None)
    moves_at: dict[int, int] = {}
    sim.run(lambda t: moves_at.__setitem__(round(t), sim.moves))
    end = round(duration_s)
    quiet = (moves_at[end] - moves_at[end - 4]) / plan.fls_count / 4
    return hausdorff_chamfer(sim.positions, plan.positions)[0], quiet


def test_the_model_sensor_chess_swarm_reaches_the_sensors_own_hd_and_goes_quiet():
    plan = _our_plan("chess_408", 1.36)
    hd_m, moves_per_fls_s = _run(plan, MODEL)
    # The sensor's mean range error at 7 cm (0.37 %) alone implies ~2.9 mm (the paper's shrink model).
    assert hd_m < 1.5 * estimated_hd_m(plan.positions, 0.37)
    assert moves_per_fls_s < 0.5  # without the dead band: ~10 (bench/bench_paper_mode_model_sensor.py)


def test_on_the_skateboard_the_field_of_view_rules_make_the_difference():
    plan = _our_plan("skateboard_1372", 3.4)
    hd_m, _ = _run(plan, MODEL, duration_s=18.0)  # HD 40 mm at 16 s, 5.8 at 16.5 s, 5.6-5.7 mm from 17 to 22 s
    # The ablated run is shorter: an FLS that sees nobody keeps its deployment error however long the show lasts
    # (measured: 245 mm at 3 s, 234.9-235.0 mm from 4 to 8 s).
    without_m, _ = _run(plan, replace(MODEL, sight_astray_mates=False, derive_edges=False, search_step_m=0.0),
                        duration_s=6.0)
    assert hd_m < 1.5 * estimated_hd_m(plan.positions, 0.37)
    assert without_m > 10 * hd_m  # FLSs that see nobody keep their deployment error (tens of centimetres)
