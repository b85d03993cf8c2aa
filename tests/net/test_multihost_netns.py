"""Three hosts for real, without Docker: network namespaces joined by veth pairs (the hub in one, two agent hosts).

Addresses live only on the veths between the namespaces this test creates (10.213.1.0/24 and 10.213.2.0/24, no
routes out, nothing on the host's interfaces). Host A runs its FLSs in a router-mode agent (a router per machine),
host B a plain client. Cutting host A's link for longer than the lease makes the hub see A's FLSs leave; after the
repair they re-register and their messages flow again, and the show ends normally for everybody.
"""

from __future__ import annotations

import re
import time

import pytest
from net_helpers import AGENT, HUB, HUB_LISTEN, finish, ip, read_report, reaped, spawn, three_hosts, wait_for_text

from agent import keys
from agent.protocol import decode
from swarical.mcap_log import read_messages

pytestmark = pytest.mark.netns
SHOW = "multihost"
HOST_A_IDS, HOST_B_IDS = range(0, 13), range(13, 25)


def test_show_spans_three_namespaces_and_agents_resume_after_a_cut_link(tmp_path, lease_flags, grid25):
    zenoh_config = lease_flags
    record = tmp_path / "multihost.mcap"
    with three_hosts() as ns, reaped() as procs:
        hub = spawn([*HUB, "serve", str(grid25), "--show", SHOW, *HUB_LISTEN, "--duration", "24", "--join-timeout",
                     "30", "--record", str(record), *zenoh_config], tmp_path / "hub.log", netns=ns["hub"])
        host_a = spawn([*AGENT, "--ids", "0-12", "--show", SHOW, "--mode", "router", "--listen", "tcp/127.0.0.1:7447",
                        "--connect", "tcp/10.213.1.1:7447", "--wait", "20", "--report", str(tmp_path / "a.json"),
                        *zenoh_config], tmp_path / "a.log", netns=ns["a"])
        host_b = spawn([*AGENT, "--ids", "13-24", "--show", SHOW, "--connect", "tcp/10.213.2.1:7447", "--wait", "20",
                        "--report", str(tmp_path / "b.json"), *zenoh_config], tmp_path / "b.log", netns=ns["b"])
        procs += [hub, host_a, host_b]
        wait_for_text(tmp_path / "hub.log", "launched 25", 30)
        time.sleep(3.0)
        cut_ns = time.time_ns()
        ip("-n", ns["a"], "link", "set", ns["a_link"], "down")
        time.sleep(6.0)  # longer than the 2 s lease (the hub sees host A's FLSs leave) and the core's 5 s heartbeat
        restore_ns = time.time_ns()
        ip("-n", ns["a"], "link", "set", ns["a_link"], "up")
        assert [finish(p, 60) for p in (hub, host_a, host_b)] == [0, 0, 0]
    hub_text = (tmp_path / "hub.log").read_text()
    assert re.search(r"25 FLS\(s\) joined, 13 re-join\(s\); stopped", hub_text), hub_text[-2000:]
    for report in (read_report(tmp_path / "a.json"), read_report(tmp_path / "b.json")):
        assert report["ended"] == "stopped by the hub"

    def sender(m):
        return decode(m.payload).src

    leaves, rejoins, b_leaves, a_during, b_during, a_after = set(), set(), set(), 0, 0, 0
    for m in read_messages(record):
        if "/alive/" in m.key:
            fid = int(m.key.rsplit("/", 1)[1])
            if m.payload == b"delete" and cut_ns < m.log_ns < restore_ns:
                (leaves if fid in HOST_A_IDS else b_leaves).add(fid)
            if fid in HOST_A_IDS and m.payload == b"put" and m.log_ns > restore_ns:
                rejoins.add(fid)
            continue
        if m.key.startswith(keys.control(SHOW, "")):
            continue
        src = sender(m)
        if cut_ns < m.log_ns < restore_ns:  # a converged FLS still sends its pose every 5 s (the heartbeat)
            a_during += src in HOST_A_IDS and m.log_ns > cut_ns + 0.5e9
            b_during += src in HOST_B_IDS
        elif m.log_ns > restore_ns + 3e9:
            a_after += src in HOST_A_IDS
    assert leaves == set(HOST_A_IDS) and rejoins == set(HOST_A_IDS) and not b_leaves
    assert a_during == 0, "nothing of host A can arrive while its link is down"
    assert b_during > 0, "host B kept talking during host A's outage"
    assert a_after > 0, "host A's FLSs resumed after the repair"
