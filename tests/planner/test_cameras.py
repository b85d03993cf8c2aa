"""Camera types: the fov rule gives every localizing FLS a camera that sees its target where one exists, and reports
the rest; the reference rule is the dominant axis of the heading."""

from __future__ import annotations

import numpy as np
import pytest

from planner import plan as plan_module
from planner.cameras import BOTTOM, SIDE, TOP, assign_cameras
from planner.layout import layout_in_fid_order
from planner.plan import NO_FLS
from sensing import visibility


def _star(vectors):
    """FLS 0 at the origin is everyone's parent; FLS i+1 sits at -vectors[i], so its heading to 0 is vectors[i]."""
    positions = np.vstack([[0, 0, 0], -np.asarray(vectors, dtype=float)])
    n = len(positions)
    return layout_in_fid_order(positions, swarm=np.zeros(n, int), parent=np.array([NO_FLS] + [0] * (n - 1)),
                               anchor=np.full(n, NO_FLS), swarm_parent=np.array([NO_FLS]))


def _elevated(deg):
    rad = np.radians(deg)
    return [np.cos(rad) * 0.07, 0.0, np.sin(rad) * 0.07]


def test_planner_and_sensing_agree_on_camera_type_order():
    assert plan_module.CAMERA_TYPES == visibility.CAMERA_TYPES


def test_fov_rule_picks_side_for_level_top_for_steep_up_bottom_for_steep_down():
    layout = _star([_elevated(0), _elevated(10), _elevated(80), _elevated(-85), _elevated(-5)])
    camera, unseen = assign_cameras(layout, "fov", "wide")
    assert list(camera) == [SIDE, SIDE, SIDE, TOP, BOTTOM, SIDE]  # FLS 0 is the root: side
    assert unseen.size == 0


def test_fov_rule_reports_links_in_the_gap_no_lens_covers():
    """Wide lens (authors' calibration): side sees ±23.3° elevation, top/bottom 37.4° off vertical: 35° is unseen."""
    lens = visibility.get_lens("wide")
    assert lens.vfov_deg / 2 < 35 < 90 - lens.hfov_deg / 2
    layout = _star([_elevated(35), _elevated(-35), _elevated(0)])
    camera, unseen = assign_cameras(layout, "fov", "wide")
    assert list(unseen) == [1, 2]
    assert camera[1] == SIDE and camera[2] == SIDE  # 35° is closer to the side band (23.3°) than to 52.6°


def test_datasheet_lens_sees_links_the_calibrated_lens_cannot():
    layout = _star([_elevated(30)])
    assert assign_cameras(layout, "fov", "wide")[1].size == 1
    camera, unseen = assign_cameras(layout, "fov", "wide-datasheet")
    assert unseen.size == 0 and camera[1] == SIDE


@pytest.mark.parametrize(("vector", "expected"), [
    ([0.05, 0.01, 0.049], SIDE), ([0.01, 0.0, 0.05], TOP), ([0.0, 0.02, -0.05], BOTTOM), ([0.0, -0.06, 0.01], SIDE),
])
def test_reference_rule_is_the_dominant_axis(vector, expected):
    camera, _ = assign_cameras(_star([vector]), "reference", "wide")
    assert camera[1] == expected
