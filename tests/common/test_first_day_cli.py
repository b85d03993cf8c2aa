"""A newcomer's first day, through the real command lines: each surprise of issue 12 that can come back."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import pytest

from agent.cli import main as agent_main
from orchestrator import report
from orchestrator.cli import main
from orchestrator.commands.plan import density_verdict
from swarical.files import staged_directory


def test_a_bad_argument_value_is_one_line_not_the_usage_block(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["plan", "builtin:grid", "--size", "abc", "-o", str(tmp_path / "x.npz")])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err == "hub plan: error: argument --size: invalid float value: 'abc' (see hub plan --help)"
    assert not (tmp_path / "x.npz").exists()


@pytest.fixture(scope="module")
def one_fls_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("one")
    (d / "one.xyz").write_text("0 0 0.1\n")
    assert main(["plan", str(d / "one.xyz"), "-o", str(d / "one.plan")]) == 0
    assert main(["simulate", str(d / "one.plan"), "-o", str(d / "run.mcap"), "--duration", "2", "--quiet"]) == 0
    return d


def test_one_fls_run_metrics_say_why_there_is_no_convergence(one_fls_run, capsys):
    capsys.readouterr()
    assert main(["metrics", str(one_fls_run / "run.mcap")]) == 0
    line = capsys.readouterr().out
    assert "convergence n/a (no HD: a shape distance needs at least 2 landed FLSs)" in line and "None" not in line


def test_one_fls_run_report_and_replay_write_every_file(one_fls_run, capsys):
    assert main(["report", str(one_fls_run / "run.mcap"), "-o", str(one_fls_run / "rep")]) == 0
    assert sorted(p.name for p in (one_fls_run / "rep").iterdir()) == ["distance.png", "hd_cd.png", "snapshot_0.png"]
    assert main(["replay", str(one_fls_run / "run.mcap"), "-o", str(one_fls_run / "replay")]) == 0
    names = sorted(p.name for p in (one_fls_run / "replay").iterdir())
    assert names == ["distance.png", "hd_cd.png", "metrics.json", "snapshot_0.png"]
    assert json.loads((one_fls_run / "replay" / "metrics.json").read_text())["convergence_s"] is None


def test_a_failure_half_way_leaves_no_output_folder(tmp_path):
    target = tmp_path / "out"
    with pytest.raises(RuntimeError), staged_directory(target) as stage:
        (stage / "metrics.json").write_text("{}")
        raise RuntimeError("a plot failed")
    assert list(tmp_path.iterdir()) == []
    with staged_directory(target) as stage:
        (stage / "a.png").write_bytes(b"x")
    assert [p.name for p in tmp_path.iterdir()] == ["out"] and (target / "a.png").read_bytes() == b"x"


def test_snapshot_has_axis_labels_and_draws_the_ground_truth_on_top(one_fls_run, monkeypatch):
    from orchestrator.metrics import compute_metrics

    figures = []
    monkeypatch.setattr(report, "save_png", lambda fig, path, dpi: figures.append(fig) or path)
    metrics, plan = compute_metrics(str(one_fls_run / "run.mcap"))
    report.write_report([("one", metrics, plan)], one_fls_run / "unused")
    snapshot = figures[-1].axes[0]
    assert (snapshot.get_xlabel(), snapshot.get_ylabel(), snapshot.get_zlabel()) == ("x (m)", "y (m)", "z (m)")
    labels = [c.get_label() for c in snapshot.collections]
    assert labels[-1] == "ground truth (targets)" and len(labels) == 2, labels


def test_an_ascii_stl_with_a_latin1_name_plans(tmp_path):
    v = [(0, 0, 0), (0.3, 0, 0), (0, 0.3, 0), (0, 0, 0.3)]
    lines = [b"solid caf\xe9"]
    for face in ((0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)):
        lines += [b"facet normal 0 0 0", b"outer loop", *(b"vertex %g %g %g" % v[i] for i in face), b"endloop",
                  b"endfacet"]
    (tmp_path / "latin.stl").write_bytes(b"\n".join([*lines, b"endsolid caf\xe9", b""]))
    assert main(["plan", str(tmp_path / "latin.stl"), "-o", str(tmp_path / "latin.plan")]) == 0


def test_output_folders_are_created_as_documented(tmp_path):
    out = tmp_path / "new" / "dir" / "x.npz"
    assert main(["plan", "builtin:grid", "--size", "0.3", "-o", str(out)]) == 0
    assert out.is_file()
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    assert "creates missing output folders" in readme


def test_agent_help_has_one_flag_per_option_and_says_the_default_connect(capsys):
    with pytest.raises(SystemExit):
        agent_main(["--help"])
    text = capsys.readouterr().out
    usage = text.split("\n\n")[0]
    assert "[--reference-mode | --no-reference-mode]" in usage and "--reference " not in usage
    assert "(default: tcp/127.0.0.1:7447 in client mode)" in " ".join(text.split())


@pytest.mark.parametrize(("count", "verdict"), [(50, "under the paper's density bounds 100–200, as expected"),
                                                (150, "within the paper's density bounds 100–200"),
                                                (250, "over the paper's density bounds 100–200")])
def test_the_density_line_says_whether_the_count_matters(count, verdict):
    said = density_verdict(SimpleNamespace(count=count, count_min=100.0, count_max=200.0))
    assert said.startswith(verdict), said
