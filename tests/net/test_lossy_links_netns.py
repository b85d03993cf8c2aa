"""A show over lossy links between network namespaces still converges (issue 11).

The issue asks for `tc netem` loss and delay on the veths; this kernel has no netem qdisc (`tc qdisc add ... netem`
answers "Specified qdisc kind is unknown"), so the loss is made by nftables in the hub's namespace instead: every
packet in or out of the hub's two veths is dropped with probability `LOSS_PCT` % (`numgen random`), no delay beyond
what TCP's retransmissions of the lost segments add (Zenoh runs over TCP here, so a lost packet is a late message).
The 121-FLS grid: host A (a router-mode agent) flies swarm 0, host B swarms 1-2, the hub records. Claims: the rule
dropped packets; the show converges (a convergence time exists) to a final HD within `BOUND_MM` (measured: 340
packets dropped, 0.29 mm, converged 3.5 s into the recording; the same test with `LOSS_PCT` 0: 0.15 mm, 3.75 s; one
run each, under load); every process ends with exit 0. Takes about 30 s.
"""

from __future__ import annotations

import json
import re
import subprocess

import pytest
from net_helpers import HUB, HUB_LISTEN, REPO, finish, reaped, spawn, spawn_swarm_hosts, three_hosts

pytestmark = pytest.mark.netns
SHOW = "lossy"
LOSS_PCT = 10
BOUND_MM = 1.0


def _drop(netns: str, percent: int) -> None:
    """Drop `percent` % of the packets through the hub's veths (names start `swh`), both ways."""
    rules = f"""table inet swloss {{
      chain out {{ type filter hook output priority 0; policy accept;
                  oifname "swh*" numgen random mod 100 < {percent} counter drop; }}
      chain in {{ type filter hook input priority 0; policy accept;
                 iifname "swh*" numgen random mod 100 < {percent} counter drop; }}
    }}"""
    subprocess.run(["ip", "netns", "exec", netns, "nft", "-f", "-"], input=rules, text=True, check=True,
                   capture_output=True, timeout=10)


def _dropped(netns: str) -> int:
    out = subprocess.run(["ip", "netns", "exec", netns, "nft", "list", "table", "inet", "swloss"], text=True,
                         check=True, capture_output=True, timeout=10).stdout
    return sum(int(n) for n in re.findall(r"counter packets (\d+)", out))


@pytest.mark.slow
def test_a_show_over_lossy_links_converges(tmp_path, lease_flags, grid121):
    zenoh_config = lease_flags
    record = tmp_path / "run.mcap"
    with three_hosts() as ns, reaped() as procs:
        _drop(ns["hub"], LOSS_PCT)
        hub = spawn([*HUB, "serve", str(grid121), "--show", SHOW, *HUB_LISTEN, "--duration", "25", "--join-timeout",
                     "40", "--record", str(record), *zenoh_config], tmp_path / "hub.log", netns=ns["hub"])
        procs += [hub, *spawn_swarm_hosts(tmp_path, ns, SHOW, "0", "1-2", zenoh_config)]
        assert [finish(p, 90) for p in procs] == [0, 0, 0]
        dropped = _dropped(ns["hub"])
    metrics = json.loads(subprocess.run([*HUB, "metrics", str(record), "--json"], cwd=REPO, capture_output=True,
                                        text=True, check=True, timeout=60).stdout)
    print(f"dropped {dropped} packets; final {metrics['final']}, convergence {metrics['convergence_s']} s")
    assert dropped > 100, "the links lost nothing"
    assert metrics["final"]["hd_mm"] <= BOUND_MM and metrics["convergence_s"] is not None, metrics["final"]
