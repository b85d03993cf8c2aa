"""Replay: a recording's metrics and plots recomputed from it alone (`hub replay`), and the recording played back onto
Zenoh (`hub replay --republish`) recorded again, message for message, plan included."""

from __future__ import annotations

import json
import subprocess
from collections import Counter

from net_helpers import HUB, REPO, endpoint, finish, read_report, reaped, spawn, spawn_agents, wait_for_text

from agent.zenoh_config import ZenohFlags, open_session
from swarical.mcap_log import read_messages, read_plan_bytes

SHOW = "replay"


def _content(path) -> tuple[Counter, float]:
    messages = list(read_messages(path))
    span_s = (messages[-1].log_ns - messages[0].log_ns) / 1e9
    # liveliness changes carry no publish time of their own: compare them by key and kind only
    return Counter((m.key, m.payload, 0 if "/alive/" in m.key else m.publish_ns) for m in messages), span_s


def test_republished_recording_is_recorded_again_in_full_at_the_chosen_speed(tmp_path, port, grid25):
    original, again = tmp_path / "original.mcap", tmp_path / "again.mcap"
    with reaped() as procs:
        hub = spawn([*HUB, "serve", str(grid25), "--show", SHOW, "--listen", endpoint(port), "--duration", "4",
                     "--record", str(original)], tmp_path / "hub.log")
        procs += [hub, *spawn_agents(tmp_path, port, SHOW, ("0-24",))]
        assert [finish(p, 60) for p in procs] == [0, 0]
    # metrics and plots again, from the recording alone; its message counts are what the agent says it sent
    replayed = subprocess.run([*HUB, "replay", str(original), "-o", str(tmp_path / "out")], cwd=REPO,
                              capture_output=True, text=True, timeout=120)
    assert replayed.returncode == 0, replayed.stderr
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    sent = read_report(tmp_path / "0-24.json")["sent_by_kind"]
    assert {kind: metrics["messages"].get(kind, 0) for kind in sent} == sent
    assert metrics["final"]["hd_mm"] > 0 and metrics["messages"]["control"] == 2
    assert (tmp_path / "out" / "hd_cd.png").stat().st_size > 1000
    router = open_session(ZenohFlags(mode="router", listen=(endpoint(port),)))
    try:
        with reaped() as procs:
            recorder = spawn([*HUB, "record", "-o", str(again), "--show", SHOW, "--connect", endpoint(port)],
                             tmp_path / "recorder.log")
            procs.append(recorder)
            wait_for_text(tmp_path / "recorder.log", "hub: recording", 20)
            replay = spawn([*HUB, "replay", str(original), "--republish", "--speed", "4", "--connect", endpoint(port)],
                           tmp_path / "replay.log")
            procs.append(replay)
            assert [finish(p, 60) for p in (replay, recorder)] == [0, 0]
    finally:
        router.close()
    before, before_span = _content(original)
    after, after_span = _content(again)
    assert after == before  # same keys, payloads and publish times; the same liveliness changes
    assert read_plan_bytes(again) == read_plan_bytes(original)
    assert before_span / 4 * 0.8 < after_span < before_span / 4 * 1.5
    assert "warning" not in (tmp_path / "recorder.log").read_text()
