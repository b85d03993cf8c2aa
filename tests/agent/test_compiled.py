"""The compiled loops of the hot path (numba) give numpy's own bits, and the agents' warm-up loads every one of them
with the argument types a show gives them (so a show compiles or loads nothing in its first seconds)."""

import numpy as np

from agent.compiled import part_positions, path_correction
from agent.config import CoreConfig, WorldConfig
from agent.core.pose_delivery import _screen, _take, warm_up
from agent.core.swarm_view import dead_reckon_row
from agent.tree_poses import SwarmTree, TreeLayouts
from orchestrator.simulate import SimConfig, Simulation
from planner.pipeline import PlanRequest, plan_from_input


def test_the_compiled_part_positions_are_the_bits_of_numpys_einsum():
    rng = np.random.default_rng(11)
    for _ in range(200):
        n = int(rng.integers(2, 60))
        parents = [-1] + [int(rng.integers(0, j)) for j in range(1, n)]
        layouts = TreeLayouts(SwarmTree(tuple(range(n)), tuple(parents), rng.normal(size=(n, 3))))
        known = rng.random(n) < 0.8
        rel = rng.normal(size=(n, 3)) * 0.05
        rel[~known] = np.nan  # unknown edges are never read
        _part, inside = layouts._layout(known)
        expect = -np.einsum("ij,jk->ik", inside.astype(float), np.where(known[:, None], rel, 0.0))
        assert part_positions(inside, rel).tobytes() == expect.tobytes()


def test_the_warm_up_leaves_a_show_nothing_to_compile_or_load():
    warm_up()
    loops = (_screen, _take, part_positions, path_correction, dead_reckon_row)
    before = [len(f.signatures) for f in loops]
    plan = plan_from_input(PlanRequest(input="builtin:chess")).plan
    for sensor in ("none", "model"):
        Simulation(plan, CoreConfig.for_sensor(sensor), WorldConfig(sensor=sensor),
                   SimConfig(duration_s=3.0, loss=0.2, latency_s=0.01), None).run()
    assert [len(f.signatures) for f in loops] == before
