"""An agent process killed mid-show and restarted with the same ids: its FLSs re-join and re-localize.

Hub (recording) and three agent processes on loopback, the 25-FLS grid; 2 s after the launch the middle process
(FLSs 8-16) is killed with SIGKILL, the hub names its FLSs failed, and 2 s later a new process with the same ids
starts. Claims: the hub says they are back, the new process is deployed into the running show and its FLSs fly and
localize again (they publish poses after the restart), `hub metrics --json` ends with no FLS failed and the shape
lit again (final HD as a whole show's), and every process ends with exit 0.
"""

from __future__ import annotations

import json
import subprocess
import time

from net_helpers import HUB, REPO, finish, kill_middle_agent_mid_show, read_report, reaped, spawn_agents, wait_for_text

from agent.id_ranges import parse_ids
from agent.protocol import decode
from swarical.mcap_log import read_messages

SHOW = "restart"
RANGES = ("0-7", "8-16", "17-24")
VICTIM = RANGES[1]
FINAL_HD_MM = 1.0  # a whole grid localizes to well under 1 mm in these shows (tests/net/test_failures.py's survivors)


def test_restarted_agent_process_rejoins_and_its_flss_relocalize(tmp_path, port, grid25):
    record = tmp_path / "run.mcap"
    hub_log = tmp_path / "hub.log"
    victim_fids = set(parse_ids(VICTIM))
    with reaped() as procs:
        hub, agents, _ = kill_middle_agent_mid_show(procs, tmp_path, port, grid25, SHOW, RANGES, 24, record)
        wait_for_text(hub_log, f"failed: {len(victim_fids)} FLS(s)", 10)
        time.sleep(2.0)
        restart_ns = time.time_ns()
        (again,) = spawn_agents(tmp_path, port, SHOW, (VICTIM,))
        procs.append(again)
        assert finish(hub, 90) == 0
        assert [finish(a, 20) for i, a in enumerate(agents) if i != 1] == [0, 0]
        assert finish(again, 20) == 0
    text = hub_log.read_text()
    assert f"back: {len(victim_fids)} failed FLS(s) re-joined: {VICTIM}" in text, text[-3000:]
    metrics = json.loads(subprocess.run([*HUB, "metrics", str(record), "--json"], cwd=REPO, capture_output=True,
                                        text=True, check=True, timeout=60).stdout)
    posed = {decode(m.payload).src for m in read_messages(record)
             if "/pose/" in m.key and m.publish_ns > restart_ns}
    assert victim_fids <= posed, f"silent after the restart: {sorted(victim_fids - posed)}"
    assert metrics["failed"] == 0, (metrics["failed_fids"], text[-3000:])
    print(f"final HD {metrics['final']['hd_mm']:.3f} mm")
    assert metrics["final"]["hd_mm"] <= FINAL_HD_MM, (metrics["final"], text[-3000:])
    assert read_report(tmp_path / f"{VICTIM}.json")["ended"] == "stopped by the hub"
