"""Hot standbys (issue 11, `hub plan --standbys K`): K dark reserve FLSs per swarm that take a failed FLS's role.

The paper's dark FLSs are "hot standbys to tolerate the failure of the illuminating FLSs"; the dark FLSs `planner.dark`
inserts are relays on long links, so they have a role of their own. A reserve standby has none: it is a leaf of its
swarm's FLS-tree (so it localizes like a member and is where the tree-path sums say), dark, and lights nothing until
the hub hands it a failed FLS's role (orchestrator.standby).

Placement, swarm by swarm: the K parents are spread over the swarm's illuminating members (farthest-point order from
the member nearest the swarm's centroid, so that some standby is near any failure), and each standby sits off its
parent where its link is seen by some camera type and lies in [Tmin, Tmax]: of `_LEGS` × `_DIRECTIONS` candidates,
Tmin clear of every FLS first, then the shortest link (the sensor's error grows with distance), then the most clear.
New ids follow every other FLS, swarm by swarm.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from planner.cameras import seen_by_some_camera
from planner.layout import Layout

_DIRECTIONS = 64
_LEGS = np.linspace(0.05, 0.95, 7)  # link lengths tried, as fractions of the way from Tmin to Tmax


def add_standbys(layout: Layout, per_swarm: int, tmin_m: float, tmax_m: float,
                 lens: str) -> tuple[Layout, np.ndarray]:
    """`layout` with `per_swarm` standbys appended to every swarm, and the (N',) bool mask of the standbys (none
    when the lens sees no link direction at all)."""
    n = layout.fls_count
    if per_swarm <= 0:
        return layout, np.zeros(n, dtype=bool)
    directions = _sphere(_DIRECTIONS)
    legs = tmin_m + (tmax_m - tmin_m) * _LEGS
    offsets = (legs[:, None, None] * directions[None, :, :]).reshape(-1, 3)
    seen = seen_by_some_camera(-offsets, lens)  # the standby looks back at its parent
    offsets, offset_len = offsets[seen], np.repeat(legs, len(directions))[seen]
    if not len(offsets):
        return layout, np.zeros(n, dtype=bool)
    everyone = cKDTree(layout.positions)
    placed: list[np.ndarray] = []
    parents: list[int] = []
    swarms: list[int] = []
    for sid in range(len(layout.swarm_parent)):
        members = np.flatnonzero((layout.swarm == sid) & ~layout.dark)
        if not members.size:
            members = np.flatnonzero(layout.swarm == sid)
        for parent in _spread(layout.positions, members, per_swarm):
            candidates = layout.positions[parent] + offsets
            clearance = everyone.query(candidates)[0]
            if placed:
                clearance = np.minimum(clearance, cKDTree(np.array(placed)).query(candidates)[0])
            clear = clearance >= tmin_m * (1 - 1e-9)
            best = int(np.lexsort((-clearance, offset_len, ~clear))[0])
            placed.append(candidates[best])
            parents.append(int(parent))
            swarms.append(sid)
    added = len(placed)
    standby = np.concatenate([np.zeros(n, dtype=bool), np.ones(added, dtype=bool)])
    return Layout(
        positions=np.vstack([layout.positions, np.array(placed).reshape(-1, 3)]),
        dark=np.concatenate([layout.dark, np.ones(added, dtype=bool)]),
        swarm=np.concatenate([layout.swarm, np.array(swarms, dtype=np.int32)]),
        parent=np.concatenate([layout.parent, np.array(parents, dtype=np.int32)]),
        anchor=np.concatenate([layout.anchor, np.full(added, -1, dtype=np.int32)]),
        swarm_parent=layout.swarm_parent,
        fls_link_order=np.concatenate([layout.fls_link_order, np.arange(n, n + added)]),
        swarm_link_order=layout.swarm_link_order,
    ), standby


def _spread(positions: np.ndarray, members: np.ndarray, count: int) -> list[int]:
    """Up to `count` of `members`, spread out: the one nearest their centroid, then each the farthest from those
    taken (ties: the lowest id). Repeats members when the swarm is smaller than `count`."""
    points = positions[members]
    first = int(np.argmin(np.linalg.norm(points - points.mean(axis=0), axis=1)))
    chosen = [first]
    nearest = np.linalg.norm(points - points[first], axis=1)
    while len(chosen) < count:
        k = int(np.argmax(nearest))
        chosen.append(k)
        nearest = np.minimum(nearest, np.linalg.norm(points - points[k], axis=1))
    return [int(members[k]) for k in chosen]


def _sphere(count: int) -> np.ndarray:
    """(count, 3) unit vectors spread evenly over the sphere (a Fibonacci lattice): deterministic, no random draw."""
    k = np.arange(count) + 0.5
    z = 1 - 2 * k / count
    r = np.sqrt(1 - z * z)
    phi = np.pi * (1 + 5**0.5) * k
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])
