import json
import math
from pathlib import Path

import numpy as np
import pytest

from planner.plan import CAMERA_TYPES as PLANNER_CAMERA_TYPES
from sensing.cameras import CAMERAS, get_camera
from sensing.visibility import CAMERA_TYPES, LENSES, Lens, camera_codes, camera_sees, depth_along_axis
from swarical.errors import UserError

DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "camera-calibration"


def _direction(elevation_deg: float, azimuth_deg: float = 30.0) -> np.ndarray:
    el, az = math.radians(elevation_deg), math.radians(azimuth_deg)
    return 0.07 * np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])


def test_camera_types_agree_with_planner():
    assert CAMERA_TYPES == PLANNER_CAMERA_TYPES


def test_presets_match_authors_calibration_file():
    data = json.loads((DATA / "intrinsics-720p.json").read_text())
    for name in ("regular", "wide"):
        cam, ref = CAMERAS[name], data[name]
        assert (cam.width, cam.height, cam.fx, cam.fy, cam.cx, cam.cy) == tuple(
            ref[k] for k in ("width", "height", "fx", "fy", "cx", "cy"))
        assert cam.dist == tuple(ref["dist"])
        assert cam.min_focus_m * 1000 == pytest.approx(ref["min_focus_mm"])
        assert get_camera(str(DATA / "intrinsics-720p.json") + f"#{name}").fx == cam.fx


def test_authors_720p_lenses_are_cropped_not_datasheet():
    assert LENSES["wide"].hfov_deg == pytest.approx(74.8, abs=0.1)
    assert LENSES["regular"].hfov_deg == pytest.approx(47.0, abs=0.1)
    assert (LENSES["wide-datasheet"].hfov_deg, LENSES["wide-datasheet"].vfov_deg) == (102.0, 67.0)
    assert (LENSES["regular-datasheet"].hfov_deg, LENSES["regular-datasheet"].vfov_deg) == (66.0, 41.0)


@pytest.mark.parametrize("lens", ["wide", "regular", "wide-datasheet"])
def test_top_camera_sees_a_cone_of_half_horizontal_fov(lens):
    half = LENSES[lens].hfov_deg / 2
    inside, outside = _direction(90 - half + 0.5), _direction(90 - half - 0.5)
    assert camera_sees(["top", "top"], np.stack([inside, outside]), lens).tolist() == [True, False]
    # mirrored for the bottom camera, and the azimuth does not matter (the FLS yaws)
    flip = np.array([1.0, 1.0, -1.0])
    azimuths = np.stack([_direction(90 - half + 0.5, az) * flip for az in range(0, 360, 15)])
    assert camera_sees("bottom", azimuths, lens).all()
    assert not camera_sees("top", azimuths, lens).any()


@pytest.mark.parametrize("lens", ["wide", "regular-datasheet"])
def test_side_camera_is_limited_by_vertical_fov_only(lens):
    half = LENSES[lens].vfov_deg / 2
    rows = np.stack([_direction(half - 0.5, az) for az in range(0, 360, 20)]
                    + [_direction(-(half - 0.5), 77.0), _direction(half + 0.5), _direction(-(half + 0.5))])
    sees = camera_sees("side", rows, lens)
    assert sees[:-2].all() and not sees[-2:].any()


def test_straight_up_is_invisible_to_side_and_zero_vector_to_all():
    v = np.array([[0, 0, 0.07], [0, 0, 0.0]])
    assert camera_sees("side", v, "wide").tolist() == [False, False]
    assert camera_sees("top", v, "wide").tolist() == [True, False]


def test_int_codes_and_strings_give_the_same_mask():
    rng = np.random.default_rng(3)
    v = rng.normal(size=(500, 3))
    codes = rng.integers(0, 3, 500)
    names = np.array(CAMERA_TYPES)[codes]
    assert np.array_equal(camera_sees(codes, v, "wide"), camera_sees(names, v, "wide"))
    assert np.array_equal(camera_sees(codes.astype(np.int8), v, Lens("x", 60, 40)),
                          camera_sees(list(names), v, Lens("x", 60, 40)))


def test_depth_along_axis_per_mount():
    v = np.array([[0.03, 0.04, 0.02]] * 3)
    assert depth_along_axis([0, 1, 2], v) == pytest.approx([0.02, 0.05, -0.02])


@pytest.mark.parametrize("bad", [["front"], [3], [-1], [0.5]])
def test_unknown_camera_types_are_user_errors(bad):
    with pytest.raises(UserError):
        camera_codes(bad)


def test_unknown_lens_is_a_user_error():
    with pytest.raises(UserError, match="fisheye"):
        camera_sees("top", np.zeros((1, 3)), "fisheye")
