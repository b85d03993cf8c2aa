"""The paper's estimated-HD column (supplementary table) from the reference plans with their dark FLSs."""

import math

import pytest
from sim_helpers import reference_plan

from orchestrator.cli import main
from orchestrator.shrink_model import estimated_hd_m
from planner.plan_file import save_plan

PAPER = [("chess_100_50_spanning_2", 0.023, 0.0598, 0.0805, 8.58),
         ("chess_408_50_spanning_2", 0.034, 0.0612, 0.0782, 9.05),
         ("palm_725_50_spanning_2", 0.034, 0.0612, 0.0782, 24.73),
         ("dragon_1147_50_spanning_2", 0.034, 0.0612, 0.0782, 23.66),
         ("skateboard_1372_50_spanning_2", 0.034, 0.0612, 0.0782, 19.32)]


@pytest.mark.parametrize(("name", "scale", "tmin", "tmax", "paper_mm"), PAPER)
def test_shrink_model_reproduces_the_papers_estimated_hd(name, scale, tmin, tmax, paper_mm):
    hd_mm = estimated_hd_m(reference_plan(name, scale, tmin, tmax).positions, 1.15) * 1e3
    assert math.floor(hd_mm * 100) / 100 == pytest.approx(paper_mm, abs=1e-9)  # the paper truncates


def test_estimate_hd_command_prints_json_and_rejects_a_bad_percentage(tmp_path, capsys):
    path = tmp_path / "skate.npz"
    save_plan(reference_plan(*PAPER[-1][:4]), path)
    assert main(["estimate-hd", str(path), "--error-pct", "1.15", "--json"]) == 0
    assert '"hd_mm": 19.32' in capsys.readouterr().out
    assert main(["estimate-hd", str(path), "--error-pct", "-3"]) == 2
    assert "--error-pct -3.0" in capsys.readouterr().err
