"""Helpers of the simulator tests: tiny plans, and the paper's plans made by the planner from the reference files."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "agent"))  # tiny_plans lives beside the core tests

from tiny_plans import two_swarm_plan

DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data"
REFERENCE_PLANS = DATA / "reference-plans"
SKATEBOARD = ("skateboard_1372_50_spanning_2", 0.034, 0.0612, 0.0782)


def reference_plan(name: str, scale: float, tmin: float, tmax: float):
    """A paper plan as `hub plan REF.txt --scale S --range TMIN TMAX --dark reference --cameras reference` makes it."""
    from planner.pipeline import PlanRequest, plan_from_input

    return plan_from_input(PlanRequest(input=str(REFERENCE_PLANS / f"{name}.txt"), scale=scale, tmin_m=tmin,
                                       tmax_m=tmax, dark="reference", cameras="reference")).plan


__all__ = ["DATA", "SKATEBOARD", "reference_plan", "two_swarm_plan"]
