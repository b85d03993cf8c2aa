"""Spanning trees of FLS clouds: Euclidean MSTs (exact complete graphs up to `DENSE_LIMIT` points, a k-nearest-
neighbour graph joined by Borůvka steps above that) and the line-of-sight MST that prefers links some camera sees.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, minimum_spanning_tree
from scipy.spatial import cKDTree
from scipy.spatial.distance import pdist

from planner.cameras import seen_by_some_camera

DENSE_LIMIT = 512
NEIGHBOURS = 16
TINY = 1e-300  # scipy's MST reads a zero weight as "no edge": coincident points get this instead


def euclidean_mst(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Edges (i, j) of a minimum spanning tree of `points` under Euclidean distance (n − 1 edges)."""
    n = len(points)
    if n < 2:
        return np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64)
    if n <= DENSE_LIMIT:  # complete graph, given as sparse entries (a dense matrix would drop weights below 1e-8)
        rows, cols = np.triu_indices(n, 1)
        graph = coo_matrix((np.maximum(pdist(points), TINY), (rows, cols)), shape=(n, n)).tocsr()
        tree = minimum_spanning_tree(graph).tocoo()
        return tree.row.astype(np.int64), tree.col.astype(np.int64)
    kd = cKDTree(points)
    dist, nbr = kd.query(points, k=min(n, NEIGHBOURS + 1))
    rows = np.repeat(np.arange(n), dist.shape[1] - 1)
    cols, weights = nbr[:, 1:].ravel(), np.maximum(dist[:, 1:].ravel(), TINY)
    while True:
        graph = coo_matrix((weights, (rows, cols)), shape=(n, n)).tocsr()
        tree = minimum_spanning_tree(graph).tocoo()
        count, component = connected_components(tree, directed=False)
        if count == 1:
            return tree.row.astype(np.int64), tree.col.astype(np.int64)
        # Borůvka: the shortest edge leaving each component belongs to the Euclidean MST.
        extra = [_shortest_edge_out(points, component == c) for c in range(count)]
        rows = np.concatenate([tree.row, [e[0] for e in extra]])
        cols = np.concatenate([tree.col, [e[1] for e in extra]])
        weights = np.concatenate([tree.data, [max(e[2], TINY) for e in extra]])


def _shortest_edge_out(points: np.ndarray, inside: np.ndarray) -> tuple[int, int, float]:
    outside_ids = np.flatnonzero(~inside)
    dist, nearest = cKDTree(points[outside_ids]).query(points[inside])
    best = int(np.argmin(dist))
    return int(np.flatnonzero(inside)[best]), int(outside_ids[nearest[best]]), float(dist[best])


def lightest_spanning_tree(n: int, a: np.ndarray, b: np.ndarray,
                            weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """MST edges of the graph with edges (a, b, weights); of duplicate (a, b) entries the lightest counts."""
    row, col, data = lightest_links(a, b, np.maximum(weights, TINY))
    tree = minimum_spanning_tree(coo_matrix((data, (row, col)), shape=(n, n)).tocsr()).tocoo()
    return tree.row.astype(np.int64), tree.col.astype(np.int64)


def lightest_links(a: np.ndarray, b: np.ndarray, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(a, b, weights) with only the lightest of duplicate (a, b) entries, sorted by (a, b): scipy's sparse graphs
    would add duplicates up."""
    order = np.lexsort((weights, b, a))
    a, b, weights = a[order], b[order], weights[order]
    first = np.ones(len(a), dtype=bool)
    first[1:] = (a[1:] != a[:-1]) | (b[1:] != b[:-1])
    return a[first], b[first], weights[first]



@dataclass(frozen=True)
class LineOfSight:
    """Ours: build trees whose links some camera type sees (lens `lens`) and that stay within `tmax_m` wherever the
    geometry allows (`build_layout`)."""

    tmax_m: float
    lens: str


def sighted_mst(points: np.ndarray, sight: LineOfSight) -> tuple[np.ndarray, np.ndarray]:
    """Edges of a spanning tree of `points` made, in this order of preference, of links ≤ Tmax that some camera type
    sees, links ≤ Tmax that none sees, and longer links (those of the Euclidean MST, so the tree always spans);
    shortest first within each class. Kruskal takes the classes in turn, so no spanning tree has fewer unseen links
    among trees with the fewest links over Tmax, and no tree has fewer links over Tmax."""
    n = len(points)
    if n < 2:
        return np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64)
    pairs = cKDTree(points).query_pairs(sight.tmax_m, output_type="ndarray")
    mst_rows, mst_cols = euclidean_mst(points)
    far = np.linalg.norm(points[mst_rows] - points[mst_cols], axis=1) > sight.tmax_m
    a, b = np.concatenate([pairs[:, 0], mst_rows[far]]), np.concatenate([pairs[:, 1], mst_cols[far]])
    return lightest_spanning_tree(n, a, b, sighted_weights(points[b] - points[a], sight))


def sighted_weights(vectors: np.ndarray, sight: LineOfSight) -> np.ndarray:
    """Kruskal weights of candidate links (vectors from one end to the other) that rank seen links ≤ Tmax, then
    unseen ones ≤ Tmax, then longer ones: every link ≤ Tmax weighs at most Tmax, so the penalties Tmax and 2·Tmax
    put the three classes strictly in order."""
    length = np.linalg.norm(vectors, axis=1)
    return (length + np.where(seen_by_some_camera(vectors, sight.lens), 0.0, sight.tmax_m)
            + np.where(length > sight.tmax_m, 2 * sight.tmax_m, 0.0))
