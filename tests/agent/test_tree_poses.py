"""Tree-path sums: the vectorised parts/positions give exactly the paper's per-path sums (an oracle test)."""

import numpy as np

from agent.tree_poses import NO_MATES, SwarmTree, TreeLayouts, neighbour_correction, tree_path_correction


def _random_tree(n, rng):
    parents = [-1] + [int(rng.integers(0, k)) for k in range(1, n)]
    return TreeLayouts(SwarmTree(tuple(range(100, 100 + n)), tuple(p + 100 if p >= 0 else -1 for p in parents),
                                 rng.normal(size=(n, 3)) * 0.1))


def _path_sum(tree, rel, i, j):
    """The paper's rule written out: walk from i up to the common ancestor and down to j, summing edge vectors."""
    up_i, up_j = [i], [j]
    while tree.parent[up_i[-1]] >= 0:
        up_i.append(int(tree.parent[up_i[-1]]))
    while tree.parent[up_j[-1]] >= 0:
        up_j.append(int(tree.parent[up_j[-1]]))
    common = next(a for a in up_i if a in up_j)
    total = np.zeros(3)
    for a in up_i[:up_i.index(common)]:
        total += rel[a]  # a → parent(a)
    for b in up_j[:up_j.index(common)]:
        total -= rel[b]
    return total


def test_tree_path_correction_equals_the_mean_of_per_path_corrections():
    rng = np.random.default_rng(5)
    for _ in range(20):
        layouts = _random_tree(int(rng.integers(2, 30)), rng)
        tree = layouts.tree
        x = tree.targets + rng.normal(size=tree.targets.shape) * 0.03
        par = np.maximum(tree.parent, 0)
        rel = x[par] - x
        known = tree.parent >= 0
        for i in range(tree.size):
            v, own, related, with_root = tree_path_correction(layouts, i, rel, known, NO_MATES)
            expect = np.mean([_path_sum(tree, rel, i, j) - (tree.targets[j] - tree.targets[i])
                              for j in range(tree.size)], axis=0)
            np.testing.assert_allclose(v, expect, atol=1e-12)
            assert own == related == tree.size and with_root


def test_an_fls_cut_off_from_its_parent_relates_itself_through_a_measured_mate():
    rng = np.random.default_rng(8)
    layouts = _random_tree(12, rng)
    tree = layouts.tree
    x = tree.targets + rng.normal(size=tree.targets.shape) * 0.03
    rel = x[np.maximum(tree.parent, 0)] - x
    known = tree.parent >= 0
    i = int(np.flatnonzero(tree.parent >= 0)[-1])
    known[i] = False  # i cannot see its parent
    parts, _p = layouts.parts(rel, known)
    outside = [k for k in range(tree.size) if parts[k] != parts[i]]
    alone = tree_path_correction(layouts, i, rel, known, NO_MATES)
    v, own, related, with_root = tree_path_correction(layouts, i, rel, known,
                                                       (np.array([outside[0]]), np.array([x[outside[0]] - x[i]])))
    e = x - tree.targets
    np.testing.assert_allclose(v, e.mean(axis=0) - e[i], atol=1e-12)  # the whole swarm is reached again
    assert own < tree.size and related == tree.size and with_root
    assert not alone[3]  # on its own it does not reach the primary (the root): it is astray


def test_reference_rule_averages_visible_mates_plus_a_zero_for_itself():
    tree = SwarmTree((0, 1, 2), (-1, 0, 1), np.array([[0, 0, 0], [0.07, 0, 0], [0.14, 0, 0]], dtype=float))
    measured = np.array([[0.08, 0, 0], [np.nan, np.nan, np.nan]])
    v = neighbour_correction(tree, 0, np.array([1, 2]), measured)
    np.testing.assert_allclose(v, [0.005, 0, 0])
    assert neighbour_correction(tree, 0, np.array([2]), measured[1:]) is None
