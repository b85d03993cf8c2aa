"""Every swarm's FLS-tree in a few sparse-graph calls instead of several per swarm (2000 swarms at 100k FLSs).

The trees are exactly those `trees.euclidean_mst` / `trees.sighted_mst` and `trees.bfs_tree` give swarm by swarm:
  - Kruskal on a graph of disjoint swarms picks, within each swarm, the same edges as on that swarm alone (scipy sorts
    the weights stably, and a swarm's members keep their relative order, so ties fall the same way; a test compares);
  - a breadth-first walk from one extra node linked to every swarm's root visits each swarm's members in the order a
    walk from that root alone does (the queue interleaves swarms but keeps each swarm's own order).
Swarms larger than `trees.DENSE_LIMIT` (their MST comes from a k-NN graph) are still done one by one.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import breadth_first_order, minimum_spanning_tree
from scipy.spatial import cKDTree
from scipy.spatial.distance import pdist

from planner import spanning as trees
from planner.plan import NO_FLS

EDGE_BATCH = 4_000_000  # complete-graph edges per MST call (bounds memory for large swarms)


def forest_edges(points: np.ndarray, labels: np.ndarray, members: list[np.ndarray],
                 sight: trees.LineOfSight | None) -> tuple[np.ndarray, np.ndarray]:
    """(rows, cols) in point indices: the union over swarms of each swarm's FLS-tree edges; `labels` the swarm of each
    point, `members[k]` the point indices of swarm k, ascending."""
    small = [ids for ids in members if 1 < len(ids) <= trees.DENSE_LIMIT]
    rows, cols = [], []
    mst_rows, mst_cols = _complete_graph_msts(points, small)
    if sight is None:
        rows.append(mst_rows)
        cols.append(mst_cols)
    elif small:
        a, b = _sighted_candidates(points, labels, small, mst_rows, mst_cols, sight)
        r, c = trees.lightest_spanning_tree(len(points), a, b, trees.sighted_weights(points[b] - points[a], sight))
        rows.append(r)
        cols.append(c)
    for ids in members:
        if len(ids) > trees.DENSE_LIMIT:
            r, c = trees.euclidean_mst(points[ids]) if sight is None else trees.sighted_mst(points[ids], sight)
            rows.append(ids[r])
            cols.append(ids[c])
    if not rows:
        return np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64)
    return np.concatenate(rows).astype(np.int64), np.concatenate(cols).astype(np.int64)


def _complete_graph_msts(points: np.ndarray, swarms: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Union of the Euclidean MSTs of each swarm's complete graph (what `trees.euclidean_mst` does up to DENSE_LIMIT),
    a batch of swarms per MST call."""
    rows, cols, batch, size = [], [], [], 0
    for ids in [*swarms, None]:
        if ids is not None:
            batch.append(ids)
            size += len(ids) * (len(ids) - 1) // 2
        if batch and (ids is None or size >= EDGE_BATCH):
            r, c, w, pairs = [], [], [], {}
            for part in batch:
                if len(part) not in pairs:
                    pairs[len(part)] = np.triu_indices(len(part), 1)
                i, j = pairs[len(part)]
                r.append(part[i])
                c.append(part[j])
                w.append(np.maximum(pdist(points[part]), trees.TINY))
            graph = coo_matrix((np.concatenate(w), (np.concatenate(r), np.concatenate(c))),
                               shape=(len(points), len(points))).tocsr()
            tree = minimum_spanning_tree(graph).tocoo()
            rows.append(tree.row)
            cols.append(tree.col)
            batch, size = [], 0
    if not rows:
        return np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64)
    return np.concatenate(rows).astype(np.int64), np.concatenate(cols).astype(np.int64)


def _sighted_candidates(points: np.ndarray, labels: np.ndarray, swarms: list[np.ndarray], mst_rows: np.ndarray,
                        mst_cols: np.ndarray, sight: trees.LineOfSight) -> tuple[np.ndarray, np.ndarray]:
    """The candidate links `trees.sighted_mst` weighs, for all of `swarms` at once: pairs within Tmax inside a swarm
    (i < j, as a swarm's own KD-tree gives them, since members ascend), then the MST links longer than Tmax."""
    ids = np.concatenate(swarms)
    pairs = ids[cKDTree(points[ids]).query_pairs(sight.tmax_m, output_type="ndarray")]
    pairs = np.sort(pairs[labels[pairs[:, 0]] == labels[pairs[:, 1]]], axis=1)
    far = np.linalg.norm(points[mst_rows] - points[mst_cols], axis=1) > sight.tmax_m
    return np.concatenate([pairs[:, 0], mst_rows[far]]), np.concatenate([pairs[:, 1], mst_cols[far]])


def bfs_forest(n: int, rows: np.ndarray, cols: np.ndarray, roots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(rank of each node in a breadth-first walk, predecessor per node with NO_FLS for the roots) over the forest
    (rows, cols) of n nodes, one walk per tree from its root in `roots`."""
    hub = n  # an extra node linked to every root: one walk instead of one per tree
    graph = coo_matrix((np.ones(len(rows) + len(roots)),
                        (np.concatenate([rows, np.full(len(roots), hub)]), np.concatenate([cols, roots]))),
                       shape=(n + 1, n + 1)).tocsr()
    order, predecessors = breadth_first_order(graph, hub, directed=False, return_predecessors=True)
    rank = np.empty(n + 1, dtype=np.int64)
    rank[order] = np.arange(len(order))
    predecessors = predecessors[:n].astype(np.int64)
    return rank[:n], np.where((predecessors < 0) | (predecessors == hub), NO_FLS, predecessors)
