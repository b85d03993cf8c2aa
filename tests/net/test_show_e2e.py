"""The whole show over real Zenoh on loopback: hub (recording), a second recorder and 3 agent processes, 121 FLSs.

Claims: every message the agents say they sent is in both recordings; the Hausdorff distance 30 s after deploy is
within 20 % of the simulator's on the same plan, technique and sensor (the reference's 1.1354 % bias, whose fixed point
is a shrunk shape: a HD of a few mm that means something, where an exact sensor converges to a noise floor of 0.1 mm)
averaged over the seed family 0-2 (the hub sets sensor and seed 0 for the show; the agents draw dead reckoning from
seed 0's per-FLS streams; timing, and so everything after the first moves, differs from any simulation).
"""

from __future__ import annotations

from collections import Counter

import numpy as np
from net_helpers import HUB, endpoint, finish, read_report, reaped, spawn, spawn_agents, wait_for_text

from agent.config import CoreConfig, WorldConfig
from agent.id_ranges import parse_ids
from agent.protocol import decode
from orchestrator.metrics import compute_metrics
from orchestrator.simulate import SimConfig, Simulation
from planner.plan_file import load_plan, plan_from_bytes
from swarical.mcap_log import McapLog, read_manifest, read_messages, read_plan_bytes

SHOW = "e2e"
RANGES = ("0-40", "41-80", "81-120")
AT_S = 30.0
SEEDS = (0, 1, 2)
SENSOR = "reference"


def _sent_by_sender(path) -> Counter[int]:
    return Counter(decode(m.payload).src for m in read_messages(path) if "/alive/" not in m.key)


def test_networked_show_records_every_message_and_matches_the_simulator(tmp_path, port, grid121):
    served, recorded = tmp_path / "serve.mcap", tmp_path / "record.mcap"
    with reaped() as procs:
        hub = spawn([*HUB, "serve", str(grid121), "--show", SHOW, "--listen", endpoint(port), "--duration", str(AT_S),
                     "--expect", "121", "--join-timeout", "30", "--record", str(served), "--sensor", SENSOR,
                     "--seed", str(SEEDS[0])], tmp_path / "hub.log")
        procs.append(hub)
        wait_for_text(tmp_path / "hub.log", "joined 0", 20)
        recorder = spawn([*HUB, "record", "-o", str(recorded), "--show", SHOW, "--connect", endpoint(port)],
                         tmp_path / "recorder.log")
        procs.append(recorder)
        wait_for_text(tmp_path / "recorder.log", "hub: recording", 20)
        agents = spawn_agents(tmp_path, port, SHOW, RANGES)  # the sensor and seed are the hub's
        procs += agents
        assert [finish(p, 120) for p in (hub, *agents, recorder)] == [0] * 5
    plan = load_plan(grid121)
    for log in (served, recorded):
        assert plan_from_bytes(read_plan_bytes(log), str(log)).fls_count == 121
        by_sender = _sent_by_sender(log)
        for ids in RANGES:
            report = read_report(tmp_path / f"{ids}.json")
            assert report["ended"] == "stopped by the hub" and report["dropped"] == 0
            assert sum(by_sender[f] for f in parse_ids(ids)) == report["sent"], (log.name, ids)
        assert by_sender[-1] == 2  # the hub's deploy and stop
        manifest = read_manifest(log)
        assert manifest["recorder_unwritable"] == "0" and manifest["recorder_seen"] == manifest["recorder_written"]
        assert (manifest["sensor"], manifest["seed"]) == (SENSOR, str(SEEDS[0]))  # the show's, as the hub set it
    hd_sim = []
    for seed in SEEDS:
        simulated = tmp_path / f"sim{seed}.mcap"
        with McapLog(simulated) as log:
            log.attach_plan(read_plan_bytes(served))
            Simulation(plan, CoreConfig(technique="isr"), WorldConfig(sensor=SENSOR),
                       SimConfig(duration_s=AT_S, seed=seed), log).run()
        hd_sim.append(compute_metrics(str(simulated))[0].as_json()["final"]["hd_mm"])
    # the recording ends when the show stops, AT_S after deploy; the simulations at AT_S virtual seconds
    hd_net = compute_metrics(str(served))[0].as_json()["final"]["hd_mm"]
    print(f"HD at {AT_S:g} s: network {hd_net:.2f} mm, simulator {[round(float(h), 2) for h in hd_sim]} mm")
    assert abs(hd_net - np.mean(hd_sim)) <= 0.2 * np.mean(hd_sim)
