"""Placement by swarm and selective subscriptions: `agent --swarms` hosts whole swarms, and a process hears only what
its FLSs need, so the traffic into it is a fraction of the show's."""

from __future__ import annotations

from net_helpers import AGENT, HUB, endpoint, finish, read_report, reaped, spawn, wait_for_text

from agent import keys
from agent.node import subscription_keys
from orchestrator.assignments import assignment_for
from planner.plan_file import load_plan
from swarical.mcap_log import read_messages

SHOW = "bysw"


def test_a_process_subscribes_to_its_swarms_its_cross_process_notifies_and_the_truth_it_may_frame(chess):
    plan = load_plan(chess)
    swarm = [assignment_for(plan, int(f)) for f in plan.members(1)]
    got = subscription_keys(SHOW, swarm)
    primary = next(a for a in swarm if a.parent < 0)
    assert got[0] == f"swarical/{SHOW}/control/*" and got[1] == keys.swarm_everything(SHOW, 1)
    assert keys.notify(SHOW, primary.fid) in got
    assert not any(k.startswith(f"swarical/{SHOW}/swarm/") and k != keys.swarm_everything(SHOW, 1) for k in got)
    worlds = {int(k.rsplit("/", 1)[1]) for k in got if "/world/" in k}
    # The whole swarm is here: only its anchor and its landmarks, in the swarms above, are framed remotely.
    assert primary.landmarks and worlds == {primary.anchor, *primary.landmarks}
    half = swarm[: len(swarm) // 2]
    worlds_half = {int(k.rsplit("/", 1)[1]) for k in subscription_keys(SHOW, half) if "/world/" in k}
    assert worlds_half == {a.fid for a in swarm[len(swarm) // 2:]} | (worlds if primary in half else set())


def test_agents_placed_by_swarm_fly_the_show_and_each_hears_a_fraction_of_it(tmp_path, port, chess):
    plan = load_plan(chess)
    recording = tmp_path / "run.mcap"
    placement = {"a": "0-1", "b": "2-4"}
    with reaped() as procs:
        hub = spawn([*HUB, "serve", str(chess), "--show", SHOW, "--listen", endpoint(port), "--duration", "15",
                     "--record", str(recording)], tmp_path / "hub.log")
        procs.append(hub)
        wait_for_text(tmp_path / "hub.log", "joined 0", 20)
        agents = [spawn([*AGENT, "--swarms", sids, "--show", SHOW, "--connect", endpoint(port), "--report",
                         str(tmp_path / f"{name}.json")], tmp_path / f"{name}.log") for name, sids in placement.items()]
        procs += agents
        assert [finish(p, 120) for p in (hub, *agents)] == [0] * 3
    assert "295 FLS(s) joined" in (tmp_path / "hub.log").read_text()
    recorded = [m for m in read_messages(recording) if "/alive/" not in m.key]
    for name, sids in placement.items():
        report = read_report(tmp_path / f"{name}.json")
        lo, hi = (int(x) for x in sids.split("-"))
        assert report["fids"] == sum(len(plan.members(s)) for s in range(lo, hi + 1))
        assert report["ended"] == "stopped by the hub" and report["dropped"] == 0
        # It hears its own swarms' traffic from nobody else, so what it receives is the other process's traffic that
        # concerns it: the anchors' truth and notifies, and control.
        assert 0 < report["received"] < 0.2 * len(recorded), (name, report["received"], len(recorded))
        assert report["received_bytes"] > 0
