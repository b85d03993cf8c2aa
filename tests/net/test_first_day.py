"""A newcomer's first day over real Zenoh: a plan file of any name serves, and a recording whose folder vanished
during the show is reported in one line at once (no traceback, no hang)."""

from __future__ import annotations

import shutil
import signal
import time

from net_helpers import HUB, endpoint, finish, reaped, spawn, wait_for_text


def test_a_recording_whose_folder_vanished_is_reported_at_once_in_one_line(tmp_path, port, grid25):
    folder = tmp_path / "runs"
    folder.mkdir()
    with reaped() as procs:
        hub = spawn([*HUB, "serve", str(grid25), "--show", "lost", "--listen", endpoint(port), "--record",
                     str(folder / "r.mcap"), "--join-timeout", "60"], tmp_path / "hub.log")
        procs.append(hub)
        wait_for_text(tmp_path / "hub.log", "waiting for 25 FLS(s)", 30)
        shutil.rmtree(folder)
        hub.send_signal(signal.SIGTERM)
        started = time.monotonic()
        assert finish(hub, 40) == 1
        took = time.monotonic() - started
    text = (tmp_path / "hub.log").read_text()
    assert took < 10, f"took {took:.1f} s to exit after SIGTERM"
    assert "Traceback" not in text and "join timeout" not in text, text
    assert text.rstrip().splitlines()[-1].startswith(
        f"hub: error: {folder / 'r.mcap'}: the recording was lost (its folder {folder} disappeared during the show)")


def test_serve_recognises_a_plan_file_by_content_whatever_its_name(tmp_path, port, grid25):
    named = tmp_path / "my.plan"
    shutil.copy(grid25, named)
    with reaped() as procs:
        hub = spawn([*HUB, "serve", str(named), "--show", "named", "--listen", endpoint(port), "--join-timeout", "0",
                     "--duration", "0", "--expect", "0"], tmp_path / "hub.log")
        procs.append(hub)
        assert finish(hub, 60) == 0
        not_a_plan = tmp_path / "points.npz"
        not_a_plan.write_bytes(b"PK\x03\x04 not a plan")
        bad = spawn([*HUB, "serve", str(not_a_plan), "--show", "bad", "--listen", endpoint(port)], tmp_path / "b.log")
        procs.append(bad)
        assert finish(bad, 60) == 2
    assert "deployed: 0 FLS(s)" in (tmp_path / "hub.log").read_text()
    said = (tmp_path / "b.log").read_text().strip()
    assert said.startswith(f"hub: error: {not_a_plan}") and len(said.splitlines()) == 1, said


def test_hub_record_says_in_one_line_that_its_recording_was_lost(tmp_path, port):
    folder = tmp_path / "runs"
    folder.mkdir()
    with reaped() as procs:
        procs.append(spawn([*HUB, "router", "--listen", endpoint(port)], tmp_path / "router.log"))
        recorder = spawn([*HUB, "record", "-o", str(folder / "r.mcap"), "--show", "gone", "--connect", endpoint(port),
                          "--wait", "20", "--duration", "4"], tmp_path / "record.log")
        procs.append(recorder)
        wait_for_text(tmp_path / "record.log", "hub: recording", 30)
        shutil.rmtree(folder)
        assert finish(recorder, 40) == 1
    text = (tmp_path / "record.log").read_text()
    assert "Traceback" not in text, text
    assert text.rstrip().splitlines()[-1].startswith(
        f"hub: error: {folder / 'r.mcap'}: the recording was lost (its folder {folder} disappeared during the show)")
