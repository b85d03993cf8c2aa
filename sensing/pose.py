"""Marker poses from images: ArUco detection, corner refinement, IPPE pose with both planar solutions, ROI tracking.

Corner refinement ("refinement"):
  "edges"    "subpix", then each side fitted at the half level between black and white (`sensing.edges`): on a real
             photograph subpix leaves the corners 0.43 px inside and the marker 2.4 % small; this is 0.16 px
  "subpix"   OpenCV's own CORNER_REFINE_SUBPIX with a window relative to the marker (winSize 11,
             relativeCornerRefinmentWinSize 0.5): the most accurate on renders in the feasibility study (SENSING.md)
  "authors"  the paper's pipeline: no refinement in the detector, then a fixed 11×11 `cornerSubPix` (zero zone off,
             30 iterations or 0.001 px) on every marker; below about 50 px of marker side the window takes in the
             marker's own bits and pulls the corners inward (the paper's fast-growing error)
  "none"     the detector's contour corners
Orientation is reported as the authors report it: extrinsic x-y-z Euler angles (roll, pitch, yaw) of the marker's
rotation in the camera frame, degrees; a marker facing the camera upright reads (180, 0, 0).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy.spatial.transform import Rotation

from sensing.cameras import Camera
from sensing.edges import refine_edges
from sensing.markers import DEFAULT_DICTIONARY, cells_across, get_dictionary, object_points
from swarical.errors import UserError

REFINEMENTS = ("edges", "subpix", "authors", "none")
_AUTHORS_WINDOW = (11, 11)
_AUTHORS_CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 0.001)


@dataclass(frozen=True)
class MarkerPose:
    """One detected marker. `rvec`/`tvec` (3,) take marker points into the camera frame (metres); `corners_px` (4, 2)
    are the refined image corners. The IPPE solutions are sorted by reprojection error (RMS, pixels): the first is
    reported, the second is the planar ambiguity's mirror; `ambiguity` = best / second error (near 1: either could
    be right)."""

    marker_id: int
    corners_px: np.ndarray
    rvec: np.ndarray
    tvec: np.ndarray
    reprojection_px: float
    alt_rvec: np.ndarray
    alt_tvec: np.ndarray
    alt_reprojection_px: float

    @property
    def distance_m(self) -> float:
        return float(np.linalg.norm(self.tvec))

    @property
    def rotation(self) -> np.ndarray:
        return cv2.Rodrigues(self.rvec)[0]

    @property
    def rpy_deg(self) -> np.ndarray:
        return Rotation.from_matrix(self.rotation).as_euler("xyz", degrees=True)

    @property
    def ambiguity(self) -> float:
        if self.alt_reprojection_px <= 0:
            return 1.0
        return float(self.reprojection_px / self.alt_reprojection_px)

    @property
    def side_px(self) -> float:
        return float(np.linalg.norm(self.corners_px - np.roll(self.corners_px, 1, axis=0), axis=1).mean())

    def to_json(self) -> dict:
        """The `hub sense --json` record (paper units: mm, degrees)."""
        return {"id": self.marker_id, "distance_mm": round(self.distance_m * 1000, 4),
                "position_mm": [round(float(v) * 1000, 4) for v in self.tvec],
                "rpy_deg": [round(float(v), 4) for v in self.rpy_deg],
                "reprojection_px": round(self.reprojection_px, 5),
                "alt_reprojection_px": round(self.alt_reprojection_px, 5),
                "ambiguity": round(self.ambiguity, 5), "side_px": round(self.side_px, 3)}


class PoseEstimator:
    """Detects markers of one printed size and estimates their poses; build once, call per frame (the ArucoDetector
    is built here, not per frame)."""

    def __init__(self, camera: Camera, marker_m: float, dictionary: str = DEFAULT_DICTIONARY,
                 refinement: str = "edges", gamma: float = 1.0):
        if refinement not in REFINEMENTS:
            raise UserError(f"corner refinement {refinement!r}: expected one of {', '.join(REFINEMENTS)}")
        if not gamma > 0:
            raise UserError(f"gamma {gamma}: expected a positive number (1: pixel values linear in light)")
        if not marker_m > 0:
            raise UserError(f"marker size {marker_m} m: expected a positive number")
        self.camera = camera
        self.marker_m = marker_m
        self.refinement = refinement
        self.gamma = gamma
        params = cv2.aruco.DetectorParameters()
        if refinement in ("subpix", "edges"):
            params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
            params.cornerRefinementWinSize = 11
            params.relativeCornerRefinmentWinSize = 0.5  # sic: OpenCV's spelling
        else:
            params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_NONE
        aruco_dictionary = get_dictionary(dictionary)
        self._cells = cells_across(aruco_dictionary)
        self._detector = cv2.aruco.ArucoDetector(aruco_dictionary, params)
        self._object = object_points(marker_m).astype(np.float32)
        self._matrix = camera.matrix
        self._dist = camera.dist_coeffs

    def detect(self, gray: np.ndarray, roi: tuple[int, int, int, int] | None = None) -> list[MarkerPose]:
        """Markers in an 8-bit grey image (or only inside roi = (x0, y0, x1, y1)), sorted by id."""
        if gray.ndim != 2:
            gray = cv2.cvtColor(gray, cv2.COLOR_BGR2GRAY)
        x0, y0 = 0, 0
        view = gray
        if roi is not None:
            x0, y0, x1, y1 = roi
            view = gray[y0:y1, x0:x1]
        corners, ids, _ = self._detector.detectMarkers(view)
        if ids is None:
            return []
        poses = []
        for quad, marker_id in zip(corners, ids.ravel(), strict=True):
            quad = quad.reshape(4, 1, 2).astype(np.float32)
            if self.refinement == "authors":
                quad = cv2.cornerSubPix(view, quad, _AUTHORS_WINDOW, (-1, -1), _AUTHORS_CRITERIA)
            elif self.refinement == "edges":
                quad = refine_edges(view, quad, self._cells, gamma=self.gamma).astype(np.float32)
            quad = quad.reshape(4, 2) + np.array([x0, y0], dtype=np.float32)
            pose = self.pose_from_corners(int(marker_id), quad)
            if pose is not None:
                poses.append(pose)
        return sorted(poses, key=lambda p: p.marker_id)

    def pose_from_corners(self, marker_id: int, corners_px: np.ndarray) -> MarkerPose | None:
        """Both IPPE_SQUARE solutions for four image corners (ArUco order); None if the corners are degenerate (a
        refinement can collapse a tiny marker's corners) and PnP finds no solution."""
        corners = np.asarray(corners_px, dtype=np.float32).reshape(4, 1, 2)
        _, rvecs, tvecs, errors = cv2.solvePnPGeneric(self._object, corners, self._matrix, self._dist,
                                                      flags=cv2.SOLVEPNP_IPPE_SQUARE)
        errors = np.asarray(errors, dtype=float).ravel()
        if not len(rvecs):
            return None
        order = np.argsort(errors)
        best = order[0]
        alt = order[1] if len(order) > 1 else best
        return MarkerPose(marker_id, corners.reshape(4, 2).astype(float), np.ravel(rvecs[best]), np.ravel(tvecs[best]),
                          float(errors[best]), np.ravel(rvecs[alt]), np.ravel(tvecs[alt]), float(errors[alt]))


class MarkerTracker:
    """Detects in a region around each marker's last corners, falling back to the full frame when a tracked marker
    is lost (region: the corners' bounding box grown by `grow` times its size on every side, at least `min_px`)."""

    def __init__(self, estimator: PoseEstimator, grow: float = 0.5, min_px: int = 64):
        self.estimator = estimator
        self.grow = grow
        self.min_px = min_px
        self._last: dict[int, np.ndarray] = {}
        self.full_frames = 0

    def update(self, gray: np.ndarray) -> list[MarkerPose]:
        poses: dict[int, MarkerPose] = {}
        for marker_id, corners in list(self._last.items()):
            region = self._region(corners, gray.shape)
            found = [p for p in self.estimator.detect(gray, region) if p.marker_id == marker_id]
            if found:
                poses[marker_id] = found[0]
        if len(poses) < len(self._last) or not self._last:
            self.full_frames += 1
            poses = {p.marker_id: p for p in self.estimator.detect(gray)}
        self._last = {i: p.corners_px for i, p in poses.items()}
        return [poses[i] for i in sorted(poses)]

    def region_of(self, marker_id: int, shape: tuple[int, ...]) -> tuple[int, int, int, int] | None:
        """The region (x0, y0, x1, y1) the next update searches for this marker, None if it is not tracked."""
        corners = self._last.get(marker_id)
        return None if corners is None else self._region(corners, shape)

    def _region(self, corners: np.ndarray, shape: tuple[int, ...]) -> tuple[int, int, int, int]:
        lo, hi = corners.min(axis=0), corners.max(axis=0)
        pad = np.maximum((hi - lo) * self.grow, (self.min_px - (hi - lo)) / 2)
        x0, y0 = np.floor(lo - pad).astype(int)
        x1, y1 = np.ceil(hi + pad).astype(int)
        return max(x0, 0), max(y0, 0), min(x1, shape[1]), min(y1, shape[0])
