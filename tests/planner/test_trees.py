"""Swarm-tree and FLS-trees: minimum spanning trees walked breadth first, primaries at the closest cross-swarm pairs."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.distance import cdist, pdist, squareform

from planner import trees
from planner.plan import NO_FLS
from planner.swarms import kmeans_swarms


def _weight(points, rows, cols):
    return float(np.linalg.norm(points[rows] - points[cols], axis=1).sum())


def _prim_weight(points):
    """Total weight of the Euclidean MST by a plain O(n²) Prim: the obvious oracle."""
    d = squareform(pdist(points))
    inside = np.zeros(len(points), dtype=bool)
    inside[0] = True
    best = d[0].copy()
    total = 0.0
    for _ in range(len(points) - 1):
        best[inside] = np.inf
        j = int(np.argmin(best))
        total += best[j]
        inside[j] = True
        best = np.minimum(best, d[j])
    return total


@pytest.mark.parametrize("n", [1, 2, 50, trees.DENSE_LIMIT + 1, 3000])
def test_euclidean_mst_has_the_minimum_weight(n):
    rng = np.random.default_rng(n)
    points = rng.random((n, 3))
    rows, cols = trees.euclidean_mst(points)
    assert len(rows) == n - 1
    if n > 1:
        assert _weight(points, rows, cols) == pytest.approx(_prim_weight(points), rel=1e-12)


def test_sparse_mst_joins_far_apart_clusters():
    """Above DENSE_LIMIT the k-NN graph of two distant blobs is disconnected; Borůvka steps must join them."""
    rng = np.random.default_rng(1)
    points = np.vstack([rng.random((1500, 3)), rng.random((1500, 3)) + np.array([50.0, 0, 0])])
    rows, cols = trees.euclidean_mst(points)
    assert len(rows) == 2999
    assert _weight(points, rows, cols) == pytest.approx(_prim_weight(points), rel=1e-9)


@pytest.mark.parametrize("n", [3, trees.DENSE_LIMIT + 3])
def test_coincident_points_are_joined_by_their_zero_length_link(n):
    points = np.vstack([np.zeros((2, 3)), np.random.default_rng(0).random((n - 2, 3)) + 1.0])
    rows, cols = trees.euclidean_mst(points)
    assert len(rows) == n - 1
    assert {0, 1} in [{int(a), int(b)} for a, b in zip(rows, cols, strict=True)]


@pytest.fixture(scope="module")
def layout_and_points():
    rng = np.random.default_rng(7)
    points = rng.random((600, 3)) * [2.0, 1.0, 0.5]
    return trees.build_layout(points, kmeans_swarms(points, 40, seed=0)), points


def test_layout_renumbers_swarms_and_flss_in_bfs_order(layout_and_points):
    layout, points = layout_and_points
    assert sorted(map(tuple, layout.positions)) == sorted(map(tuple, points))
    assert layout.swarm_parent[0] == NO_FLS and (layout.swarm_parent[1:] < np.arange(1, len(layout.swarm_parent))).all()
    assert (np.diff(layout.swarm) >= 0).all()  # a swarm's members are contiguous
    has = layout.parent != NO_FLS
    assert (layout.parent[has] < np.flatnonzero(has)).all()  # BFS: parent before child
    assert (layout.swarm[layout.parent[has]] == layout.swarm[has]).all()


def test_primary_and_anchor_are_the_closest_pair_of_parent_and_child_swarm(layout_and_points):
    layout, _ = layout_and_points
    for primary in np.flatnonzero(layout.anchor != NO_FLS):
        child, parent = layout.swarm[primary], layout.swarm_parent[layout.swarm[primary]]
        a = layout.positions[layout.swarm == child]
        b = layout.positions[layout.swarm == parent]
        closest = cdist(a, b).min()
        assert np.linalg.norm(layout.positions[primary] - layout.positions[layout.anchor[primary]]) == pytest.approx(
            closest, rel=1e-12)
        assert layout.parent[primary] == NO_FLS


def test_each_fls_tree_is_a_minimum_spanning_tree_of_its_swarm(layout_and_points):
    layout, _ = layout_and_points
    for sid in range(len(layout.swarm_parent)):
        ids = np.flatnonzero(layout.swarm == sid)
        has = ids[layout.parent[ids] != NO_FLS]
        weight = np.linalg.norm(layout.positions[has] - layout.positions[layout.parent[has]], axis=1).sum()
        assert weight == pytest.approx(_prim_weight(layout.positions[ids]), rel=1e-12)


def test_swarm_tree_root_has_the_highest_degree(layout_and_points):
    layout, _ = layout_and_points
    degree = np.bincount(layout.swarm_parent[1:], minlength=len(layout.swarm_parent)) + (layout.swarm_parent != NO_FLS)
    assert degree[0] == degree.max()
