"""A dead agent process mid-show: the hub names its FLSs as failed within 3 s, records it, and the rest goes on.

Hub (recording) and three agent processes on loopback; the middle one is killed with SIGKILL (no goodbye: its TCP
link breaks, so Zenoh drops its liveliness tokens). Claims: the hub's progress says `failed: 9 FLS(s)` within 3 s of
the kill and its summary names them; `hub metrics --json` on the recording counts exactly those 9 as failed; every
surviving FLS still publishes after the kill; the hub and the surviving agents end with exit 0.
"""

from __future__ import annotations

import json
import subprocess
import time

from net_helpers import HUB, REPO, finish, kill_middle_agent_mid_show, read_report, reaped

from agent.id_ranges import parse_ids
from agent.protocol import decode
from swarical.mcap_log import read_messages

SHOW = "faults"
RANGES = ("0-7", "8-16", "17-24")
VICTIM = RANGES[1]
DETECT_WITHIN_S = 3.0


def _wait_for(path, text: str, timeout_s: float) -> float:
    """Seconds until `text` appears in `path` (fails the test after `timeout_s`)."""
    t0 = time.monotonic()
    while text not in path.read_text():
        assert time.monotonic() - t0 < timeout_s, f"{text!r} not in {path.name} within {timeout_s:g} s"
        time.sleep(0.05)
    return time.monotonic() - t0


def test_killed_agent_process_is_reported_failed_and_survivors_go_on(tmp_path, port, grid25):
    record = tmp_path / "run.mcap"
    hub_log = tmp_path / "hub.log"
    victim_fids = set(parse_ids(VICTIM))
    with reaped() as procs:
        hub, agents, kill_ns = kill_middle_agent_mid_show(procs, tmp_path, port, grid25, SHOW, RANGES, 16, record)
        took = _wait_for(hub_log, f"failed: {len(victim_fids)} FLS(s) left during the show: {VICTIM}", 10)
        assert took <= DETECT_WITHIN_S, f"the hub named the failed FLSs after {took:.1f} s"
        print(f"failure named {took:.2f} s after the kill")
        assert finish(hub, 60) == 0
        assert [finish(a, 20) for i, a in enumerate(agents) if i != 1] == [0, 0]
    text = hub_log.read_text()
    assert f"25 FLS(s) joined, {len(victim_fids)} failed ({VICTIM}); stopped" in text, text[-2000:]
    assert f"failed {len(victim_fids)}, states:" in text
    metrics = json.loads(subprocess.run([*HUB, "metrics", str(record), "--json"], cwd=REPO, capture_output=True,
                                        text=True, check=True, timeout=60).stdout)
    assert metrics["failed"] == len(victim_fids) and set(metrics["failed_fids"]) == victim_fids
    late = {decode(m.payload).src for m in read_messages(record)
            if ("/pose/" in m.key or "/status/" in m.key or "/world/" in m.key) and m.publish_ns > kill_ns + 1e9}
    survivors = set(range(25)) - victim_fids
    assert survivors <= late, f"silent after the kill: {sorted(survivors - late)}"
    assert not late & victim_fids
    for ids in (RANGES[0], RANGES[2]):
        assert read_report(tmp_path / f"{ids}.json")["ended"] == "stopped by the hub"
