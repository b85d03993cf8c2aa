"""A hub restart and a 10 s link cut in the middle of localization, and the show still ends converged (issue 11).

Three network namespaces (net_helpers.three_hosts: the hub's, host A's, host B's; nothing leaves them). The 121-FLS
grid: host A (a router-mode agent) flies swarm 0, host B swarms 1-2; a recorder (`hub record`) in the hub's namespace
records the whole show. One second after the hub deploys, while the FLSs are still deploying and localizing, host A's
link goes down for 10 s (one second after the hub's progress said every FLS launched was too late in session 7: the grid
had sometimes converged by then, HD 0.31 mm at the cut); 3 s into the cut the hub is stopped (SIGTERM: agents keep
flying) and a new hub started, which waits for every FLS to join again. Claims: at the cut the lit shape was far from
converged (HD over 5 mm; measured 319-336 mm in three runs); at the end it is converged (final HD within 1 mm; measured
0.27-0.38 mm, converged 13.0-13.25 s into the recording) and stays so (a convergence time exists); every process ends
with exit 0. Takes about 40 s.
"""

from __future__ import annotations

import json
import signal
import subprocess
import time

import numpy as np
import pytest
from net_helpers import HUB, HUB_LISTEN, REPO, finish, ip, reaped, spawn, spawn_swarm_hosts, three_hosts, wait_for_text

from swarical.mcap_log import read_messages

pytestmark = pytest.mark.netns
SHOW = "midcut"
CUT_AFTER_S, CUT_S, RESTART_AFTER_S = 1.0, 10.0, 3.0
CONVERGED_MM = 1.0


@pytest.mark.slow
def test_hub_restart_and_a_cut_link_mid_localization_end_converged(tmp_path, lease_flags, grid121):
    zenoh_config = lease_flags
    record = tmp_path / "run.mcap"

    def hub(name: str, duration_s: float) -> subprocess.Popen:
        return spawn([*HUB, "serve", str(grid121), "--show", SHOW, *HUB_LISTEN, "--duration", f"{duration_s:g}",
                      "--join-timeout", "40", *zenoh_config], tmp_path / f"{name}.log", netns=ns["hub"])

    with three_hosts() as ns, reaped() as procs:
        first = hub("hub1", 120)
        procs.append(first)
        recorder = spawn([*HUB, "record", "-o", str(record), "--show", SHOW, "--connect", "tcp/10.213.1.1:7447",
                          "--wait", "20", "--duration", "90", *zenoh_config], tmp_path / "record.log",
                         netns=ns["hub"])
        host_a, host_b = spawn_swarm_hosts(tmp_path, ns, SHOW, "0", "1-2", zenoh_config)
        procs += [recorder, host_a, host_b]
        wait_for_text(tmp_path / "hub1.log", "deployed: 121 FLS(s)", 40)
        time.sleep(CUT_AFTER_S)
        cut_ns = time.time_ns()
        ip("-n", ns["a"], "link", "set", ns["a_link"], "down")
        time.sleep(RESTART_AFTER_S)
        first.send_signal(signal.SIGTERM)
        assert finish(first, 15) == 0
        second = hub("hub2", 20)
        procs.append(second)
        time.sleep(max(0.0, cut_ns / 1e9 + CUT_S - time.time()))
        ip("-n", ns["a"], "link", "set", ns["a_link"], "up")
        assert [finish(p, 90) for p in (second, host_a, host_b, recorder)] == [0, 0, 0, 0]
    second_text = (tmp_path / "hub2.log").read_text()
    assert "121 FLS(s) joined" in second_text and "join timeout" not in second_text, second_text[-2000:]
    metrics = json.loads(subprocess.run([*HUB, "metrics", str(record), "--json"], cwd=REPO, capture_output=True,
                                        text=True, check=True, timeout=60).stdout)
    first_world_ns = min(m.publish_ns for m in read_messages(record) if "/world/" in m.key)
    t = np.array(metrics["series"]["t_s"])
    hd = np.array([np.nan if h is None else h for h in metrics["series"]["hd_mm"]])
    at_cut = hd[np.searchsorted(t, (cut_ns - first_world_ns) / 1e9) - 1]
    print(f"HD at the cut {at_cut:.2f} mm, final {metrics['final']['hd_mm']:.3f} mm, "
          f"convergence {metrics['convergence_s']} s")
    assert at_cut > 5.0, "the cut came after the shape had converged"
    assert metrics["final"]["hd_mm"] <= CONVERGED_MM and metrics["convergence_s"] is not None, metrics["final"]
