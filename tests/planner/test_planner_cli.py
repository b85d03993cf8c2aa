"""`hub plan` and `hub inspect` through the real command line: outputs, the inspect keys, one-line errors, exit 2."""

from __future__ import annotations

import json

import numpy as np
import pytest
from planner_testdata import DATA, REFERENCE_ARGS, reference_txt

from orchestrator.cli import main

INSPECT_KEYS = {"fls", "illuminating", "dark", "swarms", "swarm_tree_depth", "cameras", "fls_tree_link_m",
                "swarm_tree_link_m", "links_over_tmax", "links_under_tmin", "swarm_size"}


def inspect_json(path, capsys) -> dict:
    capsys.readouterr()
    assert main(["inspect", str(path), "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_reference_plan_command_of_the_issue_works_and_inspect_reports_it(tmp_path, capsys):
    out = tmp_path / "sk.plan"
    assert main(["plan", str(reference_txt(50)), "-o", str(out), *REFERENCE_ARGS]) == 0
    stats = inspect_json(out, capsys)
    assert stats.keys() >= INSPECT_KEYS
    assert (stats["fls"], stats["illuminating"], stats["dark"], stats["swarms"]) == (1412, 1372, 40, 28)
    assert stats["cameras"] == {"top": 142, "side": 1137, "bottom": 133}
    assert stats["swarm_tree_depth"] == 12
    assert stats["links_over_tmax"] == 0
    assert stats["swarm_size"] == {"min": 16, "median": 52.5, "max": 67}
    for key in ("fls_tree_link_m", "swarm_tree_link_m"):
        assert set(stats[key]) == {"min", "median", "max"} and stats[key]["max"] <= 0.0782


def test_raw_skateboard_with_our_rules_has_28_swarms_and_every_link_within_tmax(tmp_path, capsys):
    out, report = tmp_path / "raw.plan", tmp_path / "report"
    cloud = DATA / "pointclouds" / "skateboard_1372.xyz"
    assert main(["plan", str(cloud), "--axes", "zxy", "--scale", "3.4", "--group", "50", "-o", str(out),
                 "--report", str(report)]) == 0
    stats = inspect_json(out, capsys)
    assert stats["swarms"] == 28 and stats["illuminating"] == 1372
    assert stats["links_over_tmax"] == 0
    assert stats["fls_tree_link_m"]["max"] <= 0.08 and stats["swarm_tree_link_m"]["max"] <= 0.08
    assert sum(stats["cameras"].values()) == stats["fls"]
    assert {p.name for p in report.iterdir()} == {"stats.json", "swarm_size.png", "link_length.png", "branching.png",
                                                 "cameras.png", "nn_spacing.png", "plan_3d.png"}
    assert json.loads((report / "stats.json").read_text())["digest"] == stats["digest"]


def test_builtin_chess_plans_by_default_and_exports_the_reference_format(tmp_path, capsys):
    out, txt = tmp_path / "chess.plan", tmp_path / "chess.txt"
    assert main(["plan", "builtin:chess", "-o", str(out), "--export-reference", str(txt)]) == 0
    stats = inspect_json(out, capsys)
    assert stats["links_over_tmax"] == 0 and stats["nn_spacing_m"]["in_range"] >= 0.99
    assert {p.name for p in tmp_path.iterdir()} == {"chess.plan", "chess.txt", "chess_localizer.json",
                                                   "chess_intra_localizer.json"}
    table = np.loadtxt(txt, delimiter=",")
    assert table.shape == (stats["fls"], 5)


def _write(path, text):
    path.write_text(text)
    return path


@pytest.mark.parametrize(("make_input", "extra", "message"), [
    (lambda d: d / "missing.obj", [], "no such file"),
    (lambda d: _write(d / "shape.obj", "this is not a mesh\x00\x01"), [], "not a mesh"),
    (lambda d: _write(d / "shape.stl", "solid x\n facet garbage\n"), [], "not a mesh"),
    (lambda d: _write(d / "notes.docx", "hello"), [], "not a mesh or point cloud"),
    (lambda d: _write(d / "empty.obj", "# nothing\n"), [], "empty"),
    (lambda d: _write(d / "flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n"), [], "zero surface area"),
    (lambda d: _write(d / "nan.xyz", "0 0 0\n1 nan 0\n"), [], "NaN"),
    (lambda d: "builtin:chess", ["--group", "0"], "--group must be ≥ 1"),
    (lambda d: "builtin:chess", ["--range", "0.08", "0.06"], "TMIN < TMAX"),
    (lambda d: "builtin:chess", ["--range", "0.07", "0.07"], "TMIN < TMAX"),
    (lambda d: "builtin:nothing", [], "unknown built-in shape"),
    (lambda d: _write(d / "cloud.xyz", "0 0 0\n1 1 1\n"), ["--axes", "zzy"], "permutation of xyz"),
])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys, make_input, extra, message):
    inputs = tmp_path / "in"
    inputs.mkdir()
    source = make_input(inputs)
    out_dir = tmp_path / "out"
    code = main(["plan", str(source), "-o", str(out_dir / "x.plan"), "--report", str(out_dir / "r"), *extra])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("hub: error: ") and message in err
    assert not out_dir.exists() or not any(out_dir.rglob("*"))


def test_damaged_plan_file_exits_2_with_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.plan"
    bad.write_bytes(b"PK\x03\x04 definitely not a plan")
    assert main(["inspect", str(bad), "--json"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "bad.plan: not a swarical plan file" in err


def test_reference_txt_without_its_json_companions_is_named(tmp_path, capsys):
    txt = tmp_path / "lonely.txt"
    txt.write_text(reference_txt(50).read_text())
    assert main(["plan", str(txt), "-o", str(tmp_path / "x.plan"), *REFERENCE_ARGS]) == 2
    err = capsys.readouterr().err
    assert "lonely_intra_localizer.json: missing" in err
    assert not (tmp_path / "x.plan").exists()
