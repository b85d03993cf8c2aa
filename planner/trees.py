"""Paper step 2b: the swarm-tree over swarm centroids and one FLS-tree per swarm, both minimum spanning trees walked
breadth first (SPEC 2.4–2.5), with FLS ids renumbered so a swarm's members are contiguous in BFS order.

Scales to 100k FLSs: MSTs come from `planner.spanning` (scipy's sparse-graph routines), all swarms' FLS-trees at once
(`planner.forest`); closest cross-swarm pairs come from KD-trees.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import breadth_first_order, connected_components
from scipy.spatial import cKDTree

from planner.cameras import seen_by_some_camera
from planner.forest import bfs_forest, forest_edges
from planner.layout import Layout, layout_in_fid_order
from planner.plan import NO_FLS
from planner.shallow_tree import shallowest_tree
from planner.spanning import (  # noqa: F401 (re-exported: trees.X is the planner's tree vocabulary)
    DENSE_LIMIT,
    LineOfSight,
    euclidean_mst,
    lightest_spanning_tree,
    sighted_mst,
)
from planner.swarms import Partition, members_of
from swarical.portable import length

TREE_RULES = ("sighted", "mst")
SWARM_TREE_RULES = ("shallow", "mst")
SEEN, UNSEEN, FALL_BACK = 0, 1, 2  # swarm-tree candidate link classes, in order of preference


def bfs_tree(n: int, rows: np.ndarray, cols: np.ndarray, root: int) -> tuple[np.ndarray, np.ndarray]:
    """(visit order, predecessor per node with NO_FLS for the root) of the undirected tree (rows, cols)."""
    if n == 1:
        return np.zeros(1, dtype=np.int64), np.full(1, NO_FLS, dtype=np.int64)
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n)).tocsr()
    order, predecessors = breadth_first_order(graph, root, directed=False, return_predecessors=True)
    predecessors = np.where(predecessors < 0, NO_FLS, predecessors)
    return order.astype(np.int64), predecessors.astype(np.int64)


def closest_pair(a: np.ndarray, b: np.ndarray) -> tuple[int, int]:
    """Indices (i into a, j into b) of the closest pair of points between two sets."""
    dist, nearest = cKDTree(b).query(a)
    i = int(np.argmin(dist))
    return i, int(nearest[i])


def swarm_tree_edges(points: np.ndarray, labels: np.ndarray, centres: np.ndarray, adjacency_m: float | None,
                     sight_lens: str | None = None, rule: str = "mst") -> tuple[np.ndarray, np.ndarray, int]:
    """(rows, cols, root) of the swarm-tree: the MST over swarm centres rooted at its busiest swarm (paper), or with
    `adjacency_m` a tree over swarms that have two FLSs within `adjacency_m` of each other, so each primary-anchor link
    can be that short (ours): with `rule` "mst" their centre MST, with "shallow" the tree of fewest levels
    (`planner.shallow_tree`). Swarms that are not adjacent are joined by centre-MST links, so the tree always spans.
    With `sight_lens`, swarms adjacent only through links no camera type sees rank after visibly adjacent ones."""
    rows, cols = euclidean_mst(centres)
    if adjacency_m is None or len(centres) < 2:
        return rows, cols, _busiest(len(centres), rows, cols)
    pairs = cKDTree(points).query_pairs(adjacency_m, output_type="ndarray")
    cross = labels[pairs[:, 0]] != labels[pairs[:, 1]]
    a, b = labels[pairs[cross, 0]], labels[pairs[cross, 1]]
    a, b = np.minimum(a, b), np.maximum(a, b)
    all_a, all_b = np.concatenate([a, rows]), np.concatenate([b, cols])
    lengths = np.linalg.norm(centres[all_a] - centres[all_b], axis=1)
    classes = np.full(len(all_a), FALL_BACK)  # fall-back links only where no adjacent swarm connects
    classes[:len(a)] = SEEN
    if sight_lens is not None:  # adjacent only through links no camera type sees: after every visibly adjacent pair
        seen = seen_by_some_camera(points[pairs[cross, 1]] - points[pairs[cross, 0]], sight_lens)
        classes[:len(a)] = np.where(seen, SEEN, UNSEEN)
    if rule == "shallow":
        return shallowest_tree(len(centres), all_a, all_b, classes, lengths)
    span = length(centres.max(axis=0) - centres.min(axis=0)) + 1.0
    rows, cols = lightest_spanning_tree(len(centres), all_a, all_b, lengths + np.array([0.0, span, 10 * span])[classes])
    return rows, cols, _busiest(len(centres), rows, cols)


def _busiest(n: int, rows: np.ndarray, cols: np.ndarray) -> int:
    """The swarm with the most swarm-tree links (the reference's root; ties: the lowest index)."""
    return int(np.argmax(np.bincount(np.concatenate([rows, cols]), minlength=n)))


def unseen_lower_bound(points: np.ndarray, sight: LineOfSight) -> int:
    """The fewest unseen links a spanning tree of `points` with the fewest links over Tmax can have (dark FLSs
    aside): pieces of the graph of seen links ≤ Tmax minus pieces of the graph of all links ≤ Tmax."""
    n = len(points)
    pairs = cKDTree(points).query_pairs(sight.tmax_m, output_type="ndarray")
    seen = seen_by_some_camera(points[pairs[:, 1]] - points[pairs[:, 0]], sight.lens)

    def pieces(edges: np.ndarray) -> int:
        graph = coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
        return int(connected_components(graph, directed=False)[0])

    return pieces(pairs[seen]) - pieces(pairs)


def closest_seen_pair(a: np.ndarray, b: np.ndarray, sight: LineOfSight) -> tuple[int, int]:
    """(i into a, j into b): the closest pair within Tmax that some camera type sees, else the closest pair."""
    near = cKDTree(a).sparse_distance_matrix(cKDTree(b), sight.tmax_m, output_type="ndarray")
    if len(near):
        seen = np.flatnonzero(seen_by_some_camera(b[near["j"]] - a[near["i"]], sight.lens))
        if seen.size:
            k = seen[int(np.argmin(near["v"][seen]))]
            return int(near["i"][k]), int(near["j"][k])
    return closest_pair(a, b)


def build_layout(points: np.ndarray, partition: Partition, adjacency_m: float | None = None,
                 sight: LineOfSight | None = None, swarm_tree: str = "mst") -> Layout:
    """Swarm-tree, primaries/anchors and FLS-trees for a partition of `points` (metres); `adjacency_m` and
    `swarm_tree` (its rule): see `swarm_tree_edges`. Without `sight` the paper's trees (MSTs, closest pairs); with it
    ours: `sighted_mst` FLS-trees, `closest_seen_pair` primaries/anchors and a swarm-tree preferring visibly adjacent
    swarms."""
    used, labels = np.unique(partition.labels, return_inverse=True)  # k-means may leave a label empty
    centres = partition.centres[used]
    s = len(used)
    members = members_of(labels, s)

    rows, cols, root = swarm_tree_edges(points, labels, centres, adjacency_m, None if sight is None else sight.lens,
                                        swarm_tree)
    swarm_order, swarm_pred = bfs_tree(s, rows, cols, root)
    new_sid = np.empty(s, dtype=np.int64)
    new_sid[swarm_order] = np.arange(s)

    primary = np.full(s, NO_FLS, dtype=np.int64)  # point index, per k-means label
    anchor_of = np.full(len(points), NO_FLS, dtype=np.int64)
    root = int(swarm_order[0])
    root_members = members[root]
    primary[root] = root_members[int(np.argmin(np.linalg.norm(points[root_members] - centres[root], axis=1)))]
    for child in swarm_order[1:]:
        parent = int(swarm_pred[child])
        a, b = points[members[child]], points[members[parent]]
        i, j = closest_pair(a, b) if sight is None else closest_seen_pair(a, b, sight)
        primary[child] = members[child][i]
        anchor_of[primary[child]] = members[parent][j]

    rows, cols = forest_edges(points, labels, members, sight)
    rank, parent_of = bfs_forest(len(points), rows, cols, primary)
    # new fid -> point index: swarms in swarm-tree BFS order, each swarm's members in its FLS-tree's BFS order
    order = np.lexsort((rank, new_sid[labels]))
    fid_of = np.empty(len(points), dtype=np.int64)
    fid_of[order] = np.arange(len(points))

    def renumber(refs: np.ndarray) -> np.ndarray:
        return np.where(refs == NO_FLS, NO_FLS, fid_of[np.maximum(refs, 0)])

    swarm_parent = np.full(s, NO_FLS, dtype=np.int64)
    has_parent = swarm_pred != NO_FLS
    swarm_parent[new_sid[has_parent]] = new_sid[swarm_pred[has_parent]]
    return layout_in_fid_order(points[order], new_sid[labels[order]], renumber(parent_of[order]),
                               renumber(anchor_of[order]), swarm_parent)
