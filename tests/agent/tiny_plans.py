"""Tiny hand-made plans for simulator and core tests (metres; the planner is not needed to make them)."""

from __future__ import annotations

import numpy as np

from planner.plan import CAMERA_TYPES, NO_FLS, Plan, TrackingSensor


def two_swarm_plan(per_swarm: int = 6, spacing_m: float = 0.07, lift_m: float = 1.0) -> Plan:
    """Two chains of `per_swarm` FLSs along X, 7 cm apart, at height `lift_m`; swarm 1 hangs off swarm 0's last FLS."""
    n = 2 * per_swarm
    x = np.arange(n) * spacing_m
    positions = np.column_stack([x, np.zeros(n), np.full(n, lift_m)])
    swarm = np.repeat([0, 1], per_swarm).astype(np.int32)
    parent = np.arange(-1, n - 1, dtype=np.int32)
    parent[per_swarm] = NO_FLS
    anchor = np.full(n, NO_FLS, dtype=np.int32)
    anchor[per_swarm] = per_swarm - 1
    camera = np.full(n, CAMERA_TYPES.index("side"), dtype=np.int8)
    return Plan(positions=positions, dark=np.zeros(n, dtype=bool), swarm=swarm, parent=parent, anchor=anchor,
                camera=camera, swarm_parent=np.array([NO_FLS, 0], dtype=np.int32),
                sensor=TrackingSensor(0.06, 0.08), seed=0, source="two chains (test)", group_size=per_swarm)
