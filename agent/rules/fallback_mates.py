"""Rule "fallback mates" (options `fallback_mates`, `descendant_fallbacks`)."""

from __future__ import annotations

import numpy as np

from agent.tree_poses import SwarmTree


def fallback_mates(tree: SwarmTree, me: int, count: int, descendants: bool) -> tuple[int, ...]:
    """Whom I look for when I cannot relate myself to my whole swarm through my parent: up to `count` swarm-mates
    outside my subtree (and other than my parent), nearest in the ground truth first. Markers carry ids, so whoever
    the camera frame shows is known by name. With `descendants` my own subtree is included: a child that cannot see
    me cuts its subtree off mine, and a primary (whose subtree is the whole swarm) would otherwise have nobody to look
    for."""
    if count <= 0:
        return ()
    excluded = np.zeros(tree.size, dtype=bool)
    excluded[me if descendants else tree.subtree(me)] = True
    if tree.parent[me] >= 0:
        excluded[tree.parent[me]] = True
    d = np.linalg.norm(tree.targets - tree.targets[me], axis=1)
    d[excluded] = np.inf
    order = [k for k in np.argsort(d, kind="stable")[:count] if np.isfinite(d[k])]
    return tuple(tree.members[k] for k in order)
