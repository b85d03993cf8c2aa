"""Flight logs of a simulation: writing one changes nothing in the run, and re-driving it through fresh cores gives
the same answers, while a changed core option does not."""

import json

from golden_runs import stream_digest
from sim_helpers import two_swarm_plan

from agent.config import CoreConfig
from agent.events import TimerFired
from agent.runtime.flight_log import FlightHeader, FlightLog, read_flight_records
from orchestrator.assignments import assignment_for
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
    records = list(read_flight_records(logs))
    fids = sorted(fid for fid, _k, item in records if isinstance(item, FlightHeader))
    steps = [item for _fid, _k, item in records if not isinstance(item, FlightHeader)]
    assert fids == list(range(len(fids))) and len(fids) >= 16
    kinds = {step[0][0] for step in steps}
    assert {"started", "landed", "timer", "frame", "message"} <= kinds
    same = _redrive(logs, capsys)
    assert same["differing"] == 0 and same["events"] == len(steps)
    changed = _redrive(logs, capsys, "--core", "derive_edges=false", "--core", "settled_deadband_m=0")
    assert changed["differing"] > 0 and changed["first_difference"]["fls"] in fids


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


def test_flight_records_of_several_processes_stream_merged_in_time_each_flss_in_its_order(tmp_path):
    """`read_flight_records` (what the redrive streams): the headers first, then every input in time order across
    the files, each file's in the order it was written, and only the FLSs asked for."""
    plan = two_swarm_plan(8)
    config = CoreConfig()
    logs = {"a": (0, [0.1, 0.3, 0.3, 0.5]), "b": (9, [0.2, 0.3, 0.4])}
    for name, (fid, times) in logs.items():
        log = FlightLog(tmp_path / f"{name}.mcap")
        log.header(assignment_for(plan, fid), config)
        for k, t in enumerate(times):
            log.record(fid, TimerFired(t, f"tick {k}"), [])
        log.close()
    records = list(read_flight_records(tmp_path))
    assert records[:2] == [(0, 0, FlightHeader(assignment_for(plan, 0), config)),
                           (9, 1, FlightHeader(assignment_for(plan, 9), config))]
    steps = [(fid, k, item[0][1], item[0][2]) for fid, k, item in records[2:]]
    assert steps == [(0, 0, 0.1, "tick 0"), (9, 1, 0.2, "tick 0"), (0, 0, 0.3, "tick 1"), (0, 0, 0.3, "tick 2"),
                     (9, 1, 0.3, "tick 1"), (9, 1, 0.4, "tick 2"), (0, 0, 0.5, "tick 3")]
    assert [fid for fid, _k, _item in read_flight_records(tmp_path, {9})] == [9] * 4
