"""Rule "derived edge" (option `derive_edges`)."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from agent.tree_poses import TreeLayouts


def derived_parent_edge(layouts: TreeLayouts, me: int, rel: np.ndarray, known: np.ndarray,
                        mates: Iterable[tuple[int, np.ndarray]]) -> np.ndarray | None:
    """`me` cannot see its parent but measured swarm-mates; through the first (nearest) of them that the known edges
    connect to the parent, the vector from `me` to its parent is m_me→k + p_parent − p_k, broadcast flagged as
    derived so that the primary still relates itself to the whole swarm. `known` should hold measured edges only, so
    that no derived edge is derived from another. None if no such mate."""
    up = int(layouts.tree.parent[me])
    if up < 0:
        return None
    part, p = layouts.parts(rel, known)
    for k, m in mates:
        if part[k] == part[up]:
            return m + p[up] - p[k]
    return None
