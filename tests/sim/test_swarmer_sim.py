"""SwarMer on the simulator's kernel: a 6×6 grid converges, out-of-sight partners never merge, the log is on SwarMer's
keys, and `hub compare` writes its table and figure (issue 9)."""

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from agent import keys
from agent.protocol import SwarmerMessage, decode
from agent.show_config import ShowConfig
from orchestrator.cli import main
from orchestrator.compare import run_one
from orchestrator.simulate import SimConfig, Simulation
from planner.plan_file import save_plan
from swarical.mcap_log import read_messages

GRID = Path(__file__).resolve().parents[2] / "bench" / "shapes" / "grid_36_7cm.xyz"


@pytest.fixture(scope="module")
def grid():
    from planner.pipeline import PlanRequest, plan_from_input

    return plan_from_input(PlanRequest(input=str(GRID), scale=1.0, group=9)).plan


@pytest.fixture(scope="module")
def grid_file(grid, tmp_path_factory):
    path = tmp_path_factory.mktemp("plans") / "grid36.npz"
    save_plan(grid, path)
    return path


def _simulate(plan, seed: int, duration: float, sight: float | None = None) -> Simulation:
    show = ShowConfig(technique="swarmer", lens=plan.sensor.camera, seed=seed, sight_m=sight)
    sim = Simulation(plan, show.core_config(), show.world(), SimConfig(duration_s=duration, seed=seed), None)
    sim.run()
    return sim


def test_the_grid_converges_below_a_hundredth_of_a_cell_with_the_exact_sensor(grid):
    r = run_one(grid, "swarmer", "none", seed=1, duration_s=20.0)
    assert r.hd_m[8] > 1e-3  # 2 s in: deployment's error (millimetres to centimetres) is still there
    assert r.final_hd_m < 0.7e-3 and r.time_to(0.7e-3) is not None and r.time_to(0.7e-3) < 20.0
    assert r.messages["swarmer.merge"] > 0 and r.messages["swarmer.thaw"] >= 2
    assert "pose" not in r.messages and "follow" not in r.messages  # the plan's swarms and trees are not used


def test_same_seed_same_run_and_another_seed_another(grid):
    a, b, c = (_simulate(grid, seed, 6.0) for seed in (4, 4, 5))
    assert np.array_equal(a.positions, b.positions) and a.bus.messages == b.bus.messages
    assert not np.array_equal(a.positions, c.positions)


def test_partners_beyond_the_cameras_sight_are_never_merged_with(grid):
    sim = _simulate(grid, 0, 6.0, sight=0.05)  # every neighbour is 7 cm away
    assert all(core.merges == 0 and core.sid == core.fid for core in sim.cores)
    assert sim.swarmer.router.by_kind.get("accept", 0) == 0 and sim.swarmer.router.by_kind["init"] > 0


def test_the_log_holds_swarmer_messages_on_their_own_keys(grid_file, tmp_path):
    log = tmp_path / "run.mcap"
    assert main(["simulate", str(grid_file), "-o", str(log), "--technique", "swarmer", "--duration", "6",
                 "--quiet", "--show", "demo"]) == 0
    whats = set()
    for logged in read_messages(log):
        message = decode(logged.payload)
        assert keys.is_published_on("demo", logged.key, message), logged.key
        if isinstance(message, SwarmerMessage):
            assert logged.key.startswith("swarical/demo/swarmer/")
            whats.add(message.what)
    assert {"init", "accept", "ack", "merge", "fin", "waiting", "thaw"} <= whats


def test_compare_writes_a_row_per_run_and_the_figure(grid_file, tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["compare", str(grid_file), "--techniques", "isr,swarmer", "--duration", "4", "--seeds", "2",
                 "-o", str(out), "--quiet"]) == 0
    rows = list(csv.DictReader((out / "compare.csv").open()))
    assert [(r["technique"], r["seed"]) for r in rows] == [("isr", "0"), ("isr", "1"), ("swarmer", "0"),
                                                           ("swarmer", "1")]
    report = json.loads((out / "compare.json").read_text())
    assert {s["technique"] for s in report["summary"]} == {"isr", "swarmer"} and len(report["series"]) == 4
    assert all(float(r["final_hd_mm"]) > 0 and int(r["messages"]) > 0 for r in rows)
    assert (out / "compare.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_compare_of_a_run_too_short_for_any_fls_to_land_still_writes_its_figure(grid_file, tmp_path):
    out = tmp_path / "short"
    assert main(["compare", str(grid_file), "--techniques", "isr", "--duration", "0.5", "--seeds", "1",
                 "-o", str(out), "--quiet"]) == 0
    (run,) = json.loads((out / "compare.json").read_text())["series"]
    assert all(hd is None for hd in run["hd_mm"])  # (a log axis of nothing was an error)
    assert (out / "compare.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_compare_runs_the_same_sweep_in_parallel_and_takes_simulates_core_and_load_options(grid_file, tmp_path):
    def sweep(name: str, *flags: str) -> tuple[list[dict], dict]:
        out = tmp_path / name
        assert main(["compare", str(grid_file), "--techniques", "isr", "--duration", "4", "--seeds", "2",
                     "-o", str(out), "--quiet", *flags]) == 0
        rows = [{k: v for k, v in r.items() if k != "wall_s"} for r in csv.DictReader((out / "compare.csv").open())]
        return rows, json.loads((out / "compare.json").read_text())

    one, report = sweep("one")
    assert (report["core"], report["hosts"], report["host_cost_s"]) == ([], 1, 0.0)
    assert sweep("two", "--jobs", "2")[0] == one  # the same runs, in the same order
    loaded, report = sweep("loaded", "--hosts", "2", "--host-cost", "0.002", "--core", "tick_s=0.3")
    assert (report["core"], report["hosts"], report["host_cost_s"]) == (["tick_s=0.3"], 2, 0.002)
    assert [r["messages"] for r in loaded] != [r["messages"] for r in one]


@pytest.mark.parametrize("flags", [["--techniques", "isr,nope"], ["--sensor", "perfect"], ["--seeds", "0"],
                                   ["--duration", "-1"], ["--thresholds-mm", "a"], ["--core", "nope=1"],
                                   ["--hosts", "0"], ["--host-cost", "-1"], ["--jobs", "0"],
                                   ["--techniques", "swarmer", "--host-cost", "1e-5"]])
def test_compare_refuses_bad_input_in_one_line(grid_file, tmp_path, capsys, flags):
    assert main(["compare", str(grid_file), "-o", str(tmp_path / "x"), *flags]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("hub: error:") and "\n" not in err


def test_what_swarmer_cannot_do_yet_is_refused_in_one_line(grid_file, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["simulate", str(grid_file), "-o", "run.mcap", "--flight-log", "fl", "--technique", "swarmer"]) == 2
    err = capsys.readouterr().err.strip()
    assert "swarmer" in err and "\n" not in err and not (tmp_path / "run.mcap").exists()
