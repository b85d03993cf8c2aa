"""The compiled loops of the hot path (numba) give numpy's own bits, and the agents' warm-up loads every one of them
with the argument types a show gives them (so a show compiles or loads nothing in its first seconds)."""

import numpy as np

from agent.compiled import frame_rows, known_parts, nearest_first, path_correction, tree_correction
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


def _frame_rows_by_the_definition(targets, vectors, index, parent, find, astray, more_mates, more_found):
    """`FlsCore._sort_frame`'s loop as it was in Python before `frame_rows` (session 16)."""
    slots, rows, passed, parent_state, parent_row = [], [], [], -1, -1
    for i, target in enumerate(targets):
        unseen = bool(np.isnan(vectors[i, 0]))
        if target == find:
            if not unseen:
                passed.append(i)
            continue
        k = index[target]
        if target == parent:
            parent_state = 0 if unseen else 1
            parent_row = parent_row if unseen else i
        elif unseen:
            continue
        elif astray[k]:
            passed.append(i)
        else:
            slots.append(k)
            rows.append(i)
    mates = np.concatenate([np.array(slots, dtype=np.int64), more_mates])
    found = np.concatenate([vectors[rows].reshape(-1, 3), more_found])
    order = np.argsort(np.einsum("ij,ij->i", found, found), kind="stable")
    return parent_state, parent_row, passed, mates[order], found[order]


def test_a_frame_is_sorted_into_its_uses_as_the_python_loop_sorted_it():
    """Parent (seen, unseen, twice, absent), my primary's anchor, astray and unseen mates, others' sightings of me,
    ties in length, members in no order of fid; and a target of another swarm is named."""
    rng = np.random.default_rng(5)
    for _ in range(600):
        n = int(rng.integers(2, 50))
        members = tuple(int(f) for f in rng.choice(5000, size=n, replace=False))
        tree = SwarmTree(members, (-1, *(members[int(rng.integers(0, j))] for j in range(1, n))),
                         np.zeros((n, 3)))
        me = int(rng.integers(1, n))
        find = int(rng.choice([-1, 6000]))
        targets = [int(f) for f in rng.choice(members, size=int(rng.integers(0, 2 * n)))]  # (repeats, me too)
        if find >= 0 and rng.random() < 0.7:
            targets.insert(int(rng.integers(0, len(targets) + 1)), find)
        vectors = rng.normal(size=(len(targets), 3)) * 0.1
        vectors[rng.random(len(targets)) < 0.2] = np.nan
        if len(targets) > 1:
            vectors[-1] = -vectors[0]  # a tie in length
        astray = rng.random(n) < 0.2
        extra = min(int(rng.integers(0, 4)), n)
        more = (rng.permutation(n)[:extra].astype(np.int64), rng.normal(size=(extra, 3)) * 0.1)
        parent = members[tree.parent[me]]
        expect = _frame_rows_by_the_definition(targets, vectors, tree.index, parent, find, astray, *more)
        got = frame_rows(np.array(targets, dtype=np.int64), vectors, tree.sorted_fids, tree.fid_slots, parent, find,
                         astray, *more)
        assert got[:3] == (expect[0], expect[1], -1)
        assert got[3].tolist() == expect[2]
        assert got[4].tolist() == expect[3].tolist()
        assert got[5].tobytes() == expect[4].tobytes()
    stranger = frame_rows(np.array([members[0], 7000]), np.zeros((2, 3)), tree.sorted_fids, tree.fid_slots, -1, -1,
                          astray, *more)
    assert stranger[2] == 1


def test_the_warm_up_leaves_a_show_nothing_to_compile_or_load():
    warm_up()
    loops = (_screen, _take, known_parts, path_correction, dead_reckon_row, nearest_first, frame_rows,
             tree_correction)
    before = [len(f.signatures) for f in loops]
    plan = plan_from_input(PlanRequest(input="builtin:chess")).plan
    for sensor in ("none", "model"):
        Simulation(plan, CoreConfig.for_sensor(sensor), WorldConfig(sensor=sensor),
                   SimConfig(duration_s=3.0, loss=0.2, latency_s=0.01), None).run()
    assert [len(f.signatures) for f in loops] == before
