"""All swarms' FLS-trees at once (`planner.forest`) equal the trees built swarm by swarm, ties included."""

from __future__ import annotations

import numpy as np
import pytest

from planner import trees
from planner.builtins import grid_points
from planner.forest import bfs_forest, forest_edges
from planner.plan import NO_FLS

SIGHT = trees.LineOfSight(0.08, "wide")


def _clouds():
    rng = np.random.default_rng(5)
    random_cloud = rng.uniform(0, 0.6, size=(900, 3))
    lattice = grid_points(2.0, 0.07)  # a flat lattice: many links of equal length, so Kruskal's ties matter
    lattice[::7, 2] += 0.03  # some links tilted out of every camera's view
    return {"random": random_cloud, "lattice": lattice}


def _one_by_one(points, members, sight):
    edges = set()
    for ids in members:
        r, c = trees.euclidean_mst(points[ids]) if sight is None else trees.sighted_mst(points[ids], sight)
        edges |= set(zip(ids[r].tolist(), ids[c].tolist(), strict=True))
    return edges


@pytest.mark.parametrize("cloud", ["random", "lattice"])
@pytest.mark.parametrize("sight", [None, SIGHT], ids=["mst", "sighted"])
def test_forest_edges_are_the_union_of_each_swarms_tree(cloud, sight):
    points = _clouds()[cloud]
    rng = np.random.default_rng(8)
    labels = rng.integers(0, 12, size=len(points))
    labels[:trees.DENSE_LIMIT + 40] = 12  # one swarm above DENSE_LIMIT takes the one-by-one path
    labels[-1] = 13  # and a swarm of one FLS has no edge
    members = [np.flatnonzero(labels == k) for k in range(14)]
    rows, cols = forest_edges(points, labels, members, sight)
    assert set(zip(rows.tolist(), cols.tolist(), strict=True)) == _one_by_one(points, members, sight)
    assert len(rows) == len(points) - len(members)


def test_bfs_forest_walks_each_tree_as_its_own_walk_does():
    points = _clouds()["lattice"]
    labels = np.arange(len(points)) % 5
    members = [np.flatnonzero(labels == k) for k in range(5)]
    roots = np.array([ids[len(ids) // 2] for ids in members])
    rows, cols = forest_edges(points, labels, members, None)
    rank, pred = bfs_forest(len(points), rows, cols, roots)
    for ids, root in zip(members, roots, strict=True):
        inside = np.isin(rows, ids)
        local = {int(g): i for i, g in enumerate(ids)}
        r = np.array([local[int(g)] for g in rows[inside]])
        c = np.array([local[int(g)] for g in cols[inside]])
        visit, local_pred = trees.bfs_tree(len(ids), r, c, local[int(root)])
        np.testing.assert_array_equal(ids[np.argsort(rank[ids])], ids[visit])
        expected = np.where(local_pred == NO_FLS, NO_FLS, ids[np.maximum(local_pred, 0)])
        np.testing.assert_array_equal(pred[ids], expected)
