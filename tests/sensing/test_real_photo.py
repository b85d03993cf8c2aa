"""Real photographs (OpenCV's tutorial images, ../shared/data/real-photos): a printed ChArUco board, 5 x 7 squares
of 40 mm with 20 mm DICT_6X6_250 markers, and loose markers. The levels asserted are measured in docs/SENSING.md."""

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from orchestrator.cli import main
from sensing.board import Board, board_pose, layout_check
from sensing.cameras import get_camera
from sensing.pose import PoseEstimator
from swarical.errors import UserError

PHOTOS = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "real-photos"
BOARD = str(PHOTOS / "choriginal.jpg")
CHARUCO_CAMERA = str(PHOTOS / "tutorial_camera_charuco.yml")
MARKERS_CAMERA = str(PHOTOS / "tutorial_camera_params.yml")  # no image size in the file


def _sense(capsys, image: str, camera: str, *extra: str) -> dict:
    assert main(["sense", image, "--camera", camera, "--marker-mm", "20", "--dictionary", "DICT_6X6_250", "--json",
                 *extra]) == 0
    return json.loads(capsys.readouterr().out)


def _board(capsys, refinement: str) -> dict:
    out = _sense(capsys, BOARD, CHARUCO_CAMERA, "--board", "5x7", "--square-mm", "40", "--refinement", refinement)
    assert [m["id"] for m in out["markers"]] == list(range(17))
    return out["board"]


def test_every_board_marker_is_found_and_the_layout_is_recovered(capsys):
    board = _board(capsys, "edges")
    assert board["pairs"] == 136
    assert board["saddle_rms_px"] < 0.3  # the calibration fits this photograph
    assert board["fitted_fx_px"] == pytest.approx(board["camera_fx_px"], rel=0.01)  # measured 454.8 vs 452.5
    assert board["board_flips"] == 0  # the board would not pick another planar solution for any marker
    assert board["median_residual_pct"] < 1.0  # measured 0.80
    assert board["worst_residual_pct"] < 7.0  # measured 5.6
    assert abs(board["mean_error_pct"]) < 1.5  # measured +1.10 with the printed 20 mm: no scale fitted


def test_edge_fit_corners_sit_where_the_print_puts_black_edges_and_subpix_corners_do_not(capsys):
    edges, subpix = _board(capsys, "edges"), _board(capsys, "subpix")
    # the black squares' edges (no detector involved) show what print and optics do: 0.17 px
    assert abs(edges["marker_inward_px"] - edges["black_square_inward_px"]) < 0.05
    assert subpix["marker_inward_px"] - subpix["black_square_inward_px"] > 0.2  # measured 0.43 vs 0.17
    assert subpix["mean_error_pct"] > 3.0  # the 4.5 % long


def test_a_tone_curve_takes_out_the_offset_that_markers_and_black_squares_share(capsys):
    out = _sense(capsys, BOARD, CHARUCO_CAMERA, "--board", "5x7", "--square-mm", "40", "--gamma", "1.6")
    board = out["board"]
    assert abs(board["black_square_inward_px"]) < 0.05  # measured 0.016 px (0.175 px at gamma 1)
    assert abs(board["marker_inward_px"]) < 0.05  # measured -0.003 px (0.165 px at gamma 1)
    assert abs(board["mean_error_pct"]) < 0.5  # measured +0.01 % (+1.10 % at gamma 1)


def test_the_single_marker_frame_and_corner_order_are_opencv_boards(capsys):
    """Corners projected from the board's saddle pose, run through the single-marker PnP, give the layout back
    exactly: any error on the photograph comes from the corners the detector finds."""
    gray = cv2.imread(BOARD, cv2.IMREAD_GRAYSCALE)
    camera = get_camera(CHARUCO_CAMERA)
    board = Board(5, 7, 0.04, 0.02, "DICT_6X6_250")
    pose = board_pose(gray, camera, board)
    estimator = PoseEstimator(camera, board.marker_m, board.dictionary)
    poses = [estimator.pose_from_corners(i, pose.project(c, camera)) for i, c in board.marker_corners().items()]
    check = layout_check({p.marker_id: p.tvec for p in poses}, board)
    assert np.abs(check.ratios - 1).max() < 1e-4
    assert max(p.reprojection_px for p in poses) < 1e-3


def test_a_calibration_without_image_size_takes_it_from_the_image(capsys):
    with pytest.raises(UserError, match="image_width"):
        get_camera(MARKERS_CAMERA)
    assert (get_camera(MARKERS_CAMERA, image_size=(640, 480)).width, get_camera(CHARUCO_CAMERA).height) == (640, 480)
    loose = _sense(capsys, str(PHOTOS / "singlemarkersoriginal.jpg"), MARKERS_CAMERA)
    assert [m["id"] for m in loose["markers"]] == [23, 40, 62, 98, 124, 203]
    assert all(m["position_mm"][2] > 0 for m in loose["markers"])


def test_a_calibration_with_a_size_must_match_the_image(tmp_path, capsys):
    image = tmp_path / "half.png"
    cv2.imwrite(str(image), cv2.resize(cv2.imread(BOARD), (320, 240)))
    assert main(["sense", str(image), "--camera", CHARUCO_CAMERA]) == 2
    assert "640x480" in capsys.readouterr().err
