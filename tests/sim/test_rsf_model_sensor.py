"""RSF with the model sensor's fields of view on a small plan (36 FLSs, 4 swarms, 7 cm grid): members that
deployment left unable to see their parent stalled their whole subtrees (86 mm at 40 s, against 0.95 mm for ISR);
with rule `rsf_placed` (the default) a member localizes relative to any swarm-mate placed in this round that it sees
and every round passes on (docs/REPRODUCTION.md section 4; on the skateboard G = 50 it ends near ISR's HD too)."""

from dataclasses import replace
from pathlib import Path

from agent.config import CoreConfig, WorldConfig
from orchestrator.metrics import hausdorff_chamfer
from orchestrator.simulate import SimConfig, Simulation
from planner.pipeline import PlanRequest, plan_from_input

GRID = Path(__file__).resolve().parents[2] / "bench" / "shapes" / "grid_36_7cm.xyz"


def _hd_mm(core: CoreConfig) -> float:
    """HD (mm) at 40 s."""
    plan = plan_from_input(PlanRequest(input=str(GRID), scale=1.0, group=9)).plan  # hub plan GRID --scale 1 --group 9
    sim = Simulation(plan, core, WorldConfig(sensor="model"), SimConfig(duration_s=40.0, seed=0), None)
    sim.run()
    return hausdorff_chamfer(sim.positions, plan.positions)[0] * 1e3


def test_rsf_members_blind_to_their_parents_no_longer_stall_their_subtrees():
    rsf = CoreConfig.for_sensor("model", "rsf")
    assert rsf.rsf_placed
    assert _hd_mm(rsf) < 3 * max(_hd_mm(CoreConfig.for_sensor("model")), 1.0)
    assert _hd_mm(replace(rsf, rsf_placed=False)) > 50.0  # the paper's RSF: subtrees stay where they landed
