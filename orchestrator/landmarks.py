"""Rule "landmarks" (agent.config `landmarks`): which FLSs a swarm's primary may localize against when it cannot see
its anchor.

In a plan of small swarms a primary that deployment left off its anchor's elevation band sees neither its anchor
nor, through its few members, anyone else of the anchor's swarm; yet it often sees some FLS already placed.
Which FLSs are placed when a primary is notified, the swarm-tree says without a message: the notification comes
down the swarm-tree from the root, each swarm notifying only after it was moved against its own anchor, so every
swarm on the way up from the primary's is placed. Its landmarks are their FLSs within the camera's range of its
target, nearest first (the error of a sight line grows with its length). Reserve standbys are left out: a takeover
moves them.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from planner.plan import NO_FLS, Plan

LANDMARKS_PER_PRIMARY = 16


def plan_landmarks(plan: Plan, reach_m: float, count: int = LANDMARKS_PER_PRIMARY) -> list[np.ndarray]:
    """(S,) for each swarm, its primary's landmarks (FLS ids, nearest first; empty for the root swarm): FLSs of
    the swarms above it in the swarm-tree, within `reach_m` of the primary's target, not its anchor nor a reserve."""
    out = [np.empty(0, dtype=np.int64) for _ in range(plan.swarm_count)]
    if plan.swarm_count < 2 or count <= 0:
        return out
    index = cKDTree(plan.positions)
    primaries = plan.primaries
    for sid, near in enumerate(index.query_ball_point(plan.positions[primaries], reach_m)):
        p = int(primaries[sid])
        if p == NO_FLS or plan.anchor[p] == NO_FLS:
            continue
        above = _swarms_above(plan.swarm_parent, sid)
        fids = np.array(near, dtype=np.int64)
        fids = fids[np.isin(plan.swarm[fids], above) & ~plan.standby[fids] & (fids != plan.anchor[p])]
        gap = plan.positions[fids] - plan.positions[p]
        order = np.lexsort((fids, np.einsum("ij,ij->i", gap, gap)))
        out[sid] = fids[order[:count]]
    return out


def _swarms_above(swarm_parent: np.ndarray, sid: int) -> np.ndarray:
    """The swarms on the way from swarm `sid` up to the root, `sid` itself left out."""
    above: list[int] = []
    s = int(swarm_parent[sid])
    while s != NO_FLS:
        above.append(s)
        s = int(swarm_parent[s])
    return np.array(above, dtype=np.int64)
