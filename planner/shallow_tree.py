"""Ours (session 18): the swarm-tree of fewest levels over the swarms' candidate links (`hub plan --swarm-tree
shallow`, the default).

Why: a swarm is placed against its parent only once the parent is placed (ISR's notices run down the swarm-tree), so
the time until the last swarm is placed grows with the tree's depth. The MST over swarm centres of an elongated
shape is a long chain: the skateboard's is 11 levels deep at G = 50 and 57 at G = 5; this tree is 4 and 20. Every
link is still one of the candidates the MST chooses from, so a child's primary and its anchor stay within Tmax
wherever the swarms are adjacent.

A link's class ranks it (0: adjacent swarms, the link seen by some camera type; 1: adjacent, unseen; 2: a fall-back
link of the centre MST where no adjacent swarm connects), so a path from the root costs, in this order: its fall-back
links, its unseen links, its links, the sum of its links' centre distances. The root is the swarm whose costliest
path to another swarm costs least (ties: the lower index); each other swarm's parent is its predecessor on its
cheapest path from the root. (Measured on the skateboard, G = 50, seeds 0–2, model sensor: breaking ties by the
smaller sum of all paths' costs and then the nearest centre instead made a tree as shallow that converged no sooner
than the MST's; this one converged in 11.5–14.5 s against the MST's 16.5–17.5 s; docs/REPRODUCTION.md section 7.)
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix, csr_matrix
from scipy.sparse.csgraph import dijkstra

from planner.spanning import lightest_links

ROOT_BATCH = 256  # sources per all-pairs call: bounds memory to ROOT_BATCH × swarms costs


def shallowest_tree(n: int, a: np.ndarray, b: np.ndarray, classes: np.ndarray,
                    lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """(rows, cols, root): the tree's n − 1 links (child, parent) over candidate links (a, b) of classes 0/1/2 and
    centre distances `lengths` between n swarms; the candidates must connect all n (module docstring)."""
    if n < 2:
        return np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64), 0
    # One float weight per link orders paths as the module docstring says: classes cost 1, n + 1 and (n + 1)², and
    # every link adds its length over (n + 1) × the longest possible one, so a path's lengths add up to less than 1
    # and no path has n links: each term outweighs everything after it. The integer parts stay exact in float64.
    longest = float(lengths.max()) + 1.0
    weight = np.array([1.0, n + 1.0, (n + 1.0) ** 2])[classes] + lengths / (longest * (n + 1))
    lo, hi, weight = lightest_links(np.minimum(a, b), np.maximum(a, b), weight)
    graph = coo_matrix((weight, (lo, hi)), shape=(n, n)).tocsr()
    root = _centre(graph, n)
    _cost, predecessor = dijkstra(graph, directed=False, indices=root, return_predecessors=True)
    child = np.flatnonzero(predecessor >= 0)
    return child.astype(np.int64), predecessor[child].astype(np.int64), root


def _centre(graph: csr_matrix, n: int) -> int:
    """The swarm whose costliest path costs least (ties: the lower index)."""
    worst = np.empty(n)
    for start in range(0, n, ROOT_BATCH):
        sources = np.arange(start, min(n, start + ROOT_BATCH))
        worst[sources] = dijkstra(graph, directed=False, indices=sources).max(axis=1)
    return int(np.argmin(worst))
