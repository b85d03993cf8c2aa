"""Checking single-marker poses against a printed ChArUco board: the layout every marker's centre must keep, and the
board's own pose from its chessboard saddles, which no marker corner enters.

Why: a real photograph has no metric ground truth, but a board's layout is exact up to the print's scale, and its
saddle corners are unbiased by blur and by black-on-white bleeding (a saddle has the same black on both sides).
The board only checks the single-marker pipeline; it never feeds it (an FLS sees one marker at a time).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import cv2
import numpy as np

from sensing.cameras import Camera
from sensing.edges import refine_edges
from sensing.markers import get_dictionary
from sensing.pose import MarkerPose
from swarical.errors import UserError


@dataclass(frozen=True)
class Board:
    """A ChArUco board: squares across and down, square and marker side (metres), dictionary name."""

    columns: int
    rows: int
    square_m: float
    marker_m: float
    dictionary: str

    def __post_init__(self) -> None:
        if not 0 < self.marker_m < self.square_m:
            raise UserError(f"board: marker side {self.marker_m * 1000:g} mm and square side {self.square_m * 1000:g} "
                            "mm; expected 0 < marker < square")
        markers = self.columns * self.rows // 2
        available = get_dictionary(self.dictionary).bytesList.shape[0]
        if markers > available:
            raise UserError(f"board {self.columns}x{self.rows}: needs {markers} markers, expected at most the "
                            f"{available} of {self.dictionary}")

    def opencv(self) -> cv2.aruco.CharucoBoard:
        return cv2.aruco.CharucoBoard((self.columns, self.rows), self.square_m, self.marker_m,
                                      get_dictionary(self.dictionary))

    def marker_corners(self) -> dict[int, np.ndarray]:
        """Each marker's (4, 3) corners on the board plane, ArUco order."""
        board = self.opencv()
        return {int(i): np.asarray(c, dtype=np.float64) for i, c in zip(board.getIds().ravel(), board.getObjPoints(),
                                                                         strict=True)}

    def marker_centres(self) -> dict[int, np.ndarray]:
        return {i: c.mean(axis=0) for i, c in self.marker_corners().items()}

    def black_squares(self) -> list[np.ndarray]:
        """(4, 3) corners of every black square (those that hold no marker), clockwise in the image like a marker's."""
        s = self.square_m
        marked = {(int(c[1] // s), int(c[0] // s)) for c in self.marker_centres().values()}
        return [np.array([[c, r, 0], [c + 1, r, 0], [c + 1, r + 1, 0], [c, r + 1, 0]], dtype=np.float64) * s
                for r in range(self.rows) for c in range(self.columns) if (r, c) not in marked]


@dataclass(frozen=True)
class BoardPose:
    """The board's pose from its chessboard saddle corners; `rms_px` is their reprojection error."""

    rvec: np.ndarray
    tvec: np.ndarray
    rms_px: float
    corners: int

    def project(self, points: np.ndarray, camera: Camera) -> np.ndarray:
        return cv2.projectPoints(points, self.rvec, self.tvec, camera.matrix, camera.dist_coeffs)[0].reshape(-1, 2)

    @property
    def normal(self) -> np.ndarray:
        return cv2.Rodrigues(self.rvec)[0][:, 2]


def _saddles(gray: np.ndarray, board: Board) -> tuple[np.ndarray, np.ndarray]:
    """(n, 3) board points and (n, 2) image points of the chessboard saddles OpenCV's CharucoDetector finds; a
    UserError if fewer than six."""
    opencv_board = board.opencv()
    corners, ids, _, _ = cv2.aruco.CharucoDetector(opencv_board).detectBoard(gray)
    if ids is None or len(ids) < 6:
        raise UserError(f"board {board.columns}x{board.rows}: found {0 if ids is None else len(ids)} chessboard "
                        "corners, expected at least 6")
    return opencv_board.getChessboardCorners()[ids.ravel()].astype(np.float64), corners.reshape(-1, 2).astype(
        np.float64)


def board_pose(gray: np.ndarray, camera: Camera, board: Board) -> BoardPose:
    """Pose from the saddle corners only (iterative PnP)."""
    objects, image = _saddles(gray, board)
    _, rvec, tvec = cv2.solvePnP(objects, image, camera.matrix, camera.dist_coeffs)
    projected = cv2.projectPoints(objects, rvec, tvec, camera.matrix, camera.dist_coeffs)[0].reshape(-1, 2)
    rms = float(np.sqrt(np.mean(np.sum((projected - image) ** 2, axis=1))))
    return BoardPose(rvec.ravel(), tvec.ravel(), rms, len(objects))


def fitted_focal_px(gray: np.ndarray, camera: Camera, board: Board) -> float:
    """The focal length (px, fx; fy keeps the calibration's aspect) that this one photograph's saddles ask for, the
    calibration's principal point and distortion held: does the calibration belong to the camera that took it?"""
    objects, image = _saddles(gray, board)
    flags = (cv2.CALIB_USE_INTRINSIC_GUESS | cv2.CALIB_FIX_PRINCIPAL_POINT | cv2.CALIB_FIX_ASPECT_RATIO
             | cv2.CALIB_ZERO_TANGENT_DIST | cv2.CALIB_FIX_K1 | cv2.CALIB_FIX_K2 | cv2.CALIB_FIX_K3)
    _, matrix, _, _, _ = cv2.calibrateCamera([objects.astype(np.float32)], [image.astype(np.float32)],
                                             (camera.width, camera.height), camera.matrix.copy(),
                                             camera.dist_coeffs.copy(), flags=flags)
    return float(matrix[0, 0])


def inward_px(corners: np.ndarray, truth: np.ndarray) -> float:
    """How far (px, mean over the four) corners sit inside the true quadrilateral, measured toward its centre."""
    centre = truth.mean(axis=0)
    return float(np.mean(np.linalg.norm(truth - centre, axis=1) - np.linalg.norm(corners - centre, axis=1)))


def marker_offsets(poses: list[MarkerPose], camera: Camera, board: Board, pose: BoardPose) -> dict[int, float]:
    """Each detected marker's inward corner offset against the corners the saddles predict."""
    truth = board.marker_corners()
    return {p.marker_id: inward_px(p.corners_px, pose.project(truth[p.marker_id], camera)) for p in poses
            if p.marker_id in truth}


def black_square_offsets(gray: np.ndarray, camera: Camera, board: Board, pose: BoardPose,
                         gamma: float = 1.0) -> list[float]:
    """The same offset for the black squares, their sides found by the same half-level edge fit as markers: what
    the print, the optics and the image's tone curve do to a black edge (no detector is involved)."""
    offsets = []
    for square in board.black_squares():
        truth = pose.project(square, camera)
        side = float(np.linalg.norm(truth - np.roll(truth, 1, axis=0), axis=1).mean())
        # 3 px "cells": profiles of +-2.7 px, as on a marker
        fitted = refine_edges(gray, truth, cells=side / 3.0, gamma=gamma)
        offsets.append(inward_px(fitted, truth))
    return offsets


@dataclass(frozen=True)
class LayoutCheck:
    """Pairwise distances between marker centres, measured against the board: `ratios` are measured / true per
    pair; `scale` is their median (the print's scale is not known exactly); `residuals` = ratio / scale - 1."""

    ids: tuple[int, ...]
    true_m: np.ndarray
    ratios: np.ndarray

    @property
    def scale(self) -> float:
        return float(np.median(self.ratios))

    @property
    def residuals(self) -> np.ndarray:
        return self.ratios / self.scale - 1

    def summary(self) -> dict:
        """Percentages, as `hub sense --board` prints them."""
        error, residual = self.ratios - 1, np.abs(self.residuals)
        return {"markers": len(self.ids), "pairs": len(self.ratios), "mean_error_pct": round(100 * error.mean(), 3),
                "median_abs_error_pct": round(100 * float(np.median(np.abs(error))), 3),
                "worst_error_pct": round(100 * float(np.abs(error).max()), 3), "scale": round(self.scale, 5),
                "median_residual_pct": round(100 * float(np.median(residual)), 3),
                "worst_residual_pct": round(100 * float(residual.max()), 3)}


def layout_check(positions: dict[int, np.ndarray], board: Board) -> LayoutCheck:
    """Compare the measured marker centres (camera frame, metres; any ids of the board, at least two) with the
    board's layout."""
    centres = board.marker_centres()
    ids = tuple(sorted(set(positions) & set(centres)))
    if len(ids) < 2:
        raise UserError(f"board {board.columns}x{board.rows}: {len(ids)} of its markers found, expected at least 2")
    pairs = list(itertools.combinations(ids, 2))
    true = np.array([np.linalg.norm(centres[a] - centres[b]) for a, b in pairs])
    measured = np.array([np.linalg.norm(positions[a] - positions[b]) for a, b in pairs])
    return LayoutCheck(ids, true, measured / true)


def _normal_error_deg(rvec: np.ndarray, pose: BoardPose) -> float:
    cosine = abs(float(cv2.Rodrigues(rvec)[0][:, 2] @ pose.normal))
    return float(np.degrees(np.arccos(min(cosine, 1.0))))


def board_chosen(poses: list[MarkerPose], pose: BoardPose) -> dict[int, MarkerPose]:
    """Each marker's pose with the planar solution the board would pick (the one whose normal is nearer the
    board's): what board-aware refinement could add. Not available to an FLS, which sees one marker."""
    chosen = {}
    for p in poses:
        flip = _normal_error_deg(p.alt_rvec, pose) < _normal_error_deg(p.rvec, pose)
        chosen[p.marker_id] = (MarkerPose(p.marker_id, p.corners_px, p.alt_rvec, p.alt_tvec, p.alt_reprojection_px,
                                          p.rvec, p.tvec, p.reprojection_px) if flip else p)
    return chosen


def board_report(gray: np.ndarray, camera: Camera, board: Board, poses: list[MarkerPose],
                 gamma: float = 1.0) -> dict:
    """What `hub sense --board` reports: the layout check of the single-marker centres, the board's saddle fit and
    the focal length they ask for, the corners' inward offset (markers as detected; black squares by edge fit, the
    print's and optics' share), each marker's normal against the board's, and the same with the board choosing the
    planar solution."""
    pose = board_pose(gray, camera, board)
    offsets = marker_offsets(poses, camera, board, pose)
    chosen = board_chosen(poses, pose)
    normals = [_normal_error_deg(p.rvec, pose) for p in poses]
    chosen_normals = [_normal_error_deg(p.rvec, pose) for p in chosen.values()]
    chosen_check = layout_check({i: p.tvec for i, p in chosen.items()}, board).summary()
    return {**layout_check({p.marker_id: p.tvec for p in poses}, board).summary(),
            "saddles": pose.corners, "saddle_rms_px": round(pose.rms_px, 4),
            "board_tilt_deg": round(float(np.degrees(np.arccos(min(abs(float(pose.normal[2])), 1.0)))), 2),
            "board_origin_mm": [round(float(v) * 1000, 1) for v in pose.tvec], "camera_fx_px": round(camera.fx, 2),
            "fitted_fx_px": round(fitted_focal_px(gray, camera, board), 2),
            "marker_inward_px": round(float(np.mean(list(offsets.values()))), 4),
            "black_square_inward_px": round(float(np.mean(black_square_offsets(gray, camera, board, pose, gamma))), 4),
            "normal_error_median_deg": round(float(np.median(normals)), 2),
            "normal_error_max_deg": round(float(np.max(normals)), 2),
            "board_flips": sum(chosen[p.marker_id] is not p for p in poses),
            "board_chosen_normal_error_max_deg": round(float(np.max(chosen_normals)), 2),
            "board_chosen_median_residual_pct": chosen_check["median_residual_pct"],
            "board_chosen_worst_residual_pct": chosen_check["worst_residual_pct"]}
