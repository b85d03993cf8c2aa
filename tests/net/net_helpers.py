"""Shared by the network tests: free loopback ports, our commands as subprocesses, and cleaning them up."""

from __future__ import annotations

import contextlib
import json
import os
import secrets
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
HUB = [sys.executable, "-m", "orchestrator.cli"]
AGENT = [sys.executable, "-m", "agent.cli"]
LEASE = "{ transport: { link: { tx: { lease: 2000, keep_alive: 4 } } } }"  # a Zenoh config: a cut noticed in 2 s
HUB_LISTEN = ["--listen", "tcp/10.213.1.1:7447", "--listen", "tcp/10.213.2.1:7447"]  # in three_hosts' hub namespace


def free_port() -> int:
    """A TCP port on 127.0.0.1 nobody listens on right now (so parallel tests never share a router)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def endpoint(port: int) -> str:
    return f"tcp/127.0.0.1:{port}"


def spawn(cmd: list[str], log: Path, netns: str | None = None) -> subprocess.Popen:
    """Start one of our commands with its output in `log`, in its own process group (so teardown gets it all)."""
    full = (["ip", "netns", "exec", netns] if netns else []) + cmd
    env = {**os.environ, "PYTHONPATH": str(REPO), "PYTHONUNBUFFERED": "1"}
    out = open(log, "w")  # noqa: SIM115 (closed with the process by the caller's reaper)
    proc = subprocess.Popen(full, stdout=out, stderr=subprocess.STDOUT, cwd=REPO, env=env, start_new_session=True)
    proc.log = log  # type: ignore[attr-defined]  (finish() quotes it when the process overruns)
    return proc


def finish(proc: subprocess.Popen, timeout_s: float) -> int:
    """Wait for `proc`; kill its whole group if it overruns, and say so by raising."""
    try:
        return proc.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        kill(proc)
        tail = Path(proc.log).read_text(errors="replace")[-4000:] if hasattr(proc, "log") else ""
        raise AssertionError(f"{proc.args[2:5]} still running after {timeout_s:g} s; its log ends:\n{tail}") from None


def kill(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)


@contextlib.contextmanager
def reaped() -> Iterator[list[subprocess.Popen]]:
    """A list to put processes in; whatever still runs at the end is killed (no process left behind)."""
    procs: list[subprocess.Popen] = []
    try:
        yield procs
    finally:
        for proc in procs:
            kill(proc)


def read_report(path: Path) -> dict:
    return json.loads(path.read_text())


def wait_for_text(path: Path, text: str, timeout_s: float) -> None:
    """Wait until `text` shows up in a process's log (bounded; fails the test with the log's name otherwise)."""
    deadline = time.monotonic() + timeout_s
    while text not in path.read_text():
        assert time.monotonic() < deadline, f"{text!r} never appeared in {path.name}"
        time.sleep(0.1)


def spawn_recorded_show(tmp_path: Path, port: int, plan: Path, show: str, ranges: tuple[str, ...], duration_s: float,
                        record: Path) -> tuple[subprocess.Popen, list[subprocess.Popen]]:
    """A recording hub (progress every 0.5 s in `<tmp>/hub.log`) and one agent process per id range."""
    hub = spawn([*HUB, "serve", str(plan), "--show", show, "--listen", endpoint(port), "--duration", f"{duration_s:g}",
                 "--join-timeout", "30", "--progress", "0.5", "--record", str(record)], tmp_path / "hub.log")
    return hub, spawn_agents(tmp_path, port, show, ranges)


def kill_middle_agent_mid_show(procs: list[subprocess.Popen], tmp_path: Path, port: int, plan: Path, show: str,
                               ranges: tuple[str, ...], duration_s: float,
                               record: Path) -> tuple[subprocess.Popen, list[subprocess.Popen], int]:
    """A recorded show (`spawn_recorded_show`, its processes added to `procs`) whose middle agent process is killed
    with SIGKILL 2 s after every FLS launched (no goodbye: its TCP link breaks). Returns the hub, the agent processes
    and the kill's wall-clock time (ns)."""
    hub, agents = spawn_recorded_show(tmp_path, port, plan, show, ranges, duration_s, record)
    procs += [hub, *agents]
    fls = sum(len(range(int(r.split("-")[0]), int(r.split("-")[1]) + 1)) for r in ranges)
    wait_for_text(tmp_path / "hub.log", f"launched {fls}", 30)
    time.sleep(2.0)
    kill_ns = time.time_ns()
    os.killpg(agents[len(agents) // 2].pid, signal.SIGKILL)
    return hub, agents, kill_ns


def spawn_agents(tmp_path: Path, port: int, show: str, ranges: tuple[str, ...], *extra: str) -> list[subprocess.Popen]:
    """One agent process per id range, connected to the hub on `port`, each reporting to `<tmp>/<range>.json`."""
    return [spawn([*AGENT, "--ids", ids, "--show", show, "--connect", endpoint(port), "--report",
                   str(tmp_path / f"{ids}.json"), *extra], tmp_path / f"{ids}.log") for ids in ranges]


def ip(*args: str) -> None:
    """`ip ARGS`, which must succeed (network-namespace tests)."""
    subprocess.run(["ip", *args], check=True, capture_output=True, timeout=10)


@contextlib.contextmanager
def three_hosts() -> Iterator[dict[str, str]]:
    """Three network namespaces, hub <-> a over 10.213.1.0/24 and hub <-> b over 10.213.2.0/24 (veth pairs, no routes
    out); removed again whatever happens. Yields the namespace names and `a_link`, host a's end of its veth."""
    tag = secrets.token_hex(2)
    ns = {"hub": f"swh{tag}", "a": f"swa{tag}", "b": f"swb{tag}"}
    links = {"a": (f"swha{tag}", f"swa{tag}0", "1"), "b": (f"swhb{tag}", f"swb{tag}0", "2")}
    try:
        for name in ns.values():
            ip("netns", "add", name)
            ip("-n", name, "link", "set", "lo", "up")
        for host, (hub_end, host_end, net) in links.items():
            ip("link", "add", hub_end, "netns", ns["hub"], "type", "veth", "peer", "name", host_end, "netns", ns[host])
            ip("-n", ns["hub"], "addr", "add", f"10.213.{net}.1/24", "dev", hub_end)
            ip("-n", ns[host], "addr", "add", f"10.213.{net}.2/24", "dev", host_end)
            ip("-n", ns["hub"], "link", "set", hub_end, "up")
            ip("-n", ns[host], "link", "set", host_end, "up")
        yield {**ns, "a_link": links["a"][1]}
    finally:
        for name in ns.values():
            subprocess.run(["ip", "netns", "del", name], capture_output=True, timeout=10)
        leftover = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True, timeout=10).stdout
        assert tag not in leftover, "a namespace was left behind"


def spawn_swarm_hosts(tmp_path: Path, ns: dict[str, str], show: str, swarms_a: str, swarms_b: str,
                      zenoh_config: list[str]) -> list[subprocess.Popen]:
    """In `three_hosts` namespaces: host a's agent (router mode, as a machine's router) flying swarms `swarms_a`, host
    b's (a client) flying `swarms_b`, logs in `<tmp>/a.log` and `<tmp>/b.log`."""
    return [spawn([*AGENT, "--swarms", swarms_a, "--show", show, "--mode", "router", "--listen", "tcp/127.0.0.1:7447",
                   "--connect", "tcp/10.213.1.1:7447", "--wait", "20", *zenoh_config], tmp_path / "a.log",
                  netns=ns["a"]),
            spawn([*AGENT, "--swarms", swarms_b, "--show", show, "--connect", "tcp/10.213.2.1:7447", "--wait", "20",
                   *zenoh_config], tmp_path / "b.log", netns=ns["b"])]
