"""Emulated agent processes in the simulator (`--hosts N --placement swarms|ids`): where each FLS runs, and that a
message crosses the latency only between processes."""

import json

import numpy as np
from sim_helpers import two_swarm_plan

from agent.config import CoreConfig, WorldConfig
from orchestrator.cli import main
from orchestrator.metrics import hausdorff_chamfer
from orchestrator.simulate import SimConfig, Simulation, host_of
from swarical.mcap_log import read_manifest


def test_swarm_placement_keeps_every_swarm_on_one_process_and_id_placement_splits_ranges():
    plan = two_swarm_plan(8)
    assert host_of(plan, 1, "swarms") is None
    by_swarm = np.array(host_of(plan, 2, "swarms"))
    assert sorted(set(by_swarm)) == [0, 1]
    for sid in range(plan.swarm_count):
        assert len(set(by_swarm[plan.members(sid)])) == 1
    by_id = host_of(plan, 4, "ids")
    assert by_id == sorted(by_id) and sorted(set(by_id)) == [0, 1, 2, 3]
    assert max(np.bincount(by_id)) - min(np.bincount(by_id)) <= 1
    assert any(len(set(np.array(by_id)[plan.members(sid)])) > 1 for sid in range(plan.swarm_count))


def _run(hosts: int, latency_s: float) -> Simulation:
    sim = Simulation(two_swarm_plan(8), CoreConfig(), WorldConfig(),
                     SimConfig(duration_s=12.0, seed=2, latency_s=latency_s, hosts=hosts), None)
    sim.run()
    return sim


def test_inside_a_process_a_message_arrives_at_once_and_whole_swarms_shrug_off_the_latency_between():
    # One process: every message waits for the latency; two processes placed by swarm: only the few inter-swarm
    # messages do, so the run differs from the one-process run with the same latency...
    one, two = _run(1, 0.2), _run(2, 0.2)
    assert not np.array_equal(one.positions, two.positions)
    # ...and an intra-swarm message never waits: a longer latency between the processes changes the run but not
    # its outcome, the shape converges either way.
    slow = _run(2, 0.5)
    for sim in (two, slow):
        assert hausdorff_chamfer(sim.positions, sim.plan.positions)[0] < 1e-3


def test_the_cli_records_the_placement_in_the_manifest(tmp_path):
    from planner.plan_file import save_plan

    plan_path, log = tmp_path / "p.npz", tmp_path / "run.mcap"
    save_plan(two_swarm_plan(6), plan_path)
    assert main(["simulate", str(plan_path), "-o", str(log), "--quiet", "--duration", "3", "--hosts", "3",
                 "--placement", "ids", "--latency", "0.05"]) == 0
    sim_config = json.loads(read_manifest(log)["sim_config"])
    assert (sim_config["hosts"], sim_config["placement"], sim_config["latency_s"]) == (3, "ids", 0.05)
