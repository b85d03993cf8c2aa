"""The whole show on one machine: plan a shape, run the hub with its recorder and agent processes over Zenoh on
loopback, then measure and plot the recording. This is what the README's first command runs.

Every step is one of our own commands (`hub plan`, `hub serve --record`, `agent --swarms`, then the metrics and report
of `hub replay`), started as the user would start them, so the demo exercises exactly the deployed code path.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from swarical.errors import UserError

HUB = [sys.executable, "-m", "orchestrator.cli"]
AGENT = [sys.executable, "-m", "agent.cli"]
SHOW = "demo"


@dataclass(frozen=True)
class DemoOptions:
    """What `hub demo` takes: the shape and how the show runs."""

    output: Path
    shape: str = "builtin:chess"
    group: int = 50
    technique: str = "isr"
    duration_s: float = 30.0
    agent_processes: int = 2
    seed: int = 0


def free_loopback_port() -> int:
    """A TCP port on 127.0.0.1 that nobody listens on now, so the demo never collides with another router."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def swarm_ranges(swarm_sizes: list[int], processes: int) -> list[str]:
    """Split swarms 0..n-1 into at most `processes` contiguous `A-B` runs of about equal FLS counts: each agent process
    then hosts whole swarms, so a swarm's poses and FOLLOWs stay inside one process (docs/DEPLOY.md)."""
    processes = max(1, min(processes, len(swarm_sizes)))
    total = sum(swarm_sizes)
    out, start, acc = [], 0, 0
    for sid, size in enumerate(swarm_sizes):
        acc += size
        if len(out) < processes - 1 and acc >= (len(out) + 1) * total / processes and sid < len(swarm_sizes) - 1:
            out.append(f"{start}-{sid}")
            start = sid + 1
    out.append(f"{start}-{len(swarm_sizes) - 1}")
    return out


def run_demo(options: DemoOptions) -> dict:
    """Plan, fly and measure; returns the run's metrics (as `hub metrics --json`) and leaves all files in output."""
    from orchestrator.replay import recompute
    from planner.plan_file import load_plan

    out = options.output
    logs = out / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    plan_path, run_path = out / "plan.npz", out / "run.mcap"
    _step("plan", [*HUB, "plan", options.shape, "-o", str(plan_path), "--group", str(options.group),
                   "--seed", str(options.seed), "--report", str(out / "plan-report")], logs)
    plan = load_plan(plan_path)
    fls = plan.fls_count
    endpoint = f"tcp/127.0.0.1:{free_loopback_port()}"
    print(f"demo: {fls} FLSs, {options.agent_processes} agent processes, {options.technique}, "
          f"{options.duration_s:g} s show, router {endpoint}", flush=True)
    hub = subprocess.Popen([*HUB, "serve", str(plan_path), "--show", SHOW, "--record", str(run_path),
                            "--duration", str(options.duration_s), "--technique", options.technique,
                            "--join-timeout", "60", "--seed", str(options.seed), "--listen", endpoint],
                           start_new_session=True)
    agents = []
    try:
        for sids in swarm_ranges([len(plan.members(s)) for s in range(plan.swarm_count)], options.agent_processes):
            log = open(logs / f"agent-swarms-{sids}.log", "w")  # noqa: SIM115 (closed after the process ends)
            agents.append((subprocess.Popen([*AGENT, "--swarms", sids, "--show", SHOW, "--connect", endpoint,
                                             "--wait", "60"],
                                            stdout=log, stderr=subprocess.STDOUT, start_new_session=True), log))
        limit = options.duration_s + 120
        if hub.wait(timeout=limit) != 0:
            raise UserError(f"demo: the hub failed (exit {hub.returncode}); agent logs are in {logs}")
        for proc, _log in agents:
            if proc.wait(timeout=30) != 0:
                raise UserError(f"demo: an agent process failed (exit {proc.returncode}); see {logs}")
    except subprocess.TimeoutExpired:
        raise UserError(f"demo: the show did not finish in time; logs are in {logs}") from None
    finally:
        for proc, log in [(hub, None), *agents]:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
            if log is not None:
                log.close()
    written = recompute(run_path, out / "report")
    metrics = json.loads((out / "report" / "metrics.json").read_text())
    final = metrics["final"]
    print(f"demo: final HD {final['hd_mm']:.2f} mm, CD {final['cd_mm2']:.3f} mm², convergence "
          f"{metrics['convergence_s']} s, {sum(metrics['messages'].values())} messages recorded")
    for path in written:
        print(f"demo: wrote {path}")
    print(f"demo: the plan's statistics and pictures are in {out / 'plan-report'}, each command's output in {logs}, "
          f"every message in {run_path}")
    return metrics


def _step(name: str, cmd: list[str], logs: Path) -> None:
    started = time.monotonic()
    done = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "PYTHONUNBUFFERED": "1"})
    (logs / f"{name}.log").write_text(done.stdout + done.stderr)
    if done.returncode != 0:
        raise UserError(f"demo: `hub {name}` failed: {(done.stderr or done.stdout).strip().splitlines()[-1]}")
    print(f"demo: {done.stdout.strip().splitlines()[0]} ({time.monotonic() - started:.1f} s)", flush=True)
