"""Failure injection in the simulator: failed FLSs stop and go dark, the metrics show their holes, the rest holds.

On a 121-FLS grid (3 swarms), 10 virtual seconds, exact sensor: FLSs 10-14 fail at 4 s. Claims: the log names them
(`Fault` records, `hub metrics` counts 5 failed); nothing of theirs is logged after 4 s; the lit shape's HD shows the
hole (much worse than the failure-free run) while the survivors' HD to their own targets stays close to it; a seeded
`--fail FRACTION@T` picks the same FLSs for the same seed; bad values are one-line errors with exit code 2.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from agent.protocol import decode
from orchestrator.cli import main as hub_main
from orchestrator.fault_injection import fraction_failure, ids_failure
from swarical.mcap_log import read_messages

REPO = Path(__file__).resolve().parents[2]
HUB = [sys.executable, "-m", "orchestrator.cli"]
FAILED = set(range(10, 15))
AT_S = 4.0


def _hub(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([*HUB, *args], cwd=REPO, capture_output=True, text=True, timeout=120)


@pytest.fixture(scope="module")
def grid(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("plans") / "grid121.npz"
    # the swarm-tree of before session 18: the restart below was found, and its FOLLOW after 7 s measured, on it
    assert _hub("plan", "builtin:grid", "--size", "0.7", "--swarm-tree", "mst", "-o", str(path)).returncode == 0
    return path


def _simulate(plan: Path, out: Path, *extra: str) -> dict:
    assert _hub("simulate", str(plan), "-o", str(out), "--duration", "10", "--quiet", *extra).returncode == 0
    return json.loads(_hub("metrics", str(out), "--json").stdout)


def test_failed_flss_go_dark_and_leave_holes_while_the_rest_holds(grid, tmp_path):
    clean = _simulate(grid, tmp_path / "clean.mcap")
    faulty = _simulate(grid, tmp_path / "faulty.mcap", "--fail-ids", f"10-14@{AT_S:g}")
    assert clean["failed"] == 0 and faulty["failed"] == len(FAILED) and set(faulty["failed_fids"]) == FAILED
    late = {decode(m.payload).src for m in read_messages(tmp_path / "faulty.mcap")
            if "/fault/" not in m.key and m.publish_ns > AT_S * 1e9}
    assert not late & FAILED, "a failed FLS still published"
    assert faulty["final"]["hd_mm"] > 10 * clean["final"]["hd_mm"] + 10, "the hole does not show"
    assert faulty["survivors_hd_mm"] <= 2 * clean["final"]["hd_mm"] + 1.0, faulty["survivors_hd_mm"]


def test_fraction_failure_is_seeded_and_bad_values_are_user_errors(grid, tmp_path, capsys):
    first = fraction_failure("0.05@3", 121, 0)
    assert first[0] == 3.0 and len(first[1]) == round(0.05 * 121) and first == fraction_failure("0.05@3", 121, 0)
    assert fraction_failure("0.05@3", 121, 1) != first
    assert ids_failure("3,10-12@20", 121) == (20.0, (3, 10, 11, 12))
    for flag, value, says in (("--fail", "1.5@3", "not a fraction"), ("--fail", "0.1", "WHAT@T"),
                              ("--fail-ids", "500@3", "FLS 500 is not in the plan")):
        code = hub_main(["simulate", str(grid), "-o", str(tmp_path / "x.mcap"), flag, value])
        err = capsys.readouterr().err
        assert code == 2 and says in err and len(err.strip().splitlines()) == 1, err


def test_an_fls_back_in_a_new_core_is_heard_by_its_swarm_again(grid, tmp_path):
    """FLS 45 (swarm 1) fails at 3 s and comes back at 4 s as a restarted process would, a new core whose message
    numbers begin at 1 again. Its swarm-mates see its pose count go back and take its new poses (before, they took
    them for stale copies until its numbers passed the old ones, so swarm 1's primary, 39, waiting to hear it, sent no
    FOLLOW after 7 s and the grid converged at 9.75 s instead of 7.5 s)."""
    back = _simulate(grid, tmp_path / "back.mcap", "--fail-ids", "45@3", "--back-ids", "45@4")
    follows = [m for m in read_messages(tmp_path / "back.mcap") if "/follow" in m.key and m.publish_ns > 7e9]
    assert any(decode(m.payload).src == 39 for m in follows)
    assert back["failed"] == 0 and back["final"]["hd_mm"] < 0.5, back["final"]
