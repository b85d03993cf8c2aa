"""One FLS's slice of a plan, as the `Assignment` message the hub sends it (and the simulator hands its cores)."""

from __future__ import annotations

import weakref
from collections.abc import Sequence

import numpy as np

from agent.config import CAMERA_RANGE_M
from agent.protocol import HUB_ID, Assignment, Vec3
from orchestrator.landmarks import plan_landmarks
from planner.plan import CAMERA_TYPES, NO_FLS, Plan

ORIGIN: tuple[Vec3, ...] = ((0.0, 0.0, 0.0),)
_LANDMARKS: weakref.WeakKeyDictionary[Plan, list[np.ndarray]] = weakref.WeakKeyDictionary()


def assignment_for(plan: Plan, fid: int, dispatchers: Sequence[Vec3] = ORIGIN, seq: int = 0) -> Assignment:
    """FLS `fid`'s assignment: O(swarm size), from the plan's index (no scan of the whole plan).

    FLSs are dispatched round-robin by fid from `dispatchers` (default: one at the origin); `dispatch_index` is the
    FLS's place in its dispatcher's queue.
    """
    if not 0 <= fid < plan.fls_count:
        raise ValueError(f"fid {fid}: expected 0..{plan.fls_count - 1}")
    sid = int(plan.swarm[fid])
    members = plan.members(sid)
    anchor = int(plan.anchor[fid])
    primary = int(members[np.flatnonzero(plan.parent[members] == NO_FLS)[0]])
    landmarks = _landmarks(plan)[sid] if fid == primary else np.empty(0, dtype=np.int64)
    return Assignment(
        src=HUB_ID, seq=seq, fid=fid, sid=sid, target=_vec(plan.positions[fid]), dark=bool(plan.dark[fid]),
        parent=int(plan.parent[fid]), children=_ints(plan.children(fid)), anchor=anchor,
        anchor_target=_vec(plan.positions[anchor]) if anchor != NO_FLS else None,
        anchored=_ints(plan.anchored(fid)), camera=CAMERA_TYPES[int(plan.camera[fid])],
        members=_ints(members), member_targets=tuple(map(_vec, plan.positions[members])),
        member_parents=_ints(plan.parent[members]), dispatcher=tuple(map(float, dispatchers[fid % len(dispatchers)])),
        dispatch_index=fid // len(dispatchers), swarm_anchor=int(plan.anchor[primary]),
        landmarks=_ints(landmarks), landmark_targets=tuple(map(_vec, plan.positions[landmarks])),
    )


def _landmarks(plan: Plan) -> list[np.ndarray]:
    """Every primary's landmarks (orchestrator.landmarks), worked out once per plan: the hub and the simulator
    make the assignments one FLS at a time."""
    found = _LANDMARKS.get(plan)
    if found is None:
        found = _LANDMARKS[plan] = plan_landmarks(plan, CAMERA_RANGE_M)
    return found


def _vec(row: np.ndarray) -> Vec3:
    return (float(row[0]), float(row[1]), float(row[2]))


def _ints(values: np.ndarray) -> tuple[int, ...]:
    return tuple(int(v) for v in values)
