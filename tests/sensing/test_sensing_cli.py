import csv
import json

import cv2
import numpy as np
import pytest

from orchestrator.cli import main
from sensing.cameras import CAMERAS, Camera, get_camera
from sensing.error_models import make_sensor
from sensing.render import MarkerPlacement, RenderOptions, facing_pose, render_marker

SMALL = Camera("small", 320, 240, 300.0, 300.0, 159.5, 119.5, min_focus_m=0.03)


def _write_opencv_calibration(path, camera: Camera) -> None:
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    fs.write("image_width", camera.width)
    fs.write("image_height", camera.height)
    fs.write("camera_matrix", camera.matrix)
    fs.write("distortion_coefficients", np.zeros((1, 5)))
    fs.release()


def _photo(tmp_path, camera: Camera, side_m: float, distance_m: float, marker_id: int) -> str:
    rotation, translation = facing_pose(distance_m, yaw_deg=10, offset_m=(0.002, -0.001))
    image = render_marker(camera, MarkerPlacement(marker_id, side_m, rotation, translation), RenderOptions(),
                          np.random.default_rng(marker_id))
    path = tmp_path / f"marker{marker_id}.png"
    cv2.imwrite(str(path), image)
    return str(path)


def test_sense_json_reports_the_issue_keys(tmp_path, capsys):
    image = _photo(tmp_path, CAMERAS["wide"].undistorted(), 0.0047, 0.07, 5)
    assert main(["sense", image, "--camera", "wide", "--marker-mm", "4.7", "--json"]) == 0
    (marker,) = json.loads(capsys.readouterr().out)["markers"]
    assert {"id", "distance_mm", "position_mm", "rpy_deg", "reprojection_px"} <= marker.keys()
    assert marker["id"] == 5
    assert marker["distance_mm"] == pytest.approx(70.0, rel=0.02)  # the preset's distortion is not in the render
    assert marker["position_mm"][2] > 0


def test_sense_with_an_opencv_calibration_file(tmp_path, capsys):
    calibration = tmp_path / "small.yaml"
    _write_opencv_calibration(calibration, SMALL)
    loaded = get_camera(str(calibration))
    assert (loaded.width, loaded.height, loaded.fx, loaded.cy) == (320, 240, 300.0, 119.5)
    image = _photo(tmp_path, SMALL, 0.02, 0.1, 9)
    assert main(["sense", image, "--camera", str(calibration), "--marker-mm", "20"]) == 0
    out = capsys.readouterr().out
    assert "1 marker(s)" in out and "id 9:" in out
    distance = float(out.split("id 9: ")[1].split(" mm")[0])
    assert distance == pytest.approx(np.linalg.norm([0.002, -0.001, 0.1]) * 1000, rel=0.005)


@pytest.mark.parametrize(("argv", "match"), [
    (["sense", "missing.png"], "not an image"),
    (["sense", "IMAGE", "--camera", "nowhere.yaml"], "nowhere.yaml"),
    (["sense", "IMAGE", "--camera", "small"], "320x240"),
])
def test_sense_bad_input_is_one_line_and_exit_2(tmp_path, capsys, argv, match):
    image = tmp_path / "img.png"
    cv2.imwrite(str(image), np.zeros((240, 320), np.uint8))
    if "small" in argv:
        _write_opencv_calibration(tmp_path / "small.yaml", Camera("x", 640, 480, 500, 500, 320, 240))
        argv = [a.replace("small", str(tmp_path / "small.yaml")) for a in argv]
    argv = [a.replace("IMAGE", str(image)) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("hub: error: ") and match in err and err.count("\n") == 1


def test_calibrate_writes_csv_plots_and_a_loadable_model_reproducibly(tmp_path, capsys):
    argv = ["calibrate", "--camera", "wide", "--marker-mm", "4.7", "--distances", "60,100,150", "--sizes", "4.7",
            "--poses", "3", "--seed", "5", "--no-progress"]
    assert main([*argv, "--jobs", "2", "-o", str(tmp_path / "a")]) == 0
    assert main([*argv, "--jobs", "1", "-o", str(tmp_path / "b")]) == 0
    out = capsys.readouterr().out
    assert "1.15 %" in out
    a, b = tmp_path / "a", tmp_path / "b"
    assert (a / "sweep.csv").read_text() == (b / "sweep.csv").read_text()
    with open(a / "sweep.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 4 * 3 * 2  # 50 mm (the wide lens's minimum focus) is added to the distances
    assert {r["refinement"] for r in rows} == {"subpix", "authors"}
    for name in ("fig6_detection.png", "fig7_distance_error.png", "fig8_marker_size_error.png",
                 "fig9_orientation_error.png"):
        assert (a / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert json.loads((a / "sweep.json").read_text())["seed"] == 5
    sensor = make_sensor(f"fitted:{a / 'sensor-model.json'}")
    assert sensor.visibility.params.source == "fitted to a sweep (subpix)"


def test_calibrate_rejects_a_fit_refinement_it_does_not_run(tmp_path, capsys):
    assert main(["calibrate", "--refinements", "authors", "--fit", "subpix", "-o", str(tmp_path)]) == 2
    assert "--fit" in capsys.readouterr().err


@pytest.mark.parametrize(("fields", "match"), [
    ({"image_width": 320, "image_height": 240, "distortion_coefficients": np.zeros((1, 5))}, "'camera_matrix'"),
    ({"image_width": 320, "image_height": 240, "camera_matrix": SMALL.matrix}, "'distortion_coefficients'"),
    ({"image_width": 320, "camera_matrix": SMALL.matrix, "distortion_coefficients": np.zeros((1, 5))},
     "'image_height'"),
])
def test_a_calibration_lacking_a_field_is_named_and_nothing_is_written(tmp_path, capsys, fields, match):
    calibration = tmp_path / "partial.yml"
    fs = cv2.FileStorage(str(calibration), cv2.FILE_STORAGE_WRITE)
    for name, value in fields.items():
        fs.write(name, value)
    fs.release()
    image = _photo(tmp_path, SMALL, 0.02, 0.1, 9)
    figure = tmp_path / "board.png"
    argv = ["sense", image, "--camera", str(calibration), "--board", "5x7", "--square-mm", "40", "--figure",
            str(figure)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("hub: error: ") and str(calibration) in err and match in err and err.count("\n") == 1
    assert not figure.exists()


@pytest.mark.parametrize(("options", "match"), [
    (["--board", "5x7"], "--square-mm"),
    (["--board", "5x7", "--square-mm", "15", "--marker-mm", "20"], "marker < square"),
    (["--board", "50x70", "--square-mm", "40", "--marker-mm", "20", "--dictionary", "DICT_6X6_250"], "250"),
    (["--board", "5x7", "--square-mm", "40", "--marker-mm", "20"], "chessboard corners"),
    (["--gamma", "0"], "gamma 0.0"),
])
def test_board_options_are_checked(tmp_path, capsys, options, match):
    calibration = tmp_path / "small.yaml"
    _write_opencv_calibration(calibration, SMALL)
    image = _photo(tmp_path, SMALL, 0.02, 0.1, 9)
    assert main(["sense", image, "--camera", str(calibration), *options]) == 2
    err = capsys.readouterr().err
    assert err.startswith("hub: error: ") and match in err and err.count("\n") == 1
