"""Swarms: ⌈F/G⌉ k-means swarms, and our repair that keeps every swarm connected by links ≤ Tmax."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from planner import builtins, sampling, swarms, trees
from planner.pipeline import PlanRequest, plan_from_input
from planner.plan import TrackingSensor
from planner.stats import plan_statistics

TMAX = 0.08


@pytest.fixture(scope="module")
def cloud():
    points, _ = sampling.sample_mesh(builtins.sphere(2.0), TrackingSensor(0.06, TMAX), np.random.default_rng(2))
    return points


def _pieces_per_swarm(points, labels):
    pairs = cKDTree(points).query_pairs(TMAX, output_type="ndarray")
    inside = pairs[labels[pairs[:, 0]] == labels[pairs[:, 1]]]
    n = len(points)
    _count, piece = connected_components(coo_matrix((np.ones(len(inside)), (inside[:, 0], inside[:, 1])),
                                                    shape=(n, n)), directed=False)
    return np.array([len(np.unique(piece[labels == k])) for k in range(labels.max() + 1)])


def test_kmeans_makes_ceil_f_over_g_swarms(cloud):
    partition = swarms.kmeans_swarms(cloud, 50, seed=0)
    assert len(np.unique(partition.labels)) == swarms.swarm_count(len(cloud), 50) == int(np.ceil(len(cloud) / 50))


def test_kmeans_is_sklearns_exact_kmeans_up_to_the_limit_and_mini_batch_above(cloud, monkeypatch):
    from sklearn.cluster import KMeans

    k = swarms.swarm_count(len(cloud), 50)
    exact = KMeans(n_clusters=k, random_state=4, n_init=1, init="k-means++").fit(cloud).labels_
    np.testing.assert_array_equal(swarms.kmeans_swarms(cloud, 50, seed=4).labels, exact)
    monkeypatch.setattr(swarms, "KMEANS_PP_LIMIT", len(cloud) * k - 1)  # this cloud is now "large"
    large = swarms.kmeans_swarms(cloud, 50, seed=4)
    assert len(np.unique(large.labels)) == k and not np.array_equal(large.labels, exact)
    np.testing.assert_array_equal(swarms.kmeans_swarms(cloud, 50, seed=4).labels, large.labels)  # seeded


def test_kmeans_cells_fall_apart_and_the_repair_joins_them(cloud):
    partition = swarms.kmeans_swarms(cloud, 50, seed=0)
    assert _pieces_per_swarm(cloud, partition.labels).max() > 1  # the problem is real on a sampled surface
    repaired = swarms.connect_swarms(cloud, partition, TMAX)
    assert (_pieces_per_swarm(cloud, repaired.labels) == 1).all()
    assert len(np.unique(repaired.labels)) == len(np.unique(partition.labels))
    np.testing.assert_allclose(repaired.centres[3], cloud[repaired.labels == 3].mean(axis=0))


def test_adjacent_swarm_tree_keeps_every_primary_anchor_link_within_tmax(cloud):
    partition = swarms.connect_swarms(cloud, swarms.kmeans_swarms(cloud, 50, seed=0), TMAX)
    layout = trees.build_layout(cloud, partition, adjacency_m=TMAX)
    primary = np.flatnonzero(layout.anchor >= 0)
    links = np.linalg.norm(layout.positions[primary] - layout.positions[layout.anchor[primary]], axis=1)
    assert links.max() <= TMAX


def test_our_swarms_need_far_fewer_range_dark_flss_than_plain_kmeans():
    """Dark FLSs for long links only (`--dark chain`): the sighted rule's line-of-sight detours are another matter."""
    ours = plan_statistics(plan_from_input(PlanRequest("builtin:sphere", size_m=2.0, seed=2, dark="chain")).plan)
    plain = plan_statistics(plan_from_input(PlanRequest("builtin:sphere", size_m=2.0, seed=2, dark="chain",
                                                        connect_swarms=False)).plan)
    assert ours["links_over_tmax"] == plain["links_over_tmax"] == 0
    assert ours["dark"] < plain["dark"] / 4
