"""Reference mode on the paper's headline run: skateboard G = 50 with dark FLSs, ISR, the reference's fixed sensor bias
and 5° dead reckoning with shared draws. The reference's fixed point is the ground truth shrunk by 1/(1+e(7 cm)),
whose HD is 18.86 mm (SPEC.md 5.2)."""

from dataclasses import replace

import numpy as np
import pytest
from sim_helpers import SKATEBOARD, reference_plan

from agent.config import CoreConfig, WorldConfig
from orchestrator.metrics import hausdorff_chamfer
from orchestrator.simulate import SimConfig, Simulation
from sensing.error_models import reference_error_fraction

FIXED_POINT_MM = 18.86


def _fixed_point_hd_mm() -> float:
    truth = reference_plan(*SKATEBOARD).positions
    return hausdorff_chamfer(truth / (1 + reference_error_fraction()), truth)[0] * 1e3


def test_shrunk_skateboard_is_the_papers_observed_hd():
    assert round(_fixed_point_hd_mm(), 2) == FIXED_POINT_MM  # 18.86245 mm


def _reference_isr_tail(sight_m: float | None) -> np.ndarray:
    """HD (mm) every virtual second over 40-60 s of reference-mode ISR with the bias, seed 0."""
    plan = reference_plan(*SKATEBOARD)
    world = WorldConfig.reference("reference")
    if sight_m is not None:
        world = replace(world, visibility_m=sight_m)
    sim = Simulation(plan, CoreConfig.reference("isr", sensor_error=True), world, SimConfig(duration_s=60.0, seed=0),
                     None)
    series = []

    def sample(t):
        if t >= 40.0:
            series.append(hausdorff_chamfer(sim.positions, plan.positions)[0] * 1e3)

    sim.run(sample)
    return np.array(series)


@pytest.mark.slow  # measured 424-591 s on a loaded 2-core machine
def test_reference_mode_isr_levels_off_near_the_papers_fixed_point():
    tail = _reference_isr_tail(None)
    # Measured: 18.00-18.28 mm, mean 18.19 mm. The reference's own rules at 8 cm sight reach no closer to the fixed
    # point in 60 s (docs/REPRODUCTION.md 2); the bounds are the tail's own spread (0.29 mm) and about as much again.
    assert tail.max() - tail.min() < 0.4  # levelled off over the last 20 virtual seconds
    assert abs(tail.mean() - 18.19) < 0.3 and tail.max() < FIXED_POINT_MM


@pytest.mark.slow  # measured 410-500 s on a loaded 2-core machine
def test_reference_mode_with_the_cameras_sight_levels_off_at_the_fixed_point():
    tail = _reference_isr_tail(0.29)  # the wide camera's range instead of the reference's 8 cm (a named departure)
    # Measured: every sample within 0.06 µm of the fixed point's 18.86245 mm (the swarm sits on it); 10 µm leaves room
    # for summation-order noise only.
    np.testing.assert_allclose(tail, _fixed_point_hd_mm(), rtol=0, atol=0.01)


@pytest.mark.slow  # measured 2 x 15 s here
def test_a_primary_seeing_its_anchor_at_the_cameras_range_keeps_seed_1_from_stranding_a_subtree():
    """Seed 1 strands a subtree with the reference's literal 8 cm for the anchor link too (136.3 mm at 45 s, 136.8 at
    60 s); with the named departure (the anchor seen within the camera's 29 cm, `--anchor-sight`, the default) it is at
    21.5 mm from 36 s on (21.47 at 45 s, 21.53 at 60 s), on the idealised bound of the reference's averaging for this
    seed (21.74 mm, docs/REPRODUCTION.md section 2). 45 virtual s instead of the table's 60, to save CI time."""
    plan = reference_plan(*SKATEBOARD)
    core = CoreConfig.reference("isr", sensor_error=True)

    def final_hd_mm(world: WorldConfig) -> float:
        sim = Simulation(plan, core, world, SimConfig(duration_s=45.0, seed=1), None)
        sim.run()
        return hausdorff_chamfer(sim.positions, plan.positions)[0] * 1e3

    assert final_hd_mm(WorldConfig.reference("reference")) < 23.0
    assert final_hd_mm(replace(WorldConfig.reference("reference"), anchor_visibility_m=None)) > 100.0
