"""Reference mode on the paper's headline run: skateboard G = 50 with dark FLSs, ISR, the reference's fixed sensor bias
and 5° dead reckoning with shared draws. The reference's fixed point is the ground truth shrunk by 1/(1+e(7 cm)),
whose HD is 18.86 mm (SPEC.md 5.2)."""

import numpy as np
from sim_helpers import SKATEBOARD, reference_plan

from agent.config import CoreConfig, WorldConfig
from orchestrator.metrics import hausdorff_chamfer
from orchestrator.simulate import SimConfig, Simulation
from sensing.error_models import reference_error_fraction

FIXED_POINT_MM = 18.86


def test_shrunk_skateboard_is_the_papers_observed_hd():
    truth = reference_plan(*SKATEBOARD).positions
    hd, _cd2, _cd = hausdorff_chamfer(truth / (1 + reference_error_fraction()), truth)
    assert round(hd * 1e3, 2) == FIXED_POINT_MM


def test_reference_mode_isr_levels_off_near_the_papers_fixed_point():
    plan = reference_plan(*SKATEBOARD)
    sim = Simulation(plan, CoreConfig.reference("isr", sensor_error=True), WorldConfig.reference("reference"),
                     SimConfig(duration_s=60.0, seed=0), None)
    series = []

    def sample(t):
        if t >= 40.0:
            series.append(hausdorff_chamfer(sim.positions, plan.positions)[0] * 1e3)

    sim.run(sample)
    tail = np.array(series)
    assert tail.max() - tail.min() < 0.5  # levelled off over the last 20 virtual seconds
    assert abs(tail.mean() - FIXED_POINT_MM) < 1.0  # measured 18.2 mm: 0.66 mm below the fixed point (see report)
