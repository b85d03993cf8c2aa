"""Camera models: the intrinsics, distortion and optics of the FLS camera, presets and OpenCV calibration files.

Presets (all 1280×720, the stream the paper uses):
  "wide", "regular"                       the authors' own 720p calibration of the Pi Camera Module 3 lenses (a
                                          cropped sensor mode: H FoV about 75° and 47°), what the paper's rig saw
  "wide-datasheet", "regular-datasheet"   pinhole cameras with the datasheet's full-sensor FoV (H102/V67, H66/V41)
The numbers of "wide" and "regular" are those of `../shared/data/camera-calibration/intrinsics-720p.json`, kept here so
that the package runs without the data folder (a test checks they agree).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from swarical.errors import UserError


@dataclass(frozen=True)
class Camera:
    """A pinhole camera with OpenCV distortion (k1, k2, p1, p2, k3) and the optics that limit focus (SI units)."""

    name: str
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    dist: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0)
    min_focus_m: float = 0.0
    focal_m: float = 0.0
    f_number: float = 0.0

    @property
    def matrix(self) -> np.ndarray:
        """(3, 3) float64 camera matrix K."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def dist_coeffs(self) -> np.ndarray:
        return np.array(self.dist, dtype=float)

    @property
    def hfov_deg(self) -> float:
        return math.degrees(2.0 * math.atan(self.width / (2.0 * self.fx)))

    @property
    def vfov_deg(self) -> float:
        return math.degrees(2.0 * math.atan(self.height / (2.0 * self.fy)))

    def undistorted(self) -> Camera:
        return replace(self, dist=(0.0,) * len(self.dist))


def _from_fov(name: str, hfov_deg: float, vfov_deg: float, min_focus_m: float, focal_m: float,
              f_number: float) -> Camera:
    width, height = 1280, 720
    return Camera(name, width, height, fx=width / 2 / math.tan(math.radians(hfov_deg / 2)),
                  fy=height / 2 / math.tan(math.radians(vfov_deg / 2)), cx=width / 2, cy=height / 2,
                  min_focus_m=min_focus_m, focal_m=focal_m, f_number=f_number)


CAMERAS: dict[str, Camera] = {
    "regular": Camera("regular", 1280, 720, 1472.0, 1471.2, 642.5, 350.8, (-0.040, 0.463, 0.0002, 0.0001, -2.437),
                      min_focus_m=0.100, focal_m=4.74e-3, f_number=1.8),
    "wide": Camera("wide", 1280, 720, 836.8, 836.8, 643.8, 362.0, (-0.057, 0.088, 0.0011, 0.0027, 0.051),
                   min_focus_m=0.050, focal_m=2.75e-3, f_number=2.2),
    "regular-datasheet": _from_fov("regular-datasheet", 66.0, 41.0, 0.100, 4.74e-3, 1.8),
    "wide-datasheet": _from_fov("wide-datasheet", 102.0, 67.0, 0.050, 2.75e-3, 2.2),
}


def get_camera(spec: str | Camera, image_size: tuple[int, int] | None = None) -> Camera:
    """A preset by name, or a calibration file (OpenCV FileStorage YAML/XML, or JSON like intrinsics-720p.json, where
    FILE.json#ENTRY picks one camera of several). `image_size` (width, height) stands in for a FileStorage file's
    missing image size: OpenCV's own tutorial files leave it out, and the image being analysed has it."""
    if isinstance(spec, Camera):
        return spec
    if spec in CAMERAS:
        return CAMERAS[spec]
    file, _, entry = spec.partition("#")
    path = Path(file)
    if not path.is_file():
        raise UserError(f"camera {spec!r}: not a preset ({', '.join(CAMERAS)}) and no such calibration file")
    return load_calibration(path, entry or None, image_size=image_size)


def load_calibration(path: Path, entry: str | None = None, min_focus_m: float = 0.0,
                     image_size: tuple[int, int] | None = None) -> Camera:
    """Read an OpenCV calibration: FileStorage (.yaml/.yml/.xml with camera_matrix, distortion_coefficients and
    image_width, image_height, as `cv2.calibrateCamera` tools write them; without the size, `image_size` gives it) or
    JSON (one camera, or a dict of them)."""
    if path.suffix.lower() == ".json":
        return _load_json_calibration(path, entry)
    import cv2

    try:
        fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    except cv2.error as exc:
        raise UserError(f"{path}: not an OpenCV calibration file ({exc.msg.strip()})") from None
    try:
        matrix = _first_mat(fs, ("camera_matrix", "cameraMatrix", "K", "mtx"))
        dist = _first_mat(fs, ("distortion_coefficients", "dist_coeffs", "distCoeffs", "D", "dist"))
        width = _first_int(fs, ("image_width", "width"))
        height = _first_int(fs, ("image_height", "height"))
    finally:
        fs.release()
    if matrix is None or matrix.shape != (3, 3):
        raise UserError(f"{path}: expected a 3x3 'camera_matrix'")
    if dist is None or dist.size not in (4, 5, 8, 12, 14):
        raise UserError(f"{path}: expected 'distortion_coefficients' with 4, 5, 8, 12 or 14 values")
    if (width is None) != (height is None):
        raise UserError(f"{path}: has only one of 'image_width' and 'image_height'; expected both or neither")
    if width is None:
        if image_size is None:
            raise UserError(f"{path}: expected 'image_width' and 'image_height' (or an image to take the size from)")
        width, height = image_size
    return Camera(path.stem, width, height, float(matrix[0, 0]), float(matrix[1, 1]), float(matrix[0, 2]),
                  float(matrix[1, 2]), tuple(float(v) for v in dist.ravel()), min_focus_m=min_focus_m)


def _first_mat(fs, names: tuple[str, ...]) -> np.ndarray | None:
    for name in names:
        node = fs.getNode(name)
        if not node.empty():
            return node.mat()
    return None


def _first_int(fs, names: tuple[str, ...]) -> int | None:
    for name in names:
        node = fs.getNode(name)
        if not node.empty():
            return int(node.real())
    return None


_JSON_FIELDS = ("width", "height", "fx", "fy", "cx", "cy")


def _load_json_calibration(path: Path, entry: str | None) -> Camera:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise UserError(f"{path}: not a JSON calibration file ({exc})") from None
    if not isinstance(data, dict):
        raise UserError(f"{path}: expected a JSON object")
    if entry is not None:
        if not isinstance(data.get(entry), dict):
            raise UserError(f"{path}: no camera entry {entry!r}")
        return camera_from_dict(data[entry], entry, source=str(path))
    if not set(_JSON_FIELDS) <= data.keys():
        cameras = {k: v for k, v in data.items() if isinstance(v, dict)}
        if len(cameras) != 1:
            raise UserError(f"{path}: expected one camera with fields {', '.join(_JSON_FIELDS)}, "
                            f"found entries {', '.join(cameras) or 'none'}; name one as FILE#ENTRY")
        (name, data), = cameras.items()
    else:
        name = path.stem
    return camera_from_dict(data, name, source=str(path))


def camera_from_dict(data: dict, name: str, source: str = "calibration") -> Camera:
    """A camera from intrinsics-720p.json-style fields (focus and focal length in mm)."""
    missing = [f for f in _JSON_FIELDS if f not in data]
    if missing:
        raise UserError(f"{source}: camera {name!r} lacks {', '.join(missing)}")
    try:
        return Camera(name, int(data["width"]), int(data["height"]), float(data["fx"]), float(data["fy"]),
                      float(data["cx"]), float(data["cy"]), tuple(float(v) for v in data.get("dist", (0.0,) * 5)),
                      min_focus_m=float(data.get("min_focus_mm", 0.0)) / 1000.0,
                      focal_m=float(data.get("focal_mm", 0.0)) / 1000.0, f_number=float(data.get("f_number", 0.0)))
    except (TypeError, ValueError) as exc:
        raise UserError(f"{source}: camera {name!r} has a non-numeric field ({exc})") from None
