"""Fixtures of the simulator tests."""

import pytest
from sim_helpers import two_swarm_plan

from planner.plan_file import save_plan


@pytest.fixture(scope="session")
def tiny_plan_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("plans") / "two_chains.npz"
    save_plan(two_swarm_plan(8), path)
    return path
