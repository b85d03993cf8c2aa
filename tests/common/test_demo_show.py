"""The README's first command: a whole show on one machine, from a built-in shape to metrics and plots."""

import json

from orchestrator.cli import main
from orchestrator.demo import swarm_ranges
from swarical.mcap_log import read_messages


def test_swarm_ranges_cover_every_swarm_once_in_contiguous_runs_of_about_equal_size():
    assert swarm_ranges([106, 47, 54, 27, 61], 2) == ["0-1", "2-4"]
    assert swarm_ranges([10, 10], 5) == ["0-0", "1-1"]  # never more processes than swarms
    assert swarm_ranges([5], 3) == ["0-0"]
    runs = swarm_ranges([50] * 28, 4)
    covered = [s for r in runs for s in range(int(r.split("-")[0]), int(r.split("-")[1]) + 1)]
    assert covered == list(range(28)) and len(runs) == 4


def test_demo_flies_the_builtin_chess_piece_and_localizes(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "-o", str(out), "--duration", "20", "--agents", "2"]) == 0
    metrics = json.loads((out / "report" / "metrics.json").read_text())
    worst = max(hd for hd in metrics["series"]["hd_mm"] if hd is not None)
    # a real-time show on shared cores is not repeatable to the millimetre: ask for an order of magnitude at least
    assert worst > 100.0 and metrics["final"]["hd_mm"] < worst / 10
    keys = {m.key.split("/")[2] for m in read_messages(out / "run.mcap")}
    assert {"swarm", "status", "world", "control", "alive"} <= keys
    assert sum(metrics["messages"].values()) > 1000
    for png in ("hd_cd.png", "distance.png"):
        assert (out / "report" / png).stat().st_size > 10_000
    said = capsys.readouterr().out
    assert "final HD" in said
    summary = said.strip().splitlines()[-1]
    for folder in ("plan-report", "logs"):
        assert str(out / folder) in summary and (out / folder).is_dir() and any((out / folder).iterdir()), folder
