import numpy as np
import pytest

from sensing.cameras import CAMERAS
from sensing.error_models import (
    CameraVisibility,
    ExactSensor,
    MarkerSensor,
    ReferenceBiasSensor,
    default_params,
    make_sensor,
    reference_error_fraction,
)
from swarical.errors import UserError


def _side(distances_m) -> np.ndarray:
    d = np.asarray(distances_m, dtype=float)
    return np.stack([d, np.zeros_like(d), np.zeros_like(d)], axis=1)


def test_reference_curve_at_7cm_is_the_reference_bias():
    assert reference_error_fraction() == pytest.approx(0.0113537, abs=1e-7)


def test_none_sees_only_what_the_wide_camera_can_see():
    sensor = make_sensor("none")
    assert isinstance(sensor, ExactSensor)
    v = np.array([[0.07, 0, 0], [0, 0, 0.07], [0.07, 0, 0.05], [0.30, 0, 0], [0.03, 0, 0]])
    measured, visible = sensor.measure(v, "side", np.random.default_rng(0))
    # in view and at a good range; straight up; above the vertical FoV; too small at 30 cm; too close to focus
    assert visible.tolist() == [True, False, False, False, False]
    assert np.array_equal(measured[0], v[0]) and np.isnan(measured[1:]).all()


def test_none_unlimited_sees_everything_and_exactly():
    v = np.random.default_rng(1).normal(size=(100, 3))
    measured, visible = make_sensor("none", visibility="unlimited").measure(v, "top", np.random.default_rng(0))
    assert visible.all() and np.array_equal(measured, v)


def test_reference_keeps_the_reference_rule():
    sensor = make_sensor("reference")
    assert isinstance(sensor, ReferenceBiasSensor) and sensor.camera is None
    measured, visible = sensor.measure(np.array([[0, 0, 0.07], [0.081, 0, 0]]), "side", np.random.default_rng(0))
    assert visible.tolist() == [True, False]
    assert measured[0, 2] == pytest.approx(0.07 * 1.0113537)
    with_camera = make_sensor("reference", visibility="camera")
    assert not with_camera.measure(np.array([[0, 0, 0.07]]), "side", np.random.default_rng(0))[1][0]


# SENSING.md, wide lens, 4.7 mm marker: the range error our pose refinement (subpix) measured on synthetic images,
# mean and spread in %, by distance (m). The model is fitted to these; it is checked against them, not against itself.
SUBPIX_WIDE = {0.05: (0.24, 0.05), 0.06: (0.32, 0.05), 0.07: (0.35, 0.05), 0.075: (0.44, 0.07), 0.08: (0.48, 0.07),
               0.10: (0.67, 0.09)}


def test_model_at_70mm_matches_sensing_doc_example():
    # wide lens (fx 837 px), 4.7 mm marker at 70 mm: 837 · 4.7 / 70 = 56.2 px, well above the detection limit
    err = CameraVisibility(CAMERAS["wide"], 0.0047, default_params(CAMERAS["wide"])).errors(np.array([0.07]))
    assert err.side_px[0] == pytest.approx(CAMERAS["wide"].fx * 4.7 / 70, rel=1e-3)
    assert err.detection[0] > 0.999
    mean, sd = SUBPIX_WIDE[0.07]
    assert abs(err.range_mean_pct[0] - mean) < sd / 2  # measured: model 0.363 % against 0.35 ± 0.05 %
    assert 0.75 * sd < err.range_sd_pct[0] < 1.5 * sd  # measured: 0.063 %


def test_model_follows_the_synthetic_measurements_from_50_to_100mm():
    d = np.array(sorted(SUBPIX_WIDE))
    err = CameraVisibility(CAMERAS["wide"], 0.0047, default_params(CAMERAS["wide"])).errors(d)
    mean, sd = np.array([SUBPIX_WIDE[k] for k in sorted(SUBPIX_WIDE)]).T
    # Measured |model - measurement|: 0.04, 0.04, 0.01, 0.04, 0.04, 0.06 points, each within one measured SD; model
    # spread / measured: 0.72, 0.96, 1.26, 1.01, 1.14, 1.34. (At 150 mm the model is 0.29 points, 2 SD, below.)
    assert (np.abs(err.range_mean_pct - mean) < sd).all()
    assert (np.abs(err.range_sd_pct / sd - 1) < 0.4).all()
    assert (np.diff(err.range_mean_pct) > 0).all()  # the error grows with distance, as measured


def test_model_samples_have_the_documented_mean_and_spread():
    sensor = make_sensor("model")
    n = 20000
    v = np.tile([0.03, 0.0, -0.06], (n, 1))  # 6.7 cm, 27° off the bottom camera's axis
    measured, visible = sensor.measure(v, "bottom", np.random.default_rng(7))
    assert visible.all()
    true_len = np.linalg.norm(v[0])
    pct = (np.linalg.norm(measured, axis=1) / true_len - 1) * 100
    err = sensor.visibility.errors(np.array([0.06]))  # depth along −Z
    assert pct.mean() == pytest.approx(err.range_mean_pct[0], abs=0.005)
    assert pct.std() == pytest.approx(err.range_sd_pct[0], rel=0.05)
    unit = v[0] / true_len
    across = measured - np.outer(measured @ unit, unit)
    assert np.abs(across.std(axis=0)).max() > 0 and np.linalg.norm(across, axis=1).mean() < 1e-4


def test_model_detection_thins_out_with_distance_on_the_wide_lens():
    sensor = make_sensor("model")
    rng = np.random.default_rng(11)
    rates = {d: sensor.measure(_side(np.full(4000, d)), "side", rng)[1].mean() for d in (0.07, 0.15, 0.20, 0.60)}
    assert rates[0.07] == 1.0 and rates[0.15] > 0.99 and rates[0.20] > 0.99 and rates[0.60] < 0.005
    err = sensor.visibility.errors(np.array([0.07, 0.20]))
    assert err.range_sd_pct[1] > 5 * err.range_sd_pct[0] and err.range_mean_pct[1] > err.range_mean_pct[0]


def test_model_near_focus_cutoff_scales_with_marker_size():
    small, large = (CameraVisibility(CAMERAS["wide"], s, default_params(CAMERAS["wide"])) for s in (0.0047, 0.0094))
    # a larger marker survives more blur: its 50 % point moves from 46.3 mm to 50 − 2·3.7 = 42.6 mm
    assert small.errors(np.array([0.0463])).detection[0] == pytest.approx(0.5, abs=0.01)
    assert large.errors(np.array([0.0426])).detection[0] == pytest.approx(0.5, abs=0.01)
    assert large.errors(np.array([0.0463])).detection[0] > 0.75


def test_mean_mode_is_deterministic_and_unbiased_in_direction():
    sensor = make_sensor("model", mean=True)
    v = np.random.default_rng(2).normal(size=(300, 3)) * 0.05
    a = sensor.measure(v, np.zeros(300, dtype=int), np.random.default_rng(0))
    b = sensor.measure(v, np.zeros(300, dtype=int), np.random.default_rng(99))
    assert np.array_equal(a[1], b[1]) and np.array_equal(a[0], b[0], equal_nan=True)
    seen = a[1]
    assert seen.any() and not seen.all()
    cross = np.cross(a[0][seen], v[seen])
    assert np.abs(cross).max() < 1e-15


def test_sampling_is_reproducible_from_the_seed():
    sensor = make_sensor("model")
    v = np.random.default_rng(2).normal(size=(300, 3)) * 0.05
    a = sensor.measure(v, "side", np.random.default_rng(5))
    b = sensor.measure(v, "side", np.random.default_rng(5))
    assert np.array_equal(a[0], b[0], equal_nan=True) and np.array_equal(a[1], b[1])


def test_paper_preset_reproduces_the_paper_curve():
    sensor = make_sensor("paper")
    assert isinstance(sensor, MarkerSensor)
    err = sensor.visibility.errors(np.array([0.10, 0.15, 0.20]))
    # Paper Figure 7, wide lens: +5.8 / +11.7 / +30.5 %. The preset is one curve (offset + coefficient · L^-2.1 of the
    # marker's side in pixels) fitted to both lenses' curves, so it cannot pass through every point; measured:
    # 5.48 / 16.65 / 32.82 %, off by -0.32 / +4.95 / +2.32 points. Each bound is its point's own deviation + 0.3.
    paper = np.array([5.8, 11.7, 30.5])
    assert (np.abs(err.range_mean_pct - paper) < [0.6, 5.25, 2.6]).all()
    regular = make_sensor("paper", camera="regular").visibility.errors(np.array([0.15, 0.20]))
    # regular lens, 150 / 200 mm: paper +3.3 / +7.7 %, measured 3.11 / 8.05 % (its 100 mm point, -2.6 %, is the
    # distance reference that no image shows, SENSING.md, and the curve does not try to follow it)
    assert (np.abs(regular.range_mean_pct - [3.3, 7.7]) < 0.65).all()
    # ...and it is the paper's curve, not the synthetic camera's: measured 9, 16 and 23 times the model's own error
    assert (err.range_mean_pct > 5 * make_sensor("model").visibility.errors(np.array([0.10, 0.15, 0.20]))
            .range_mean_pct).all()


def test_model_without_field_of_view_still_detects_by_distance_and_caps_range():
    sensor = make_sensor("fitted:wide", visibility="unlimited", max_range_m=0.1)
    v = np.array([[0, 0, 0.07], [0.07, 0, 0.0], [0, 0, 0.03], [0.12, 0, 0]])
    measured, visible = sensor.measure(v, "side", np.random.default_rng(0))
    assert visible.tolist() == [True, True, False, False]  # straight up is seen now; too near; beyond the cap
    assert np.linalg.norm(measured[0]) == pytest.approx(0.07, rel=0.02)
    assert not make_sensor("fitted:wide").measure(v[:1], "side", np.random.default_rng(0))[1][0]


def test_regular_lens_has_its_own_near_focus():
    sensor = make_sensor("model", camera="regular")
    rates = sensor.visibility.errors(np.array([0.075, 0.10, 0.30])).detection
    assert rates[0] < 0.1 and rates[1] > 0.99 and rates[2] > 0.99


@pytest.mark.parametrize(("name", "options", "match"), [
    ("perfect", {}, "perfect"), ("fitted:nope", {}, "nope"), ("none", {"visibility": "all"}, "visibility"),
    ("model", {"marker_mm": -1.0}, "marker"), ("model", {"camera": "fisheye"}, "fisheye"),
])
def test_bad_sensor_requests_are_user_errors(name, options, match):
    with pytest.raises(UserError, match=match):
        make_sensor(name, **options)
