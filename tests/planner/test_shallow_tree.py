"""The swarm-tree of fewest levels (`planner.shallow_tree`, `hub plan --swarm-tree shallow`, the default)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import breadth_first_order

from orchestrator.cli import main
from planner import trees
from planner.pipeline import PlanRequest, check_request, plan_from_input
from planner.plan_file import load_plan
from planner.shallow_tree import shallowest_tree
from planner.stats import swarm_depths
from swarical.errors import UserError


def _depths(n, rows, cols, root):
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n)).tocsr()
    order, pred = breadth_first_order(graph, root, directed=False, return_predecessors=True)
    assert len(order) == n  # it spans
    depth = np.zeros(n, dtype=int)
    for node in order[1:]:
        depth[node] = depth[pred[node]] + 1
    return depth


def test_a_chain_is_rooted_at_its_middle_swarm():
    n = 9
    a, b = np.arange(n - 1), np.arange(1, n)
    rows, cols, root = shallowest_tree(n, a, b, np.zeros(n - 1, dtype=int), np.ones(n - 1))
    assert root == 4 and len(rows) == n - 1
    assert _depths(n, rows, cols, root).max() == 4  # the busiest-swarm root of the same chain (swarm 1) gives 7


def test_among_trees_as_shallow_the_straightest_wins_and_the_most_central_root():
    """Five swarms on a line, all pairwise adjacent: every root gives depth 1; the middle one's farthest is nearest."""
    x = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    a, b = np.triu_indices(5, 1)
    _rows, cols, root = shallowest_tree(5, a, b, np.zeros(len(a), dtype=int), np.abs(x[a] - x[b]))
    assert root == 2 and set(cols) == {2}


def test_unseen_and_fall_back_links_are_taken_only_where_seen_ones_do_not_reach():
    """A seen chain 0-1-2-3-4 with an unseen short cut 0-4 and a fall-back link 1-3: the tree keeps to the chain
    although both would make it shallower; a swarm reached only by an unseen link (5) takes it."""
    a = np.array([0, 1, 2, 3, 0, 1, 4])
    b = np.array([1, 2, 3, 4, 4, 3, 5])
    classes = np.array([trees.SEEN] * 4 + [trees.UNSEEN, trees.FALL_BACK, trees.UNSEEN])
    rows, cols, root = shallowest_tree(6, a, b, classes, np.ones(7))
    links = {frozenset(link) for link in zip(rows.tolist(), cols.tolist(), strict=True)}
    assert links == {frozenset(p) for p in ((0, 1), (1, 2), (2, 3), (3, 4), (4, 5))}
    assert root == 4  # its costliest path is the one unseen link; from 2 it is two seen links and that one


def test_duplicate_candidates_count_once_at_their_cheapest():
    """The centre MST repeats adjacent pairs as fall-back links; scipy would add duplicate weights up."""
    a, b = np.array([0, 1, 0, 1]), np.array([1, 2, 2, 0])
    classes = np.array([trees.SEEN, trees.SEEN, trees.SEEN, trees.FALL_BACK])
    rows, cols, root = shallowest_tree(3, a, b, classes, np.array([1.0, 1.0, 1.5, 1.0]))
    # summed, link 0-1 would cost a fall-back link and swarm 2 (farthest 1.5) would be the root
    assert root == 1 and sorted(rows.tolist()) == [0, 2] and set(cols) == {1}


def test_single_swarm():
    rows, _cols, root = shallowest_tree(1, np.empty(0, int), np.empty(0, int), np.empty(0, int), np.empty(0))
    assert (len(rows), root) == (0, 0)


def test_default_plan_is_shallower_and_keeps_every_anchor_link_within_tmax(tmp_path):
    request = {"input": "builtin:sphere", "size_m": 2.0, "seed": 2, "group": 20}
    shallow = plan_from_input(PlanRequest(**request)).plan
    mst = plan_from_input(PlanRequest(**request, swarm_tree="mst")).plan
    assert (shallow.options["swarm_tree"], mst.options["swarm_tree"]) == ("shallow", "mst")
    lit = [plan.positions[~plan.dark] for plan in (shallow, mst)]
    assert np.array_equal(*(p[np.lexsort(p.T)] for p in lit))  # the same illuminating FLSs, renumbered
    assert swarm_depths(shallow.swarm_parent).max() < swarm_depths(mst.swarm_parent).max()
    for plan in (shallow, mst):
        primary = np.flatnonzero(plan.anchor >= 0)
        assert len(primary) == plan.swarm_count - 1
        gap = np.linalg.norm(plan.positions[primary] - plan.positions[plan.anchor[primary]], axis=1)
        assert gap.max() <= plan.sensor.tmax_m
    paper = plan_from_input(PlanRequest(**request, connect_swarms=False)).plan
    assert "swarm_tree" not in paper.options  # plain k-means cells: the paper's centre MST
    out = tmp_path / "mst.plan"
    assert main(["plan", "builtin:sphere", "--size", "2", "--seed", "2", "--group", "20", "--swarm-tree", "mst",
                 "-o", str(out)]) == 0
    assert np.array_equal(load_plan(out).swarm_parent, mst.swarm_parent)
    with pytest.raises(UserError, match="--swarm-tree must be one of shallow, mst, got 'deep'"):
        check_request(PlanRequest("builtin:grid", swarm_tree="deep"))
