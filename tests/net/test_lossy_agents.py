"""Networked agents under injected loss (`agent --loss P`, issue 11) converge, and their cores turn on rule "heard loss"
by themselves.

Hub (recording) and three agent processes on loopback, the 121-FLS grid placed by swarms, 20 s, every pose, FOLLOW
and notify lost for each hosted receiver with probability 0.3 (seeded). Claims: every process drops some of what it
would have delivered and says so in its report; most of its FLSs end saying they hear loss (`hearing_loss`);
copies of poses were sent (`resent` > 0 in the recording); the show converges (final HD under 1 mm, against 0.15-0.36
mm without loss in the other tests of this grid). Measured: all 121 FLSs hearing loss, 3,820 copies, 0.29 mm.
"""

from __future__ import annotations

import json
import subprocess

from net_helpers import AGENT, HUB, REPO, endpoint, finish, read_report, reaped, spawn

from agent.protocol import decode
from agent.receive_loss import DROPPED
from swarical.mcap_log import read_messages

SHOW = "lossyagents"
SWARMS = ("0", "1", "2")
LOSS = 0.3


def test_agents_under_injected_loss_hear_it_and_converge(tmp_path, port, grid121):
    record = tmp_path / "run.mcap"
    with reaped() as procs:
        hub = spawn([*HUB, "serve", str(grid121), "--show", SHOW, "--listen", endpoint(port), "--duration", "20",
                     "--join-timeout", "30", "--progress", "0.5", "--record", str(record)], tmp_path / "hub.log")
        procs.append(hub)
        agents = [spawn([*AGENT, "--swarms", s, "--show", SHOW, "--connect", endpoint(port), "--loss", str(LOSS),
                         "--report", str(tmp_path / f"{s}.json")], tmp_path / f"{s}.log") for s in SWARMS]
        procs += agents
        assert finish(hub, 90) == 0
        assert [finish(a, 20) for a in agents] == [0, 0, 0]
    reports = [read_report(tmp_path / f"{s}.json") for s in SWARMS]
    for report in reports:
        assert report["loss"]["probability"] == LOSS and report["dropped_by_reason"].get(DROPPED, 0) > 0
        assert report["hearing_loss"] > report["fids"] / 2, report
    copies = sum(1 for m in read_messages(record) if "/pose/" in m.key and decode(m.payload).resent > 0)
    metrics = json.loads(subprocess.run([*HUB, "metrics", str(record), "--json"], cwd=REPO, capture_output=True,
                                        text=True, check=True, timeout=60).stdout)
    print("final", metrics["final"], "copies", copies, "hearing loss", [r["hearing_loss"] for r in reports])
    assert copies > 0
    assert metrics["final"]["hd_mm"] < 1.0, metrics["final"]
