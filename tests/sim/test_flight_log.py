"""Flight logs of a simulation: writing one changes nothing in the run, and re-driving it through fresh cores gives
the same answers, while a changed core option does not."""

import json

from golden_runs import stream_digest

from agent.runtime.flight_log import read_flight_logs
from orchestrator.cli import main


def _redrive(folder, capsys, *extra):
    capsys.readouterr()
    assert main(["replay", "--redrive", str(folder), "--json", *extra]) == 0
    return json.loads(capsys.readouterr().out)


def test_a_simulations_flight_log_redrives_exactly_and_a_changed_option_shows_where(tiny_plan_file, tmp_path, capsys):
    plain, logged, logs = tmp_path / "plain.mcap", tmp_path / "logged.mcap", tmp_path / "flight"
    common = ["simulate", str(tiny_plan_file), "--duration", "12", "--seed", "4", "--sensor", "model", "--quiet"]
    assert main([*common, "-o", str(plain)]) == 0
    assert main([*common, "-o", str(logged), "--flight-log", str(logs)]) == 0
    assert stream_digest(plain) == stream_digest(logged)  # logging the inputs does not change the show
    flights = dict(read_flight_logs(logs))
    assert sorted(flights) == list(range(len(flights))) and len(flights) >= 16
    kinds = {step[0][0] for f in flights.values() for step in f.steps}
    assert {"started", "landed", "timer", "frame", "message"} <= kinds
    same = _redrive(logs, capsys)
    assert same["differing"] == 0 and same["events"] == sum(len(f.steps) for f in flights.values())
    changed = _redrive(logs, capsys, "--core", "derive_edges=false", "--core", "settled_deadband_m=0")
    assert changed["differing"] > 0 and changed["first_difference"]["fls"] in flights


def test_redrive_names_a_bad_core_option_and_fls_ids_absent_from_the_logs(tiny_plan_file, tmp_path, capsys):
    logs = tmp_path / "flight"
    assert main(["simulate", str(tiny_plan_file), "-o", str(tmp_path / "r.mcap"), "--duration", "2", "--quiet",
                 "--flight-log", str(logs)]) == 0
    capsys.readouterr()
    assert main(["replay", "--redrive", str(logs), "--core", "no_such=1"]) == 2
    assert "no_such" in capsys.readouterr().err
    assert main(["replay", "--redrive", str(logs), "--ids", "900-902"]) == 2
    error = capsys.readouterr().err
    assert "none of the FLSs asked for are in its flight logs" in error and str(logs) in error
