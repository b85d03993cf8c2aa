"""Hot standbys over real Zenoh (issue 11): an agent process dies, the hub hands its FLSs' roles to reserves, and
when the process comes back its FLSs stand down to reserves' slots.

A 5 x 5 grid with 2 standbys (`hub plan --standbys 2`: 27 FLSs, one swarm) flown by the hub and three agent processes on
loopback; the process hosting FLS 0 (the swarm's primary) and FLS 12 is killed with SIGKILL mid-show. Claims: the hub
names both failed and says which reserve took each role; the recording holds the two `Takeover` records and
`hub metrics --json` counts 2 failed, 2 replaced; each standby ends near the target of the role it took. Then the hub
is restarted: it learns from the agents that 25 and 26 hold the roles of 0 and 12; the killed process is started
again and deployed, 0 and 12 stand down to the reserves' slots (`Role` records) and end there, and the lit shape is
whole (HD 0.07-0.09 mm in three runs, against a 75 mm hole or a role flown twice). About 19 s. And the 121-FLS grid
(3 swarms, 2 reserves each) with the process of 4 members of swarm 0 frozen past its lease: 2 reserves of other swarms
cross over in other processes, all 4 roles are taken; the process goes on, as across a repaired link, and its 4 FLSs
stand down, 2 to reserves' slots of their swarm, 2 to the slots the crossing reserves left.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from net_helpers import HUB, REPO, endpoint, finish, reaped, spawn, spawn_agents, spawn_recorded_show, wait_for_text

from agent.protocol import Flight, Role, Takeover, World, decode
from orchestrator.metrics import hausdorff_chamfer
from planner.plan_file import load_plan
from swarical.mcap_log import read_messages

SHOW = "standbys"
RANGES = ("1-11,13-18", "0,12", "19-26")
VICTIM = 1


def _grid_with_standbys(tmp_path_factory, size_m: str) -> Path:
    path = tmp_path_factory.mktemp("plans") / f"grid{size_m}sb2.npz"
    subprocess.run([*HUB, "plan", "builtin:grid", "--size", size_m, "--standbys", "2", "-o", str(path)], cwd=REPO,
                   check=True, capture_output=True, timeout=120)
    return path


@pytest.fixture(scope="module")
def grid25_sb2(tmp_path_factory):
    return _grid_with_standbys(tmp_path_factory, "0.3")


def _hit_victim_mid_show(procs: list, tmp_path: Path, port: int, plan: Path, ranges: tuple[str, ...], fls: int,
                         duration_s: float, sig: int, failing: int) -> tuple[subprocess.Popen, list[subprocess.Popen]]:
    """A recorded show (`<tmp>/run.mcap`); 3 s after every FLS launched the process `ranges[VICTIM]` gets `sig`
    (SIGKILL: it dies; SIGSTOP: it freezes past its lease, as behind a cut link); returns once the hub handed its
    `failing` FLSs' roles to reserves."""
    hub, agents = spawn_recorded_show(tmp_path, port, plan, SHOW, ranges, duration_s, tmp_path / "run.mcap")
    procs += [hub, *agents]
    wait_for_text(tmp_path / "hub.log", f"launched {fls}", 30)
    time.sleep(3.0)
    os.killpg(agents[VICTIM].pid, sig)
    wait_for_text(tmp_path / "hub.log", f"replaced: {failing} failed FLS(s) by standbys", 10)
    return hub, agents


def _last_worlds(*records: Path) -> dict[int, np.ndarray]:
    """Where each FLS's body was last recorded resting or headed (a `World`'s position, a `Flight`'s destination: the
    agents send no `World` as a flight ends; later recordings win)."""
    last = {}
    for record in records:
        for m in read_messages(record):
            if "/world/" not in m.key:
                continue
            message = decode(m.payload)
            if isinstance(message, World | Flight):
                last[message.src] = np.array(message.destination if isinstance(message, Flight) else message.position)
    return last


@pytest.mark.slow
def test_reserves_take_the_roles_of_a_killed_process_and_it_comes_back_as_reserves_under_a_new_hub(
        tmp_path, port, grid25_sb2):
    """Standbys 25 and 26 take the roles of 0 and 12 (killed); then the hub is restarted, learns from the agents who
    holds which role, and the killed process, started again, is deployed: 0 and 12 stand down to the reserves' slots
    (REPRODUCTION.md section 6, both gaps of its old "Limits")."""
    record, after = tmp_path / "run.mcap", tmp_path / "after.mcap"
    hub2_log = tmp_path / "hub2.log"
    with reaped() as procs:
        hub, agents = _hit_victim_mid_show(procs, tmp_path, port, grid25_sb2, RANGES, 27, 60, signal.SIGKILL, 2)
        time.sleep(1.0)
        hub.send_signal(signal.SIGTERM)
        assert finish(hub, 15) == 0
        hub2 = spawn([*HUB, "serve", str(grid25_sb2), "--show", SHOW, "--listen", endpoint(port), "--duration", "10",
                      "--expect", "25", "--join-timeout", "20", "--progress", "0.5", "--record", str(after)], hub2_log)
        procs.append(hub2)
        wait_for_text(hub2_log, "deployed:", 20)
        (again,) = spawn_agents(tmp_path, port, SHOW, (RANGES[VICTIM],))
        procs.append(again)
        wait_for_text(hub2_log, "stood down: 2 FLS(s)", 15)
        assert finish(hub2, 60) == 0
        assert [finish(a, 20) for i, a in enumerate(agents) if i != VICTIM] == [0, 0] and finish(again, 20) == 0
    metrics = json.loads(subprocess.run([*HUB, "metrics", str(record), "--json"], cwd=REPO, capture_output=True,
                                        text=True, check=True, timeout=60).stdout)
    assert metrics["failed"] == 2 and set(metrics["failed_fids"]) == {0, 12} and metrics["replaced"] == 2
    takeovers = {t.failed: t.standby for t in (decode(m.payload) for m in read_messages(record)
                                               if "/takeover/" in m.key)}
    assert set(takeovers) == {0, 12} and set(takeovers.values()) == {25, 26}
    text = hub2_log.read_text()
    assert "learned: 25 FLS(s) said what they hold" in text and all(f"{s}->{f}" in text for f, s in takeovers.items())
    assert all(f"{f}->{s}" in text for f, s in takeovers.items()), text[-3000:]
    roles = {}
    for m in read_messages(after):
        if "/role/" in m.key:
            roles[decode(m.payload).fid] = decode(m.payload)
    plan = load_plan(grid25_sb2)
    assert all(roles[f].target == tuple(plan.positions[s]) for f, s in takeovers.items())  # reserves' spots
    last = _last_worlds(record, after)
    shift = np.mean([last[f] - plan.positions[f] for f in range(1, 25) if f != 12], axis=0)
    for failed, standby in takeovers.items():  # the whole swarm may have shifted a little: compare to the others
        off = np.linalg.norm(last[standby] - shift - plan.positions[failed])
        assert off < 0.01, f"standby {standby} ended {off * 1e3:.1f} mm from FLS {failed}'s target"
        off = np.linalg.norm(last[failed] - shift - plan.positions[standby])
        assert off < 0.01, f"FLS {failed}, back, ended {off * 1e3:.1f} mm from the reserve spot of {standby}"
    # The lit shape at the end, from the bodies' last truth: the 25 roles, held by 1-11, 13-24 and the two standbys,
    # and nobody else lit
    lit = [f for f in range(27) if f not in takeovers]
    hd_mm = hausdorff_chamfer(np.array([last[f] for f in lit]), plan.positions[:25])[0] * 1e3
    # and as `hub metrics` measures it on the new hub's recording alone, begun mid-show: the agents announce their
    # resting bodies again on its deploy, and a body that has flown counts as landed (`World.flown`)
    later = json.loads(subprocess.run([*HUB, "metrics", str(after), "--json"], cwd=REPO, capture_output=True,
                                      text=True, check=True, timeout=60).stdout)
    print("final", metrics["final"], f"lit shape after the restarts: HD {hd_mm:.3f} mm;", "new hub's recording:",
          later["final"])
    assert hd_mm < 10.0  # a hole, or an FLS flying a role twice, is a grid spacing: 75 mm
    assert later["failed"] == 0 and later["final"]["hd_mm"] is not None and later["final"]["hd_mm"] < 10.0


@pytest.fixture(scope="module")
def grid121_sb2(tmp_path_factory):
    return _grid_with_standbys(tmp_path_factory, "0.7")


@pytest.mark.slow
def test_reserves_of_other_swarms_cross_over_and_the_flss_back_across_a_repaired_link_stand_down(
        tmp_path, port, grid121_sb2):
    """The 121-FLS grid (3 swarms, 2 reserves each): the process hosting 4 plain members of swarm 0 is frozen
    (SIGSTOP) past its 2 s lease, as a cut link: 2 of its roles go to its own reserves and 2 to reserves of swarms 1
    and 2, which cross over in other processes. Then it goes on (SIGCONT, the link repaired) with its cores still
    flying the 4 roles: the hub tells them to stand down, 2 to their swarm's reserve slots, 2 to the slots the
    crossing reserves left in swarms 1 and 2, so no role is flown twice."""
    victims = (2, 5, 8, 30)
    ranges = ("0-1,3-4,6-7,9-29,31-60", ",".join(map(str, victims)), "61-126")
    record, hub_log = tmp_path / "run.mcap", tmp_path / "hub.log"
    with reaped() as procs:
        hub, agents = _hit_victim_mid_show(procs, tmp_path, port, grid121_sb2, ranges, 127, 20, signal.SIGSTOP,
                                           len(victims))
        os.killpg(agents[VICTIM].pid, signal.SIGCONT)
        wait_for_text(hub_log, f"stood down: {len(victims)} FLS(s)", 15)
        assert finish(hub, 60) == 0
        assert [finish(a, 20) for a in agents] == [0, 0, 0]
    metrics = json.loads(subprocess.run([*HUB, "metrics", str(record), "--json"], cwd=REPO, capture_output=True,
                                        text=True, check=True, timeout=60).stdout)
    print("final", metrics["final"], "failed", metrics["failed"], "replaced", metrics["replaced"])
    assert metrics["failed"] == 0 and metrics["replaced"] == len(victims)  # all back, none lighting its old role
    assert metrics["final"]["hd_mm"] < 10.0, metrics["final"]  # one hole or one role flown twice: 70 mm
    messages = [decode(m.payload) for m in read_messages(record) if "/takeover/" in m.key or "/role/" in m.key]
    takeovers = {t.failed: t for t in messages if isinstance(t, Takeover)}
    plan = load_plan(grid121_sb2)
    crossing = [t for t in takeovers.values() if t.members]
    assert len(crossing) == 2 and all(plan.swarm[t.standby] != 0 and t.sid == 0 for t in crossing)
    roles = {r.fid: r for r in messages if isinstance(r, Role)}
    for f, t in takeovers.items():  # each stands down to the slot its standby left
        assert roles[f].target == tuple(plan.positions[t.standby]) and roles[f].sid == plan.swarm[t.standby], f
    last = _last_worlds(record)
    for f, t in takeovers.items():
        assert np.linalg.norm(last[f] - plan.positions[t.standby]) < 0.02, f
