"""Flight logs and `hub replay --redrive`: a networked chess show (hub recording, 2 agent processes with
--flight-log, placed by whole swarms, 12 s) re-driven offline through fresh cores answers exactly as the flying cores
did, FLS by FLS and input by input; a changed core option makes the answers differ, and the report says where first."""

from __future__ import annotations

import json
import subprocess

from net_helpers import AGENT, HUB, REPO, endpoint, finish, reaped, spawn, wait_for_text

from agent.id_ranges import parse_ids
from agent.runtime.flight_log import FlightHeader, read_flight_records
from swarical.mcap_log import read_messages

SHOW = "redrive"
SWARMS = ("0-1", "2-4")  # by whole swarms, as a show is best spread (docs/DEPLOY.md): traffic stays in a process


def _redrive(folder, *extra):
    done = subprocess.run([*HUB, "replay", "--redrive", str(folder), "--json", *extra], cwd=REPO, capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def test_a_networked_shows_flight_logs_redrive_to_the_same_answers_and_a_changed_option_differs(tmp_path, port,
                                                                                               chess):
    logs, recording = tmp_path / "flight", tmp_path / "run.mcap"
    with reaped() as procs:
        hub = spawn([*HUB, "serve", str(chess), "--show", SHOW, "--listen", endpoint(port), "--duration", "12",
                     "--record", str(recording)], tmp_path / "hub.log")
        procs.append(hub)
        wait_for_text(tmp_path / "hub.log", "joined 0", 20)
        agents = [spawn([*AGENT, "--swarms", swarms, "--show", SHOW, "--connect", endpoint(port), "--flight-log",
                         str(logs)], tmp_path / f"agent-{swarms}.log") for swarms in SWARMS]
        procs += agents
        assert [finish(p, 150) for p in (hub, *agents)] == [0] * 3
    files = sorted(p.name for p in logs.iterdir())  # one per process, named by its first FLS
    assert len(files) == 2 and all(name.startswith("agent-") and name.endswith(".mcap") for name in files), files
    records = list(read_flight_records(logs))
    assert sorted(fid for fid, _k, item in records if isinstance(item, FlightHeader)) == list(range(295))
    # What the flight logs say the cores published is what the recording holds from them.
    logged_pubs = sum(1 for _fid, _k, item in records if not isinstance(item, FlightHeader)
                      for a in item[1] if a[0] == "publish")
    recorded = sum(1 for m in read_messages(recording) if "/world/" not in m.key and "/alive/" not in m.key
                   and "/control/" not in m.key)
    assert logged_pubs == recorded
    same = _redrive(logs)
    assert same["fls"] == 295 and same["events"] > 10_000 and same["outputs"] > 5_000
    assert same["differing"] == 0 and same["first_difference"] is None
    redriven = "0-29,150-179"  # a few of each process: quicker
    changed = _redrive(logs, "--core", "tick_s=0.4", "--ids", redriven)
    assert changed["fls"] == 60 and changed["differing"] > 0 and changed["fls_differing"] > 0
    first = changed["first_difference"]
    assert first["fls"] in parse_ids(redriven) and any("0.4 s" in a for a in first["redriven"])


def test_redrive_of_a_missing_folder_is_a_one_line_error(tmp_path):
    done = subprocess.run([*HUB, "replay", "--redrive", str(tmp_path / "nothing")], cwd=REPO, capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "no flight logs" in done.stderr
    done = subprocess.run([*HUB, "replay", str(tmp_path / "run.mcap"), "--ids", "3"], cwd=REPO, capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "only with --redrive" in done.stderr
