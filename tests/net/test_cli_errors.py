"""User mistakes and signals end our commands with one clear line (exit 2) or cleanly (exit 0), never a traceback."""

from __future__ import annotations

import signal
import time

from net_helpers import AGENT, HUB, endpoint, finish, read_report, reaped, spawn, wait_for_text


def _out(path) -> str:
    return path.read_text()


def test_agent_without_a_hub_waits_then_says_so(tmp_path, port):
    with reaped() as procs:
        procs.append(spawn([*AGENT, "--id", "3", "--show", "s", "--connect", endpoint(port), "--wait", "1"],
                           tmp_path / "a.log"))
        started = time.monotonic()
        assert finish(procs[0], 20) == 2
    assert time.monotonic() - started < 10
    text = _out(tmp_path / "a.log")
    assert f"agent: error: cannot open a Zenoh client session with {endpoint(port)} (waited 1 s)" in text
    assert "Traceback" not in text


def _agent_refused(tmp_path, hub_args: list[str], agent_args: list[str]) -> tuple[str, str]:
    """Run a hub and one agent the hub cannot serve: the agent must exit 2, the hub 0 on SIGTERM; both logs back."""
    with reaped() as procs:
        hub = spawn([*HUB, "serve", *hub_args], tmp_path / "hub.log")
        procs.append(hub)
        agent = spawn([*AGENT, *agent_args], tmp_path / "a.log")
        procs.append(agent)
        assert finish(agent, 30) == 2
        hub.send_signal(signal.SIGTERM)
        assert finish(hub, 20) == 0
    return _out(tmp_path / "a.log"), _out(tmp_path / "hub.log")


def test_agent_with_an_id_the_plan_lacks_is_refused_by_name(tmp_path, port, grid25):
    text, hub_text = _agent_refused(
        tmp_path, [str(grid25), "--show", "ids", "--listen", endpoint(port), "--duration", "1", "--join-timeout", "20"],
        ["--ids", "20-30", "--show", "ids", "--connect", endpoint(port), "--wait", "15"])
    assert "agent: error: FLS 25: the hub refused its assignment: unknown FLS '25': this show's plan has FLS ids 0-24" \
        in text
    assert "Traceback" not in text + hub_text


def test_agent_for_a_show_nobody_serves_waits_then_names_it(tmp_path, port, grid25):
    text, _ = _agent_refused(
        tmp_path, [str(grid25), "--show", "real", "--listen", endpoint(port), "--join-timeout", "30"],
        ["--id", "1", "--show", "other", "--connect", endpoint(port), "--wait", "2"])
    assert "agent: error: no hub serves show 'other' (nothing answered swarical/other/plan/meta within 2 s)" in text


def test_hub_with_a_missing_plan_or_bad_flags_says_what_is_wrong(tmp_path, port):
    with reaped() as procs:
        procs.append(spawn([*HUB, "serve", str(tmp_path / "nope.npz"), "--show", "x", "--listen", endpoint(port)],
                           tmp_path / "h1.log"))
        procs.append(spawn([*HUB, "serve", "builtin:grid", "--show", "a/b", "--listen", endpoint(port)],
                           tmp_path / "h2.log"))
        procs.append(spawn([*AGENT, "--ids", "5-2", "--show", "x"], tmp_path / "a.log"))
        assert [finish(p, 60) for p in procs] == [2, 2, 2]
    assert "hub: error: " in _out(tmp_path / "h1.log") and "nope.npz" in _out(tmp_path / "h1.log")
    assert "hub: error: --show: show name 'a/b'" in _out(tmp_path / "h2.log")
    assert "agent: error: --ids '5-2': range '5-2' runs backwards" in _out(tmp_path / "a.log")


def test_join_timeout_names_the_missing_and_sigterm_ends_agents_cleanly(tmp_path, port, grid25):
    with reaped() as procs:
        hub = spawn([*HUB, "serve", str(grid25), "--show", "jt", "--listen", endpoint(port), "--duration", "30",
                     "--join-timeout", "3"], tmp_path / "hub.log")
        agent = spawn([*AGENT, "--ids", "0-9,12", "--show", "jt", "--connect", endpoint(port), "--wait", "15",
                       "--report", str(tmp_path / "r.json")], tmp_path / "a.log")
        procs += [hub, agent]
        wait_for_text(tmp_path / "hub.log", "join timeout", 20)
        time.sleep(1.0)
        agent.send_signal(signal.SIGTERM)
        assert finish(agent, 15) == 0
        hub.send_signal(signal.SIGTERM)
        assert finish(hub, 15) == 0
    hub_text = _out(tmp_path / "hub.log")
    assert "join timeout after 3 s: 11 of 25 FLSs joined; missing 10-11,13-24" in hub_text
    assert "agent: 11 FLS(s) ended by signal" in _out(tmp_path / "a.log")
    assert read_report(tmp_path / "r.json")["sent"] > 0  # it did fly before the signal
    assert "Traceback" not in hub_text + _out(tmp_path / "a.log")
