"""Benchmark of the networked system on this machine: FLSs per agent process, CPU and memory per FLS, messages per
second through one agent host and through the recorder, and whether the skateboard (1412 FLSs) keeps real time.

Every run is a real show over Zenoh on 127.0.0.1 (a free port each), with our commands as processes:
  per-process   one agent process hosting K FLSs of the skateboard plan (K = 100, 400, 1412), hub without recording
  skateboard    all 1412 FLSs: hub recording + 2 agent processes placed by swarm (`agent --swarms`, half the swarms
                each), the whole machine (2 cores here); `--sensor model`: our plan of the raw cloud, the model sensor;
                `--core NAME=VALUE`: a core option served; `--busy N`: N processes spinning on the CPU meanwhile
  traffic       all 1412 FLSs, hub recording, N = 2 and 4 agent processes placed by swarm and, for comparison, by id
                range: the messages and bytes into each process against the messages in the recording
  recorder      `hub record` under a publisher blasting small messages as fast as Zenoh takes them (BLOCK)
"Keeps real time" is read off the agents' timer lateness (how late their timers fire: p50/p99/max) and the timer
count. CPU is user+system time from /proc over the steady part of the show; memory is USS (private pages). Each show
also reports `speed_probe_ms` before and after it (bench/speed_probe.py): this machine's speed changes by 1.7× from
minute to minute, so compare shows with similar probes.
Run: .venv/bin/python bench/bench_network.py SCENARIO [--duration S]; prints one JSON object per run and a summary.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from speed_probe import probe_ms

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / ".." / "shared" / "data"
SKATEBOARD = DATA / "reference-plans" / "skateboard_1372_50_spanning_2_sb.txt"
RAW_SKATEBOARD = DATA / "pointclouds" / "skateboard_1372.xyz"
HUB = [sys.executable, "-m", "orchestrator.cli"]
AGENT = [sys.executable, "-m", "agent.cli"]
TICKS = os.sysconf("SC_CLK_TCK")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def spawn(cmd: list[str], log: Path) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(REPO), "PYTHONUNBUFFERED": "1"}
    return subprocess.Popen(cmd, stdout=open(log, "w"), stderr=subprocess.STDOUT, cwd=REPO, env=env)


def cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS


def uss_mib(pid: int) -> float:
    text = Path(f"/proc/{pid}/smaps_rollup").read_text()
    return sum(int(v) for v in re.findall(r"^Private_(?:Clean|Dirty):\s+(\d+) kB", text, re.M)) / 1024


def wait_for(log: Path, text: str, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while text not in log.read_text():
        if time.monotonic() > deadline:
            raise SystemExit(f"{text!r} never appeared in {log}:\n{log.read_text()[-2000:]}")
        time.sleep(0.1)


def plan_skateboard(work: Path, sensor: str = "none", swarm_tree: str = "shallow") -> Path:
    """The reference plan for the exact sensor; for the model sensor our line-of-sight plan of the raw cloud (on the
    reference plan children cannot see their parents; bench_simulator.py uses the same two) with `swarm_tree`'s rule
    (hub plan --swarm-tree)."""
    path = work / f"skateboard-{sensor}.npz"
    source = [str(SKATEBOARD)] if sensor == "none" else [str(RAW_SKATEBOARD), "--axes", "zxy", "--scale", "3.4",
                                                          "--group", "50", "--swarm-tree", swarm_tree]
    subprocess.run([*HUB, "plan", *source, "-o", str(path)], cwd=REPO, check=True, capture_output=True)
    return path


def by_swarm(plan: Path, n: int) -> list[tuple[str, str]]:
    """`n` placements of whole swarms (`--swarms`), as `hub demo` places them (orchestrator.demo.swarm_ranges)."""
    from orchestrator.demo import swarm_ranges
    from planner.plan_file import load_plan

    p = load_plan(plan)
    return [("--swarms", r) for r in swarm_ranges([len(p.members(s)) for s in range(p.swarm_count)], n)]


def by_ids(fls: int, n: int) -> list[tuple[str, str]]:
    bounds = [round(k * fls / n) for k in range(n + 1)]
    return [("--ids", f"{bounds[k]}-{bounds[k + 1] - 1}") for k in range(n)]


def spinners(count: int, seconds: float) -> list[subprocess.Popen]:
    """`count` processes that keep a core busy for `seconds` at most (each ends by itself, whatever happens here)."""
    loop = f"import time\nend = time.monotonic() + {seconds}\nwhile time.monotonic() < end:\n    pass\n"
    return [subprocess.Popen([sys.executable, "-c", loop]) for _ in range(count)]


def show(work: Path, plan: Path, placement: list[tuple[str, str]], duration_s: float, record: bool,
         dispatch_rate_hz: float = 0.0, sensor: str = "none", core: tuple[str, ...] = (), busy: int = 0) -> dict:
    """One show; returns per-agent-process CPU/memory/rates and the hub's and recorder's figures. `placement`: one
    (flag, value) per agent process, `--ids RANGES` or `--swarms RANGES`; `dispatch_rate_hz`: the hub's
    `--dispatch-rate` (0: every FLS launched at once); `sensor`: the hub's `--sensor`; `core`: `--core NAME=VALUE`
    options for the hub to serve; `busy`: processes spinning on the CPU throughout the show (a slower machine, made
    on purpose: this one's slow minutes, reproducibly)."""
    from planner.plan_file import load_plan

    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    fls = load_plan(plan).fls_count if placement[0][0] == "--swarms" else sum(
        int(r.split("-")[1]) - int(r.split("-")[0]) + 1 for _f, r in placement)
    ranges = [r for _f, r in placement]
    hub_log = work / f"hub-{port}.log"
    hub_cmd = [*HUB, "serve", str(plan), "--show", "bench", "--listen", endpoint, "--duration", str(duration_s),
               "--expect", str(fls), "--join-timeout", "120", "--dispatch-rate", str(dispatch_rate_hz),
               "--sensor", sensor]
    if record:
        hub_cmd += ["--record", str(work / f"bench-{port}.mcap")]
    for option in core:
        hub_cmd += ["--core", option]
    probe_before = probe_ms()  # (bench/speed_probe.py: this machine's speed changes from minute to minute)
    spinning = spinners(busy, duration_s + 300)
    hub = spawn(hub_cmd, hub_log)
    procs = [hub]
    try:
        wait_for(hub_log, "joined 0", 60)
        procs += [spawn([*AGENT, flag, r, "--show", "bench", "--connect", endpoint, "--wait", "120", "--report",
                         str(work / f"agent-{port}-{r}.json")], work / f"agent-{port}-{r}.log")
                  for flag, r in placement]
        wait_for(hub_log, "deployed", 180)
        deployed = time.monotonic()
        time.sleep(duration_s * 0.2)  # past the deployment burst
        cpu0 = [cpu_seconds(p.pid) for p in procs]
        t0 = time.monotonic()
        time.sleep(max(0.0, deployed + duration_s * 0.8 - t0))
        memory = [uss_mib(p.pid) for p in procs]
        cpu1 = [cpu_seconds(p.pid) for p in procs]
        elapsed = time.monotonic() - t0
        codes = [p.wait(timeout=duration_s + 60) for p in procs]
    finally:
        for p in procs + spinning:  # never leave a process behind, whatever happened
            if p.poll() is None:
                p.kill()
                p.wait()
    if any(codes):
        raise SystemExit(f"a process failed: {codes}; see {work}")
    reports = [json.loads((work / f"agent-{port}-{r}.json").read_text()) for r in ranges]
    hub_text = hub_log.read_text()
    last = [line for line in hub_text.splitlines() if line.startswith("[")][-1]
    recorded = re.search(r"recorded (\d+) of (\d+) messages", hub_text)
    return {
        "fls": fls, "processes": len(ranges), "duration_s": duration_s, "sensor": sensor, "core": list(core),
        "busy_processes": busy,
        "load_average_1min_at_end": os.getloadavg()[0],
        "speed_probe_ms": {"before": round(probe_before, 1), "after": round(probe_ms(), 1)},
        "hub": {"cpu_pct": round(100 * (cpu1[0] - cpu0[0]) / elapsed, 1), "uss_mib": round(memory[0], 1),
                "last_progress": last, "recorded": recorded.group(0) if recorded else None},
        "agents": [{"placement": f"{flag} {r}", "fls": rep["fids"], "cpu_pct": round(100 * (c1 - c0) / elapsed, 1),
                    "uss_mib": round(m, 1),
                    "sent_per_s": round(rep["sent"] / duration_s),
                    "received_per_s": round(rep["received"] / duration_s), "received": rep["received"],
                    "received_bytes": rep["received_bytes"], "sent": rep["sent"],
                    "timer_lateness_ms": rep["timer_lateness_ms"], "ended": rep["ended"]}
                   for (flag, r), c0, c1, m, rep in zip(placement, cpu0[1:], cpu1[1:], memory[1:], reports,
                                                        strict=True)],
    }


def per_process(work: Path, duration_s: float) -> None:
    plan = plan_skateboard(work)
    runs = []
    for k in (100, 400, 1412):
        run = show(work, plan, [("--ids", f"0-{k - 1}")], duration_s, record=False)
        runs.append(run)
        print(json.dumps(run))
    a, b = runs[0]["agents"][0], runs[-1]["agents"][0]
    span = runs[-1]["fls"] - runs[0]["fls"]
    print(f"per FLS (slope 100 -> 1412 FLSs in one process): {(b['uss_mib'] - a['uss_mib']) * 1024 / span:.1f} KiB, "
          f"{(b['cpu_pct'] - a['cpu_pct']) / span:.3f} % of a core")


def skateboard(work: Path, duration_s: float, record: bool, dispatch_rate_hz: float, sensor: str,
               core: tuple[str, ...], busy: int, swarm_tree: str) -> None:
    plan = plan_skateboard(work, sensor, swarm_tree)
    run = show(work, plan, by_swarm(plan, 2), duration_s, record=record, dispatch_rate_hz=dispatch_rate_hz,
               sensor=sensor, core=core, busy=busy)
    if sensor == "model":
        run["swarm_tree"] = swarm_tree
    print(json.dumps(run))


def traffic(work: Path, duration_s: float) -> None:
    """Into each process: its received messages and bytes, as a fraction of the messages the hub recorded."""
    from planner.plan_file import load_plan

    plan = plan_skateboard(work)
    fls = load_plan(plan).fls_count
    for n in (2, 4):
        for name, placement in (("swarms", by_swarm(plan, n)), ("ids", by_ids(fls, n))):
            run = show(work, plan, placement, duration_s, record=True)
            recorded = int(re.search(r"recorded (\d+) of", run["hub"]["recorded"]).group(1))
            for agent in run["agents"]:
                print(f"{n} processes by {name:6s} {agent['placement']:18s} {agent['fls']:5d} FLSs: received "
                      f"{agent['received']:8d} messages ({100 * agent['received'] / recorded:5.1f} % of the {recorded} "
                      f"recorded), {agent['received_bytes'] / 1e6:6.2f} MB, timer lateness p99 "
                      f"{agent['timer_lateness_ms']['p99']} ms")


def recorder(work: Path, count: int) -> None:
    """How fast `hub record` takes small messages, and whether it keeps every one of them."""
    import zenoh

    from agent.protocol import World, encode
    from agent.wire import publish_time_attachment
    from agent.zenoh_config import ZenohFlags, open_session

    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    router = open_session(ZenohFlags(mode="router", listen=(endpoint,)))
    log = work / "recorder.log"
    out = work / "blast.mcap"
    rec = spawn([*HUB, "record", "-o", str(out), "--show", "blast", "--connect", endpoint, "--keep-going"], log)
    wait_for(log, "hub: recording", 30)
    payload = encode(World(src=1, seq=1, position=(0.1, 0.2, 0.3), moving=True))
    publisher = router.declare_publisher("swarical/blast/world/1", congestion_control=zenoh.CongestionControl.BLOCK)
    cpu0 = cpu_seconds(rec.pid)
    t0 = time.monotonic()
    for _ in range(count):
        publisher.put(payload, attachment=publish_time_attachment())
    published_s = time.monotonic() - t0
    time.sleep(3.0)  # let the recorder drain its queue
    cpu_s = cpu_seconds(rec.pid) - cpu0
    rec.send_signal(2)
    rec.wait(timeout=60)
    router.close()
    from swarical.mcap_log import read_messages

    times = [m.log_ns for m in read_messages(out)]
    span_s = (max(times) - min(times)) / 1e9
    print(json.dumps({"published": count, "publish_rate_per_s": round(count / published_s), "recorded": len(times),
                      "recorded_fraction": round(len(times) / count, 5),
                      "received_rate_per_s": round(len(times) / span_s),
                      "recorder_cpu_s": round(cpu_s, 2), "payload_bytes": len(payload),
                      "file_bytes_per_message": round(out.stat().st_size / max(1, len(times)), 1)}))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", choices=("per-process", "skateboard", "traffic", "recorder"))
    parser.add_argument("--duration", type=float, default=30.0, help="show length in seconds (default 30)")
    parser.add_argument("--no-record", action="store_true",
                        help="skateboard: the hub does not record (to tell the recorder's share of the load)")
    parser.add_argument("--dispatch-rate", type=float, default=0.0, metavar="HZ",
                        help="skateboard: FLSs the dispatcher launches a second (hub serve --dispatch-rate; default 0: "
                        "all at once)")
    parser.add_argument("--sensor", choices=("none", "model"), default="none",
                        help="skateboard: the cameras' sensor (hub serve --sensor): none, exact, on the reference plan "
                        "(default); model, on our plan of the raw cloud")
    parser.add_argument("--swarm-tree", choices=("shallow", "mst"), default="shallow",
                        help="skateboard with --sensor model: the plan's swarm-tree rule (hub plan --swarm-tree; "
                        "default shallow)")
    parser.add_argument("--core", metavar="NAME=VALUE", action="append", default=[],
                        help="skateboard: a core option for the hub to serve (hub serve --core), e.g. "
                        "debounce_per_lateness=0; repeatable")
    parser.add_argument("--busy", type=int, default=0, metavar="N",
                        help="skateboard: N processes spinning on the CPU throughout the show, a slower machine on "
                        "purpose (default 0)")
    parser.add_argument("--count", type=int, default=200_000, help="messages for the recorder scenario")
    args = parser.parse_args()
    work = Path(tempfile.mkdtemp(prefix="bench-network-"))  # kept: the processes' logs are there
    print(f"logs in {work}", file=sys.stderr)
    if args.scenario == "per-process":
        per_process(work, args.duration)
    elif args.scenario == "skateboard":
        skateboard(work, args.duration, record=not args.no_record, dispatch_rate_hz=args.dispatch_rate,
                   sensor=args.sensor, core=tuple(args.core), busy=args.busy, swarm_tree=args.swarm_tree)
    elif args.scenario == "traffic":
        traffic(work, args.duration)
    else:
        recorder(work, args.count)
    return 0


if __name__ == "__main__":
    sys.exit(main())
