"""`hub plan --max-error-pct`: the tracking range comes from the sensing model, and the plan records it."""

import pytest

from orchestrator.cli import main
from planner.plan_file import load_plan
from sensing.ranges import derive_range


def test_plan_uses_the_range_the_paper_curve_gives_for_the_wide_lens_at_115_percent(tmp_path, capsys):
    out = tmp_path / "chess.plan"
    assert main(["plan", "builtin:chess", "-o", str(out), "--lens", "wide", "--marker-mm", "4.7",
                 "--max-error-pct", "1.15", "--error-model", "paper"]) == 0
    tmin, tmax = derive_range("wide", 4.7, 1.15, "paper")
    plan = load_plan(out)
    assert (plan.sensor.tmin_m, plan.sensor.tmax_m, plan.sensor.error_pct) == (tmin, tmax, 1.15)
    assert 0.045 < tmin < tmax < 0.08  # the authors' curve: about 5-7 cm
    assert f"{1000 * tmin:.1f}–{1000 * tmax:.1f} mm" in capsys.readouterr().out


def test_a_range_and_an_error_bound_together_are_refused(tmp_path, capsys):
    out = tmp_path / "chess.plan"
    assert main(["plan", "builtin:chess", "-o", str(out), "--range", "0.06", "0.08", "--max-error-pct", "1.15"]) == 2
    assert "either --range or --max-error-pct" in capsys.readouterr().err
    assert not out.exists()


def test_a_marker_too_small_for_any_range_is_a_clear_error(tmp_path, capsys):
    assert main(["plan", "builtin:chess", "-o", str(tmp_path / "p"), "--max-error-pct", "1.15",
                 "--marker-mm", "0.5", "--error-model", "paper"]) == 2
    assert "no range keeps the error within 1.15 % for a 0.5 mm marker" in capsys.readouterr().err
    assert not (tmp_path / "p").exists()


@pytest.mark.parametrize("value", ["-1", "0"])
def test_a_non_positive_error_bound_is_refused(tmp_path, capsys, value):
    assert main(["plan", "builtin:chess", "-o", str(tmp_path / "p"), "--max-error-pct", value]) == 2
    assert "expected a positive number" in capsys.readouterr().err
