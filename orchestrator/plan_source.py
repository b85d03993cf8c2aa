"""What a show runs: a plan file from `hub plan`, or any planner input (a built-in such as builtin:grid, a shape file)
planned on the spot with the planner's defaults. A plan file is recognised by its content, whatever its name (`hub plan
-o my.plan` works as well as `.npz`); a `.npz` that is not a plan is an error about that file, not planner input.
Either way the hub gets the plan, its file bytes (the recording's attachment) and its digest.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from planner.plan import Plan

PLAN_SUFFIX = ".npz"


@dataclass(frozen=True)
class PlanSource:
    plan: Plan
    plan_bytes: bytes
    digest: str


def load_plan_source(spec: str, seed: int = 0) -> PlanSource:
    """Load `spec` if it is a plan file, else plan it (a `UserError` names what is wrong with either)."""
    from planner.plan_file import is_plan_file, load_plan, plan_digest, plan_to_bytes

    if Path(spec).suffix == PLAN_SUFFIX or is_plan_file(spec):
        plan = load_plan(spec)
    else:
        from planner.pipeline import PlanRequest, plan_from_input

        plan = plan_from_input(PlanRequest(input=spec, seed=seed)).plan
    return PlanSource(plan, plan_to_bytes(plan), plan_digest(plan))
