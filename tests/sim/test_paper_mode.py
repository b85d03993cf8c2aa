"""Our default (paper mode) on the paper's headline plan: skateboard G = 50 with dark FLSs, tree-path sums, independent
dead-reckoning errors, one dispatcher at the origin, exact sensor. The issue asks for HD below 1 mm by 60 virtual
seconds; it gets there well before 20 s and then goes quiet (docs/REPRODUCTION.md has the 60 s run)."""

from sim_helpers import SKATEBOARD, reference_plan

from agent.config import CoreConfig, WorldConfig
from orchestrator.metrics import hausdorff_chamfer
from orchestrator.simulate import SimConfig, Simulation


def test_default_skateboard_converges_below_a_millimetre_and_goes_quiet():
    plan = reference_plan(*SKATEBOARD)
    sim = Simulation(plan, CoreConfig(), WorldConfig(), SimConfig(duration_s=20.0, seed=0), None)
    moves_at = {}

    def sample(t):
        moves_at[round(t)] = sim.moves

    sim.run(sample)
    assert hausdorff_chamfer(sim.positions, plan.positions)[0] < 1e-3
    assert moves_at[20] - moves_at[15] < 0.01 * plan.fls_count * 5  # < 0.01 moves per FLS per second at the end
