"""Bytes into each agent host as a show spreads over 2, 4 and 8 hosts with the same FLSs per host (issue 8).

Each host is a network namespace of its own, joined to the hub's namespace by a veth pair (10.214.N.0/24, nothing
routed out), and runs one agent process that is the host's Zenoh router (as deploy/agent-host.sh does: it listens on
the host's loopback and links to the hub). The hub (`hub serve --record`, sensor none) is the router every host links
to. The plan is a strip of 2 swarms per host: blocks of 4 × 5 FLSs 7 cm apart, 12 cm between blocks, so k-means cuts
it into exactly those blocks (dark FLSs bridge the gaps) and every host flies about 42 FLSs; each host takes two
neighbouring blocks (`agent --swarms`, in order along the strip).

Into each host it reports, over the whole run, up to the deploy and as a rate over the middle 60 % of the show: the
veth's rx bytes (everything that crossed, including the TCP ACKs of what the host sent) and the TCP payload its link
to the hub received (`ss` bytes_received: what Zenoh sent it, i.e. samples, declarations, keep-alives, query replies);
the agent's `--report` received_bytes (sample payloads from other processes); and, from the hub's recording and the
agent's subscriptions (agent.node.subscription_keys), the payload bytes of each key kind that reached the host from
elsewhere. Near the end of each show an idle router (no FLSs, no subscriptions) links to the hub from one more
namespace for a few seconds: its TCP bytes are what any router is sent whatever it hosts. `--host-mode peer` or
`client` runs each host's agent in that Zenoh mode instead (a client has no router on the host). Run as root from the
repository root: `.venv/bin/python bench/bench_netns_traffic.py [--duration 15] [--hosts 2 4 8]
[--host-mode peer|client]`; prints one JSON object per show and a summary table. `--declarations` measures instead
what one liveliness token or subscriber declared at one router costs every router linked to it (no show).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import re
import secrets
import subprocess
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from bench_network import AGENT, HUB, REPO, spawn, wait_for

sys.path.insert(0, str(REPO))

SHOW = "netns"
BLOCK = (4, 5)  # FLSs across and along the strip in one swarm
SPACING_M, GAP_M = 0.07, 0.12  # neighbours in a block; between blocks (beyond Tmax: k-means finds the blocks)
SWARMS_PER_HOST = 2


def strip_cloud(hosts: int) -> np.ndarray:
    """2 blocks per host in a row along y, on the floor plane like builtin:grid."""
    across, along = BLOCK
    pitch = (along - 1) * SPACING_M + GAP_M
    ys = np.concatenate([b * pitch + np.arange(along) * SPACING_M for b in range(SWARMS_PER_HOST * hosts)])
    x, y = np.meshgrid(np.arange(across) * SPACING_M, ys, indexing="ij")
    return np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])


def plan_strip(work: Path, hosts: int) -> tuple[Path, list[list[int]]]:
    """The plan file and each host's swarms (neighbouring blocks along the strip)."""
    from planner.plan_file import load_plan

    cloud, path = work / f"strip{hosts}.xyz", work / f"strip{hosts}.npz"
    np.savetxt(cloud, strip_cloud(hosts))
    subprocess.run([*HUB, "plan", str(cloud), "--group", str(BLOCK[0] * BLOCK[1]), "-o", str(path)], cwd=REPO,
                   check=True, capture_output=True)
    plan = load_plan(path)
    if plan.swarm_count != SWARMS_PER_HOST * hosts:
        raise SystemExit(f"{path}: expected {SWARMS_PER_HOST * hosts} swarms (one per block), got {plan.swarm_count}")
    along = np.argsort([plan.positions[plan.members(s), 1].mean() for s in range(plan.swarm_count)])
    return path, [sorted(int(s) for s in along[SWARMS_PER_HOST * h:SWARMS_PER_HOST * (h + 1)]) for h in range(hosts)]


def _ip(*args: str) -> str:
    return subprocess.run(["ip", *args], check=True, capture_output=True, text=True, timeout=10).stdout


@contextlib.contextmanager
def namespaces(hosts: int) -> Iterator[dict]:
    """The hub's namespace and one per host, each host joined to the hub by a veth; removed whatever happens."""
    tag = secrets.token_hex(2)
    hub_ns, host_ns = f"swn{tag}h", [f"swn{tag}{n}" for n in range(hosts)]
    try:
        for name in (hub_ns, *host_ns):
            _ip("netns", "add", name)
            _ip("-n", name, "link", "set", "lo", "up")
        links = []
        for n, ns in enumerate(host_ns):
            hub_end, host_end, net = f"swn{tag}h{n}", f"swn{tag}a{n}", n + 1
            _ip("link", "add", hub_end, "netns", hub_ns, "type", "veth", "peer", "name", host_end, "netns", ns)
            _ip("-n", hub_ns, "addr", "add", f"10.214.{net}.1/24", "dev", hub_end)
            _ip("-n", ns, "addr", "add", f"10.214.{net}.2/24", "dev", host_end)
            _ip("-n", hub_ns, "link", "set", hub_end, "up")
            _ip("-n", ns, "link", "set", host_end, "up")
            links.append({"ns": ns, "dev": host_end, "hub": f"tcp/10.214.{net}.1:7447"})
        yield {"hub": hub_ns, "hosts": links}
    finally:
        for name in (hub_ns, *host_ns):
            subprocess.run(["ip", "netns", "del", name], capture_output=True, timeout=10)


def counters(link: dict) -> tuple[int, int, int]:
    """What has come into the host so far: the veth's (rx bytes, rx packets), and the TCP payload bytes its open
    links to the hub received (`ss`: Zenoh's bytes without the IP/TCP headers and the pure ACKs of what it sent)."""
    stats = json.loads(_ip("-n", link["ns"], "-j", "-s", "link", "show", "dev", link["dev"]))[0]["stats64"]["rx"]
    ss = subprocess.run(["ip", "netns", "exec", link["ns"], "ss", "-tinH", "state", "established", "( dport = :7447 )"],
                        check=True, capture_output=True, text=True, timeout=10).stdout
    return int(stats["bytes"]), int(stats["packets"]), sum(int(b) for b in re.findall(r"bytes_received:(\d+)", ss))


def crossing_payloads(record: Path, plan_path: Path, placement: list[list[int]]) -> list[dict[str, int]]:
    """Per host: payload bytes by key kind of the recorded messages its subscriptions match, sent from elsewhere."""
    import zenoh

    from agent.node import subscription_keys
    from agent.protocol import decode
    from orchestrator.assignments import assignment_for
    from planner.plan_file import load_plan
    from swarical.mcap_log import read_messages

    plan = load_plan(plan_path)
    hosts = []
    for swarms in placement:
        fids = [int(f) for s in swarms for f in plan.members(s)]
        subs = [zenoh.KeyExpr(k) for k in subscription_keys(SHOW, [assignment_for(plan, f) for f in fids])]
        hosts.append((set(fids), subs))
    out = [Counter() for _ in placement]
    prefix = f"swarical/{SHOW}/"
    for m in read_messages(record):
        if "/alive/" in m.key:
            continue  # liveliness changes: Zenoh declarations, not samples
        key = zenoh.KeyExpr(m.key)
        kind = m.key.removeprefix(prefix).split("/")[0]
        src = decode(m.payload).src
        for counts, (hosted, subs) in zip(out, hosts, strict=True):
            if src not in hosted and any(key.intersects(s) for s in subs):
                counts[kind] += len(m.payload)
    return [dict(c) for c in out]


PROBE = """import sys, time
from agent.zenoh_config import ZenohFlags, open_session
session = open_session(ZenohFlags(mode="router", listen=("tcp/127.0.0.1:7447",), connect=(sys.argv[1],)))
time.sleep(float(sys.argv[2]))
session.close()
"""
PROBE_S = 3.0


def probe_bytes(work: Path, link: dict) -> int:
    """TCP payload an idle router (subscribing to nothing, declaring nothing) gets in PROBE_S seconds of linking to
    the hub mid-show: what a router is sent whatever its FLSs need (the show's declarations and keep-alives)."""
    proc = spawn(["ip", "netns", "exec", link["ns"], sys.executable, "-c", PROBE, link["hub"], str(PROBE_S)],
                 work / f"probe-{link['ns']}.log")
    seen, deadline = 0, time.monotonic() + PROBE_S + 30
    while proc.poll() is None and time.monotonic() < deadline:
        seen = max(seen, counters(link)[2])
        time.sleep(0.1)
    if proc.poll() is None:
        proc.kill()
    if proc.wait() != 0:
        raise SystemExit(f"the probe router failed; see {work}")
    return seen


DECLARER = """import sys, time
from agent.zenoh_config import ZenohFlags, open_session
session = open_session(ZenohFlags(mode="router", listen=(sys.argv[1],)))
what, count = sys.argv[2], int(sys.argv[3])
keys = [f"swarical/netns/{'alive' if what == 'tokens' else 'world'}/{i}" for i in range(count)]
held = [session.liveliness().declare_token(k) if what == "tokens" else session.declare_subscriber(k, lambda s: None)
        for k in keys]
print("declared", flush=True)
time.sleep(float(sys.argv[4]))
"""
DECLARED = (0, 100, 400)


def declarations(work: Path) -> None:
    """What one declaration costs every router linked to the one holding it: a router in the hub's namespace declares
    N liveliness tokens (as `alive/<fid>`) or N subscribers (as `world/<fid>`), and the idle router links to it."""
    print("| declared | idle router's TCP bytes in 3 s | bytes per declaration beyond none |\n|---|---|---|")
    for what in ("tokens", "subscribers"):
        got = {}
        for count in DECLARED:
            with namespaces(1) as net:
                link, log = net["hosts"][0], work / f"declarer-{what}-{count}.log"
                proc = spawn(["ip", "netns", "exec", net["hub"], sys.executable, "-c", DECLARER, link["hub"], what,
                              str(count), str(PROBE_S + 30)], log)
                try:
                    wait_for(log, "declared", 30)
                    got[count] = probe_bytes(work, link)
                finally:
                    proc.kill()
                    proc.wait()
            per = f"{(got[count] - got[0]) / count:.1f}" if count else "–"
            print(f"| {count} {what} | {got[count]:,} | {per} |", flush=True)


def show(work: Path, hosts: int, duration_s: float, host_mode: str) -> dict:
    """One show over `hosts` namespaces (and one more for the probe); the bytes into each host."""
    from planner.plan_file import load_plan

    plan, placement = plan_strip(work, hosts)
    fls = load_plan(plan).fls_count
    record = work / f"netns{hosts}-{host_mode}.mcap"
    mode = ["--mode", host_mode] + (["--listen", "tcp/127.0.0.1:7447"] if host_mode != "client" else [])
    with namespaces(hosts + 1) as net:
        links, probe = net["hosts"][:hosts], net["hosts"][hosts]
        hub_log = work / f"hub{hosts}-{host_mode}.log"
        listen = [a for link in net["hosts"] for a in ("--listen", link["hub"])]
        procs = [spawn(["ip", "netns", "exec", net["hub"], *HUB, "serve", str(plan), "--show", SHOW, *listen,
                        "--duration", str(duration_s), "--expect", str(fls), "--join-timeout", "120", "--record",
                        str(record), "--sensor", "none"], hub_log)]
        try:
            wait_for(hub_log, "joined 0", 60)
            c0 = [counters(link) for link in links]
            for n, (link, swarms) in enumerate(zip(links, placement, strict=True)):
                procs.append(spawn(["ip", "netns", "exec", link["ns"], *AGENT, "--swarms", ",".join(map(str, swarms)),
                                    "--show", SHOW, *mode, "--connect", link["hub"], "--wait", "120", "--report",
                                    str(work / f"agent{hosts}-{n}.json")], work / f"agent{hosts}-{n}.log"))
            wait_for(hub_log, "deployed", 180)
            c1, deployed = [counters(link) for link in links], time.monotonic()
            time.sleep(duration_s * 0.2)
            c2, t2 = [counters(link) for link in links], time.monotonic()
            time.sleep(max(0.0, deployed + duration_s * 0.8 - t2))
            c3, t3 = [counters(link) for link in links], time.monotonic()
            idle_router = probe_bytes(work, probe)
            last = c3  # the TCP counts go with the links: keep the last seen before each agent leaves
            while any(p.poll() is None for p in procs) and time.monotonic() < t3 + duration_s + 60:
                last = [(*now[:2], max(now[2], seen[2])) for now, seen in zip(map(counters, links), last, strict=True)]
                time.sleep(0.25)
            codes = [p.wait(timeout=10) for p in procs]
            c4 = [(*counters(link)[:2], seen[2]) for link, seen in zip(links, last, strict=True)]
        finally:
            for p in procs:  # never leave a process behind
                if p.poll() is None:
                    p.kill()
                    p.wait()
    if any(codes):
        raise SystemExit(f"a process failed: {codes}; see {work}")
    reports = [json.loads((work / f"agent{hosts}-{n}.json").read_text()) for n in range(hosts)]
    crossing = crossing_payloads(record, plan, placement)
    steady_s = t3 - t2
    return {"hosts": hosts, "host_mode": host_mode, "fls": fls, "duration_s": duration_s,
            "load_average_1min_at_end": os.getloadavg()[0], "idle_router_tcp_bytes": idle_router,
            "per_host": [{"swarms": swarms, "fls": rep["fids"], "rx_bytes": b4[0] - b0[0], "rx_packets": b4[1] - b0[1],
                          "tcp_bytes": b4[2], "rx_bytes_join": b1[0] - b0[0], "tcp_bytes_join": b1[2],
                          "rx_bytes_per_s_steady": round((b3[0] - b2[0]) / steady_s),
                          "tcp_bytes_per_s_steady": round((b3[2] - b2[2]) / steady_s),
                          "received": rep["received"], "received_bytes": rep["received_bytes"],
                          "crossing_payload_bytes": cross, "sent": rep["sent"],
                          "timer_lateness_ms": rep["timer_lateness_ms"]}
                         for swarms, rep, b0, b1, b2, b3, b4, cross in zip(placement, reports, c0, c1, c2, c3, c4,
                                                                          crossing, strict=True)]}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=15.0, help="show length in seconds (default 15)")
    parser.add_argument("--hosts", type=int, nargs="+", default=[2, 4, 8], help="host counts (default 2 4 8)")
    parser.add_argument("--host-mode", choices=("router", "peer", "client"), default="router",
                        help="Zenoh mode of each host's agent: its host's router (deploy/, default), a peer or a "
                             "client of the hub's router")
    parser.add_argument("--declarations", action="store_true",
                        help="instead of shows: what N liveliness tokens or subscribers cost every linked router")
    args = parser.parse_args()
    if os.geteuid() != 0:
        print("bench_netns_traffic: needs root (network namespaces)", file=sys.stderr)
        return 2
    work = Path(tempfile.mkdtemp(prefix="bench-netns-"))  # kept: the processes' logs and recordings are there
    print(f"logs in {work}; load average {' '.join(f'{x:.1f}' for x in os.getloadavg())}", file=sys.stderr)
    if args.declarations:
        declarations(work)
        return 0
    runs = []
    for hosts in args.hosts:
        run = show(work, hosts, args.duration, args.host_mode)
        runs.append(run)
        print(json.dumps(run), flush=True)
    columns = ("rx_bytes", "tcp_bytes", "rx_bytes_join", "tcp_bytes_join", "rx_bytes_per_s_steady",
               "tcp_bytes_per_s_steady", "received_bytes")
    print(f"\nhosts as Zenoh {args.host_mode}s; mean per host (min-max):\n| hosts | FLSs per host | "
          + " | ".join(columns) + " | crossing sample payload bytes by kind | idle router's TCP bytes |")
    print("|---|---|" + "---|" * (len(columns) + 2))
    for run in runs:
        h = run["per_host"]
        kinds = Counter()
        for host in h:
            kinds.update(host["crossing_payload_bytes"])
        cells = [f"{np.mean([x[c] for x in h]):,.0f} ({min(x[c] for x in h):,}-{max(x[c] for x in h):,})"
                 for c in columns]
        print(f"| {run['hosts']} | {min(x['fls'] for x in h)}-{max(x['fls'] for x in h)} | " + " | ".join(cells)
              + " | " + ", ".join(f"{k} {v / len(h):,.0f}" for k, v in kinds.most_common())
              + f" | {run['idle_router_tcp_bytes']:,} |")
    first, last = runs[0]["per_host"], runs[-1]["per_host"]
    for c in ("rx_bytes", "tcp_bytes"):
        growth = np.mean([x[c] for x in last]) / np.mean([x[c] for x in first]) - 1
        print(f"{c} per host, {runs[0]['hosts']} -> {runs[-1]['hosts']} hosts: {100 * growth:+.1f} % (bar: ≤ +20 %)")
    print(f"load average at the end {' '.join(f'{x:.1f}' for x in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
