"""The compiled loops of the hot path (numba) give numpy's own bits, and the agents' warm-up loads every one of them
with the argument types a show gives them (so a show compiles or loads nothing in its first seconds)."""

import numpy as np

from agent.compiled import known_parts, nearest_first, path_correction
from agent.config import CoreConfig, WorldConfig
from agent.core.pose_delivery import _screen, _take, warm_up
from agent.core.swarm_view import dead_reckon_row
from agent.tree_poses import SwarmTree, TreeLayouts
from orchestrator.simulate import SimConfig, Simulation
from planner.pipeline import PlanRequest, plan_from_input


def test_the_compiled_parts_are_the_bits_of_numpys_einsum_over_the_ancestor_mask():
    """The definition in numpy: j's part is rooted at its deepest ancestor (j included) whose edge is unknown, or the
    root; p[j] is minus the sum of the edges between, added in member order by einsum over the mask of those edges."""
    rng = np.random.default_rng(11)
    for trial in range(300):
        n = int(rng.integers(2, 60))
        parents = [-1] + [int(rng.integers(0, j)) for j in range(1, n)]
        if trial % 2:  # members not in the tree's order (a parent after its child), as most planned swarms are
            label = rng.permutation(n)
            relabelled = [-1] * n
            for j in range(n):
                relabelled[label[j]] = -1 if parents[j] < 0 else int(label[parents[j]])
            parents = relabelled
        tree = SwarmTree(tuple(range(n)), tuple(parents), rng.normal(size=(n, 3)))
        known = rng.random(n) < rng.choice([0.3, 0.8, 1.0])
        rel = rng.normal(size=(n, 3)) * 0.05
        rel[~known] = np.nan  # unknown edges are never read
        cut_depth = np.where(known & (tree.parent >= 0), -1, tree.depth)
        part = np.where(tree.ancestor, cut_depth[None, :], -1).argmax(axis=1)
        inside = tree.ancestor & (tree.depth[None, :] > tree.depth[part][:, None])
        expect = -np.einsum("ij,jk->ik", inside.astype(float), np.where(known[:, None], rel, 0.0))
        got_part, got_p = TreeLayouts(tree).parts(rel, known)
        assert got_part.tolist() == part.tolist()
        assert got_p.tobytes() == expect.tobytes()


def test_the_nearest_mates_come_first_in_numpys_order():
    """As `np.argsort(einsum("ij,ij->i", found, found), kind="stable")`: equal lengths (a mate seen twice, mirrored
    vectors) keep their order."""
    rng = np.random.default_rng(3)
    for _ in range(500):
        m = int(rng.integers(2, 40))
        found = rng.normal(size=(m, 3)) * rng.choice([0.01, 0.3, 2.0])
        twins = rng.random(m) < 0.2
        found[twins] = -found[0]  # the same length as row 0
        mates = rng.permutation(m).astype(np.int64)
        order = np.argsort(np.einsum("ij,ij->i", found, found), kind="stable")
        got_mates, got_found = nearest_first(mates, found)
        assert got_mates.tolist() == mates[order].tolist()
        assert got_found.tobytes() == found[order].tobytes()


def test_the_warm_up_leaves_a_show_nothing_to_compile_or_load():
    warm_up()
    loops = (_screen, _take, known_parts, path_correction, dead_reckon_row, nearest_first)
    before = [len(f.signatures) for f in loops]
    plan = plan_from_input(PlanRequest(input="builtin:chess")).plan
    for sensor in ("none", "model"):
        Simulation(plan, CoreConfig.for_sensor(sensor), WorldConfig(sensor=sensor),
                   SimConfig(duration_s=3.0, loss=0.2, latency_s=0.01), None).run()
    assert [len(f.signatures) for f in loops] == before
