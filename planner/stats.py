"""Statistics of a plan (paper section 5.2, Figures 10–13): swarm sizes, link lengths in both trees, branching
factors, swarm-tree depth, dark count, camera mix, spacing, and links the cameras cannot see.

Everything is computed from the plan alone, so `hub inspect` reports the same numbers `hub plan` printed.
"""

from __future__ import annotations

import numpy as np

from planner.cameras import headings
from planner.plan import CAMERA_TYPES, NO_FLS, Plan
from planner.plan_file import plan_digest
from planner.sampling import nearest_spacing
from sensing.visibility import camera_sees


def swarm_depths(swarm_parent: np.ndarray) -> np.ndarray:
    """(S,) depth of each swarm in the swarm-tree (root 0); parents precede children, so one pass suffices."""
    depth = np.zeros(len(swarm_parent), dtype=np.int64)
    for sid in range(1, len(swarm_parent)):
        depth[sid] = depth[swarm_parent[sid]] + 1
    return depth


def fls_tree_links(plan: Plan) -> np.ndarray:
    """(N − S,) lengths of FLS-tree links (child → parent), metres."""
    child = np.flatnonzero(plan.parent != NO_FLS)
    return np.linalg.norm(plan.positions[child] - plan.positions[plan.parent[child]], axis=1)


def swarm_tree_links(plan: Plan) -> np.ndarray:
    """(S − 1,) lengths of swarm-tree links (primary → anchor), metres."""
    primary = np.flatnonzero(plan.anchor != NO_FLS)
    return np.linalg.norm(plan.positions[primary] - plan.positions[plan.anchor[primary]], axis=1)


def branching(owner: np.ndarray, groups: int) -> np.ndarray:
    """(groups,) how many entries name each group (children per FLS or per swarm)."""
    return np.bincount(owner[owner != NO_FLS], minlength=groups)


def unseen_links(plan: Plan) -> np.ndarray:
    """Ids of localizing FLSs whose camera type (with the plan's lens) does not see the FLS they localize against."""
    fids, vectors = headings(plan.positions, plan.parent, plan.anchor)
    return fids[~camera_sees(plan.camera[fids], vectors, plan.sensor.camera)]


def _spread(values: np.ndarray) -> dict[str, float | None]:
    if values.size == 0:
        return {"min": None, "median": None, "max": None}
    return {"min": float(values.min()), "median": float(np.median(values)), "max": float(values.max())}


def _histogram(values: np.ndarray) -> dict[str, int]:
    counts = np.bincount(values) if values.size else np.zeros(0, dtype=np.int64)
    return {str(k): int(c) for k, c in enumerate(counts) if c}


def plan_statistics(plan: Plan) -> dict:
    """Every statistic of `plan` as a JSON-ready dict (lengths in metres; keys listed in docs/PLANNER.md)."""
    tmin, tmax = plan.sensor.tmin_m, plan.sensor.tmax_m
    fls_links, swarm_links = fls_tree_links(plan), swarm_tree_links(plan)
    every_link = np.concatenate([fls_links, swarm_links])
    sizes = np.bincount(plan.swarm, minlength=plan.swarm_count)
    cams = np.bincount(plan.camera, minlength=len(CAMERA_TYPES))
    spacing = nearest_spacing(plan.positions[~plan.dark])
    finite = spacing[np.isfinite(spacing)]
    return {
        "fls": plan.fls_count,
        "illuminating": int((~plan.dark).sum()),
        "dark": int(plan.dark.sum()),
        "standbys": int(plan.standby.sum()),
        "swarms": plan.swarm_count,
        "swarm_tree_depth": int(swarm_depths(plan.swarm_parent).max()),
        "cameras": {name: int(c) for name, c in zip(CAMERA_TYPES, cams, strict=True)},
        "fls_tree_link_m": _spread(fls_links),
        "swarm_tree_link_m": _spread(swarm_links),
        "links_over_tmax": int((every_link > tmax).sum()),
        "links_under_tmin": int((every_link < tmin).sum()),
        "unseen_links": int(unseen_links(plan).size),
        "swarm_size": _spread(sizes),
        "fls_tree_branching": _histogram(branching(plan.parent, plan.fls_count)),
        "swarm_tree_branching": _histogram(branching(plan.swarm_parent, plan.swarm_count)),
        "nn_spacing_m": {**_spread(finite), "in_range": float(np.mean((finite >= tmin) & (finite <= tmax)))
                         if finite.size else None},
        "range_m": [tmin, tmax],
        "lens": plan.sensor.camera,
        "group": plan.group_size,
        "seed": plan.seed,
        "source": plan.source,
        "options": dict(plan.options),
        "planner_version": plan.planner_version,
        "digest": plan_digest(plan),
    }


def summary_line(stats: dict) -> str:
    """One line for a person: counts, depth, camera mix and the link checks."""
    cams = stats["cameras"]
    standbys = f" of which {stats['standbys']} standbys" if stats["standbys"] else ""
    return (f"{stats['fls']} FLSs ({stats['illuminating']} illuminating, {stats['dark']} dark{standbys}), "
            f"{stats['swarms']} "
            f"swarms, swarm-tree depth {stats['swarm_tree_depth']}, cameras top/side/bottom "
            f"{cams['top']}/{cams['side']}/{cams['bottom']}, links > Tmax {stats['links_over_tmax']}, "
            f"< Tmin {stats['links_under_tmin']}, unseen {stats['unseen_links']}")
