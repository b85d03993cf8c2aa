"""A hub restart does not stop the show: agents keep running, re-register with the new hub, and stop on its command."""

from __future__ import annotations

import signal
import time

from net_helpers import HUB, endpoint, finish, read_report, reaped, spawn, spawn_agents, wait_for_text

from agent.protocol import decode
from swarical.mcap_log import read_messages

SHOW = "restart"
RANGES = ("0-11", "12-24")


def test_agents_outlive_a_hub_restart_and_obey_the_new_hub(tmp_path, port, grid25):
    serve = [*HUB, "serve", str(grid25), "--show", SHOW, "--listen", endpoint(port), "--join-timeout", "20"]
    with reaped() as procs:
        first = spawn([*serve, "--duration", "120"], tmp_path / "hub1.log")
        procs.append(first)
        agents = spawn_agents(tmp_path, port, SHOW, RANGES)
        procs += agents
        wait_for_text(tmp_path / "hub1.log", "launched 25", 30)
        first.send_signal(signal.SIGTERM)
        assert finish(first, 15) == 0
        time.sleep(2.0)
        assert all(a.poll() is None for a in agents), "an agent stopped with its hub"
        second = spawn([*serve, "--duration", "8", "--record", str(tmp_path / "after.mcap")], tmp_path / "hub2.log")
        procs.append(second)
        assert finish(second, 60) == 0
        assert [finish(a, 20) for a in agents] == [0, 0]
    assert "ended by signal (agents left running)" in (tmp_path / "hub1.log").read_text()
    second_text = (tmp_path / "hub2.log").read_text()
    assert "25 FLS(s) joined; stopped" in second_text and "join timeout" not in second_text
    senders = {decode(m.payload).src for m in read_messages(tmp_path / "after.mcap") if "/status/" in m.key
               or "/world/" in m.key or "/pose/" in m.key}
    assert senders == set(range(25)), "every FLS kept talking under the new hub (8 s > the core's 5 s heartbeat)"
    for ids in RANGES:
        assert read_report(tmp_path / f"{ids}.json")["ended"] == "stopped by the hub"
