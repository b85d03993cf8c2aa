"""The figure of docs/SENSING.md's real-photograph section: for each corner refinement, the single-marker centres'
pairwise distances against a ChArUco board's layout, and how far each marker's corners sit inside the corners its
chessboard saddles predict."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sensing.board import Board, black_square_offsets, board_pose, layout_check, marker_offsets
from sensing.cameras import Camera
from sensing.pose import PoseEstimator
from swarical.figures import pyplot, save_png


def write_board_figure(path: Path, gray: np.ndarray, camera: Camera, board: Board,
                       refinements: tuple[str, ...] = ("none", "subpix", "edges"), gamma: float = 1.0) -> Path:
    """Two panels: measured / true distance of every pair of marker centres against the true distance (in marker
    sides), and the inward corner offset of every marker against its side in pixels."""
    plt = pyplot()
    figure, (pairs, corners) = plt.subplots(1, 2, figsize=(11, 4.2))
    pose = board_pose(gray, camera, board)
    for refinement in refinements:
        poses = PoseEstimator(camera, board.marker_m, board.dictionary, refinement, gamma).detect(gray)
        check = layout_check({p.marker_id: p.tvec for p in poses}, board)
        summary = check.summary()
        pairs.scatter(check.true_m / board.marker_m, check.ratios, s=9, alpha=0.7,
                      label=f"{refinement}: mean {summary['mean_error_pct']:+.2f} %, scale-free median "
                            f"{summary['median_residual_pct']:.2f} %")
        offsets = marker_offsets(poses, camera, board, pose)
        sides = {p.marker_id: p.side_px for p in poses}
        corners.scatter([sides[i] for i in offsets], list(offsets.values()), s=14,
                        label=f"{refinement}: mean {np.mean(list(offsets.values())):.2f} px")
    squares = float(np.mean(black_square_offsets(gray, camera, board, pose, gamma)))
    corners.axhline(squares, color="k", ls="--", lw=1, label=f"black squares, edge fit: {squares:.2f} px")
    corners.axhline(0, color="grey", lw=0.5)
    pairs.axhline(1, color="grey", lw=0.5)
    pairs.set(xlabel="true distance between marker centres (marker sides)", ylabel="measured / true",
              title=f"{len(check.ids)} markers, {len(check.ratios)} pairs, each marker's own pose")
    corners.set(xlabel="marker side (px)", ylabel="corners inside the saddles' prediction (px)",
                title=f"board pose from {pose.corners} saddles, rms {pose.rms_px:.2f} px")
    pairs.legend(fontsize=7)
    corners.legend(fontsize=7)
    return save_png(figure, path)
