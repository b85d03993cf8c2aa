"""The simulator end to end through the CLI: it converges, it is deterministic, it survives loss, it logs the one
MCAP layout that metrics read."""

import json

import pytest

from agent.protocol import decode
from orchestrator.cli import main
from orchestrator.mcap_log import read_manifest, read_messages


def _simulate(plan, out, *extra):
    assert main(["simulate", str(plan), "-o", str(out), "--quiet", *extra]) == 0


def _metrics(log, capsys, *extra):
    capsys.readouterr()
    assert main(["metrics", str(log), "--json", *extra]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("technique", ["isr", "hc"])
def test_default_converges_below_a_millimetre_with_independent_errors_from_one_dispatcher(
        tiny_plan_file, tmp_path, capsys, technique):
    log = tmp_path / "run.mcap"
    _simulate(tiny_plan_file, log, "--technique", technique, "--duration", "30", "--seed", "3")
    m = _metrics(log, capsys)
    assert m["final"]["hd_mm"] < 1.0
    assert m["series"]["hd_mm"][8] > 10.0  # 2 s in, the deployment error is still there
    assert m["convergence_s"] is not None and m["convergence_s"] < 30
    assert set(m) >= {"final", "series", "convergence_s", "distance_m", "messages"}
    assert m["messages"]["pose"] > 0 and m["messages"]["world"] > 0 and m["malformed"] == 0
    assert m["distance_m"]["min"] >= 1.0  # every FLS flew from the origin to about 1 m up


def test_same_seed_gives_identical_files_and_series_and_another_seed_does_not(tiny_plan_file, tmp_path, capsys):
    a, b, c = tmp_path / "a.mcap", tmp_path / "b.mcap", tmp_path / "c.mcap"
    for path, seed in ((a, "5"), (b, "5"), (c, "6")):
        _simulate(tiny_plan_file, path, "--duration", "8", "--seed", seed)
    assert a.read_bytes() == b.read_bytes()
    assert a.read_bytes() != c.read_bytes()
    assert _metrics(a, capsys)["series"] == _metrics(b, capsys)["series"]
    assert read_manifest(a)["seed"] == "5" and len(read_manifest(a)["plan_digest"]) == 64


def test_every_logged_message_decodes_and_sits_on_its_own_key(tiny_plan_file, tmp_path):
    log = tmp_path / "run.mcap"
    _simulate(tiny_plan_file, log, "--duration", "5", "--show", "demo")
    kinds = set()
    for logged in read_messages(log):
        message = decode(logged.payload)
        kinds.add(message.KIND)
        assert logged.key.startswith("swarical/demo/") and logged.log_ns >= logged.publish_ns
        if message.KIND in ("pose", "status", "world"):
            assert logged.key.endswith(f"/{message.src}")
    assert {"pose", "world", "status", "follow", "notify"} <= kinds


def test_message_loss_and_latency_slow_it_down_but_break_nothing(tiny_plan_file, tmp_path, capsys):
    log = tmp_path / "lossy.mcap"
    _simulate(tiny_plan_file, log, "--duration", "20", "--loss", "0.3", "--latency", "0.02")
    m = _metrics(log, capsys)
    assert m["final"]["hd_mm"] < 50.0


@pytest.mark.parametrize("technique", ["isr", "hc", "rsf"])
def test_reference_mode_runs_every_technique(tiny_plan_file, tmp_path, capsys, technique):
    log = tmp_path / "ref.mcap"
    _simulate(tiny_plan_file, log, "--reference-mode", "--sensor", "reference", "--technique", technique,
              "--duration", "10")
    assert _metrics(log, capsys)["final"]["hd_mm"] is not None


def test_bad_input_is_one_line_and_exit_2(tiny_plan_file, tmp_path, capsys):
    assert main(["simulate", str(tmp_path / "missing.npz"), "-o", str(tmp_path / "x.mcap")]) == 2
    assert main(["simulate", str(tiny_plan_file), "-o", str(tmp_path / "x.mcap"), "--loss", "1.5"]) == 2
    (tmp_path / "junk.mcap").write_bytes(b"not an mcap")
    assert main(["metrics", str(tmp_path / "junk.mcap")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all(line.startswith("hub: error: ") for line in err)
    assert not (tmp_path / "x.mcap").exists()


def test_report_writes_the_plots(tiny_plan_file, tmp_path, capsys):
    a, b = tmp_path / "isr.mcap", tmp_path / "rsf.mcap"
    _simulate(tiny_plan_file, a, "--duration", "5")
    _simulate(tiny_plan_file, b, "--duration", "5", "--technique", "rsf")
    assert main(["report", str(a), str(b), "-o", str(tmp_path / "rep")]) == 0
    names = sorted(p.name for p in (tmp_path / "rep").iterdir())
    assert names == ["distance.png", "hd_cd.png", "snapshot_0.png", "snapshot_1.png"]


def test_hub_help_lists_the_simulator_commands(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--help"])
    assert stop.value.code == 0
    out = capsys.readouterr().out
    assert all(name in out for name in ("simulate", "metrics", "estimate-hd", "report"))
