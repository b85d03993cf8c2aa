"""Structural checks of a `Plan`: what must hold for a swarm to fly it. Used when loading files and after planning.

Every check is vectorised (a 100k-FLS plan checks in milliseconds) and fails with a `UserError` naming the field and
the first offending FLS or swarm.
"""

from __future__ import annotations

import math

import numpy as np

from planner.plan import CAMERA_TYPES, NO_FLS, Plan
from swarical.errors import UserError


def check_plan(plan: Plan, source_name: str) -> None:
    """Raise `UserError("<source_name>: field '...' ...")` unless `plan` is a well-formed plan."""
    n, s = plan.fls_count, plan.swarm_count

    def fail(field: str, problem: str, index: np.ndarray | None = None) -> None:
        where = "" if index is None or not index.size else f" (first at index {int(index[0])})"
        raise UserError(f"{source_name}: field '{field}' {problem}{where}")

    if n == 0 or s == 0:
        fail("positions", "is empty: a plan needs at least one FLS and one swarm")
    if not (0 < plan.sensor.tmin_m < plan.sensor.tmax_m) or not math.isfinite(plan.sensor.tmax_m):
        raise UserError(f"{source_name}: field 'sensor' needs 0 < tmin_m < tmax_m, "
                        f"got {plan.sensor.tmin_m!r}, {plan.sensor.tmax_m!r}")
    if not plan.sensor.fls_radius_m >= 0:
        raise UserError(f"{source_name}: field 'sensor.fls_radius_m' must be ≥ 0, got {plan.sensor.fls_radius_m!r}")
    bad = np.flatnonzero(~np.isfinite(plan.positions).all(axis=1))
    if bad.size:
        fail("positions", "holds a NaN or infinite coordinate", bad)
    bad = np.flatnonzero((plan.swarm < 0) | (plan.swarm >= s))
    if bad.size:
        fail("swarm", f"must lie in [0, {s})", bad)
    empty = np.flatnonzero(np.bincount(plan.swarm, minlength=s) == 0)
    if empty.size:
        fail("swarm", "leaves a swarm without members: swarm", empty)
    bad = np.flatnonzero((plan.camera < 0) | (plan.camera >= len(CAMERA_TYPES)))
    if bad.size:
        fail("camera", f"must index {CAMERA_TYPES}", bad)
    _check_swarm_tree(plan.swarm_parent, fail)
    _check_fls_trees(plan, fail)
    _check_anchors(plan, fail)
    _check_standbys(plan, fail)


def _check_swarm_tree(swarm_parent: np.ndarray, fail) -> None:
    if swarm_parent[0] != NO_FLS:
        fail("swarm_parent", f"of the root swarm 0 must be {NO_FLS}, got {int(swarm_parent[0])}")
    rest = swarm_parent[1:]
    bad = np.flatnonzero((rest < 0) | (rest >= np.arange(1, swarm_parent.size))) + 1
    if bad.size:
        fail("swarm_parent", "must name a swarm with a smaller id (BFS order)", bad)


def _check_fls_trees(plan: Plan, fail) -> None:
    n, parent = plan.fls_count, plan.parent
    bad = np.flatnonzero((parent < NO_FLS) | (parent >= n) | (parent == np.arange(n)))
    if bad.size:
        fail("parent", f"must be {NO_FLS} or another FLS id in [0, {n})", bad)
    has_parent = parent != NO_FLS
    bad = np.flatnonzero(has_parent & (plan.swarm[np.where(has_parent, parent, 0)] != plan.swarm))
    if bad.size:
        fail("parent", "must be in the same swarm as the child", bad)
    roots_per_swarm = np.bincount(plan.swarm[~has_parent], minlength=plan.swarm_count)
    bad = np.flatnonzero(roots_per_swarm != 1)
    if bad.size:
        fail("parent", "must leave exactly one FLS-tree root per swarm; it does not for swarm", bad)
    # Pointer doubling: after ceil(log2 n) + 1 squarings every ancestor chain of a forest has reached NO_FLS.
    jump = parent.astype(np.int64)
    for _ in range(max(1, math.ceil(math.log2(max(n, 2)))) + 1):
        live = jump != NO_FLS
        jump[live] = jump[jump[live]]
    bad = np.flatnonzero(jump != NO_FLS)
    if bad.size:
        fail("parent", "forms a cycle (an FLS is its own ancestor)", bad)


def _check_anchors(plan: Plan, fail) -> None:
    bad = np.flatnonzero((plan.anchor < NO_FLS) | (plan.anchor >= plan.fls_count))
    if bad.size:
        fail("anchor", f"must be {NO_FLS} or an FLS id", bad)
    should = np.zeros(plan.fls_count, dtype=bool)
    should[plan.primaries[1:]] = True
    has = plan.anchor != NO_FLS
    bad = np.flatnonzero(has != should)
    if bad.size:
        fail("anchor", "must be set exactly for the FLS-tree roots (primaries) of swarms 1…S-1", bad)
    fids = np.flatnonzero(has)
    wrong = plan.swarm[plan.anchor[fids]] != plan.swarm_parent[plan.swarm[fids]]
    if wrong.any():
        fail("anchor", "of a primary must be in its swarm's parent swarm", fids[wrong])


def _check_standbys(plan: Plan, fail) -> None:
    """A reserve standby is dark and a leaf: nobody localizes against it until it takes a role (planner.standbys)."""
    standby = plan.standby
    if standby.shape != (plan.fls_count,):
        fail("standby", f"has shape {standby.shape}, expected ({plan.fls_count},)")
    bad = np.flatnonzero(standby & ~plan.dark)
    if bad.size:
        fail("standby", "marks an FLS that is not dark", bad)
    leaning = np.zeros(plan.fls_count, dtype=bool)
    leaning[plan.parent[plan.parent != NO_FLS]] = True
    leaning[plan.anchor[plan.anchor != NO_FLS]] = True
    bad = np.flatnonzero(standby & (leaning | (plan.parent == NO_FLS)))
    if bad.size:
        fail("standby", "marks an FLS that is a primary, a parent or an anchor (a standby must be a leaf)", bad)
