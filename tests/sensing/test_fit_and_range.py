import json

import numpy as np
import pytest

from sensing.cameras import CAMERAS
from sensing.error_models import CameraVisibility, MarkerSensor, default_params, make_sensor
from sensing.fit import fit_params, save_fitted
from sensing.ranges import derive_range
from sensing.sweep import SweepRow
from swarical.errors import UserError

WIDE = CAMERAS["wide"]


def _rows_drawn_from(truth: CameraVisibility, rng: np.random.Generator, per_group: int = 60) -> list[SweepRow]:
    """A sweep as the model itself would produce it, to check that fitting gives the model back."""
    rows, sample = [], 0
    for marker_mm in (2.3, 3.5, 4.7, 10.4):
        vis = CameraVisibility(truth.camera, marker_mm / 1000, truth.params)
        for distance_mm in (35, 40, 42, 44, 46, 48, 50, 60, 80, 100, 150, 200, 260, 300, 350):
            err = vis.errors(np.array([distance_mm / 1000]))
            for _ in range(per_group):
                base = {"sample": sample, "refinement": "subpix", "marker_mm": marker_mm, "distance_mm": distance_mm,
                        "true_range_mm": distance_mm, "depth_mm": distance_mm, "side_px": float(err.side_px[0])}
                sample += 1
                if rng.random() >= err.detection[0]:
                    rows.append(SweepRow(detected=False, **base))
                    continue
                lat = rng.normal(0, err.lateral_sd_m[0], 2) * 1000
                tilt = rng.normal(0, err.tilt_sd_deg[0], 2)
                rows.append(SweepRow(detected=True, error_pct=rng.normal(err.range_mean_pct[0], err.range_sd_pct[0]),
                                     lateral_x_mm=lat[0], lateral_y_mm=lat[1], tilt_x_deg=tilt[0], tilt_y_deg=tilt[1],
                                     yaw_deg=rng.normal(0, err.yaw_sd_deg[0]), **base))
    return rows


def test_fitting_a_sweep_drawn_from_the_model_gives_the_model_back():
    truth = CameraVisibility(WIDE, 0.0047, default_params(WIDE))
    params = fit_params(_rows_drawn_from(truth, np.random.default_rng(3)), WIDE)
    fitted = CameraVisibility(WIDE, 0.0047, params)
    z = np.array([0.06, 0.1, 0.2])
    a, b = truth.errors(z), fitted.errors(z)
    assert b.range_mean_pct == pytest.approx(a.range_mean_pct, rel=0.1, abs=0.02)
    assert b.range_sd_pct == pytest.approx(a.range_sd_pct, rel=0.15)
    assert b.lateral_sd_m == pytest.approx(a.lateral_sd_m, rel=0.15)
    assert b.tilt_sd_deg == pytest.approx(a.tilt_sd_deg, rel=0.15)
    assert b.yaw_sd_deg == pytest.approx(a.yaw_sd_deg, rel=0.15)
    assert params.min_side_px == pytest.approx(13.5, abs=0.5)
    assert params.near_z50_m == pytest.approx(0.0463, abs=0.001)


def test_fitted_model_file_loads_by_path_and_measures(tmp_path):
    truth = CameraVisibility(WIDE, 0.0047, default_params(WIDE))
    params = fit_params(_rows_drawn_from(truth, np.random.default_rng(4), per_group=20), WIDE)
    path = tmp_path / "mine.json"
    save_fitted(path, params, "wide", "subpix", seed=4, images=0)
    assert json.loads(path.read_text())["params"]["min_side_px"] == params.min_side_px
    sensor = make_sensor(f"fitted:{path}")
    assert isinstance(sensor, MarkerSensor) and sensor.visibility.params == params
    measured, visible = sensor.measure(np.array([[0.07, 0, 0]]), "side", np.random.default_rng(0))
    assert visible[0] and abs(np.linalg.norm(measured[0]) / 0.07 - 1) < 0.02


def test_shipped_fitted_model_loads_by_name():
    sensor = make_sensor("fitted:wide")
    assert sensor.visibility.camera.name == "wide"
    assert sensor.visibility.params.source.startswith("fitted")


def test_bad_fitted_files_are_user_errors(tmp_path):
    (tmp_path / "bad.json").write_text('{"camera": "wide"}')
    (tmp_path / "odd.json").write_text('{"camera": "wide", "params": {"frobnicate": 1}}')
    for name in ("bad", "odd"):
        with pytest.raises(UserError, match=name):
            make_sensor(f"fitted:{tmp_path / name}.json")


def test_wide_lens_range_for_1_15_percent_keeps_the_error_and_detection():
    tmin, tmax = derive_range("wide", 4.7, 1.15)
    vis = make_sensor("model").visibility
    inside = vis.errors(np.linspace(tmin, tmax, 50))
    assert np.all(np.abs(inside.range_mean_pct) <= 1.15) and np.all(inside.detection >= 0.99)
    assert vis.errors(np.array([tmax + 0.0002])).range_mean_pct[0] > 1.15
    assert vis.errors(np.array([tmin - 0.0002])).detection[0] < 0.99
    assert 0.045 < tmin < 0.06 < 0.08 < tmax < 0.2


def test_paper_curve_gives_the_papers_narrower_range():
    tmin, tmax = derive_range("wide", 4.7, 1.15, "paper")
    assert tmin == pytest.approx(0.0528, abs=0.0005)
    assert tmax == pytest.approx(0.0704, abs=0.0005)
    assert derive_range("wide", 4.7, 1.15, "model", spread_sigmas=2.0)[1] < derive_range("wide", 4.7, 1.15)[1]


@pytest.mark.parametrize(("args", "match"), [(("wide", 4.7, 0.0), "tolerated"), (("wide", 4.7, 0.01), "no range"),
                                              (("wide", 4.7, 1.15, "reference"), "distance-dependent")])
def test_impossible_ranges_are_user_errors(args, match):
    with pytest.raises(UserError, match=match):
        derive_range(*args)
