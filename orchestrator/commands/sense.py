"""`hub sense IMAGE --camera wide --marker-mm 4.7 [--json]`: ArUco marker poses in one photograph; with `--board`,
the single-marker poses are checked against a printed ChArUco board's layout."""

from __future__ import annotations

import argparse

HELP = "detect ArUco markers in an image and print their poses (--json: one JSON object)"


def _board_shape(text: str) -> tuple[int, int]:
    columns, _, rows = text.lower().partition("x")
    try:
        shape = int(columns), int(rows)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected COLUMNSxROWS such as 5x7, got {text!r}") from None
    if min(shape) < 2:
        raise argparse.ArgumentTypeError(f"expected at least 2x2 squares, got {text!r}")
    return shape


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("image", metavar="IMAGE", help="image file (any format OpenCV reads)")
    parser.add_argument("--camera", default="wide", help="camera preset (wide, regular, wide-datasheet, "
                        "regular-datasheet) or OpenCV calibration file (.yaml/.xml, or .json[#ENTRY]); a file without "
                        "image_width/image_height takes the image's size; default wide")
    parser.add_argument("--marker-mm", type=float, default=4.7, help="printed side of the black square (default 4.7)")
    parser.add_argument("--dictionary", default="DICT_4X4_50", help="ArUco dictionary (default DICT_4X4_50)")
    parser.add_argument("--refinement", choices=("edges", "subpix", "authors", "none"), default="edges",
                        help="corner refinement: SUBPIX then half-level edge fit (default), OpenCV's relative SUBPIX, "
                        "the paper's fixed 11x11, none")
    parser.add_argument("--gamma", type=float, default=1.0, help="the image's tone curve for --refinement edges: pixel "
                        "value proportional to light^(1/GAMMA); default 1, linear, as rendered")
    parser.add_argument("--board", type=_board_shape, metavar="COLSxROWS",
                        help="the markers are on a ChArUco board of this many squares (OpenCV's layout): check the "
                        "single-marker poses against it")
    parser.add_argument("--square-mm", type=float, help="the board's square side (with --board)")
    parser.add_argument("--figure", metavar="PNG", help="with --board: plot the check for each refinement")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def run(args: argparse.Namespace) -> int:
    import json
    from pathlib import Path

    import cv2

    from sensing.board import Board, board_report
    from sensing.board_figure import write_board_figure
    from sensing.cameras import get_camera
    from sensing.pose import PoseEstimator
    from swarical.errors import UserError

    if (args.board is None) != (args.square_mm is None) or (args.figure and args.board is None):
        raise UserError("--board COLSxROWS and --square-mm go together, and --figure needs them")
    image = cv2.imread(args.image, cv2.IMREAD_GRAYSCALE)
    if image is None:
        raise UserError(f"{args.image}: not an image file OpenCV can read")
    camera = get_camera(args.camera, image_size=(image.shape[1], image.shape[0]))
    if (image.shape[1], image.shape[0]) != (camera.width, camera.height):
        raise UserError(f"{args.image}: image is {image.shape[1]}x{image.shape[0]} but camera {camera.name!r} is "
                        f"calibrated for {camera.width}x{camera.height}")
    poses = PoseEstimator(camera, args.marker_mm / 1000.0, args.dictionary, args.refinement, args.gamma).detect(image)
    report = {}
    if args.board is not None:
        board = Board(*args.board, args.square_mm / 1000.0, args.marker_mm / 1000.0, args.dictionary)
        report = board_report(image, camera, board, poses, args.gamma)
        if args.figure:
            write_board_figure(Path(args.figure), image, camera, board, gamma=args.gamma)
    if args.json:
        print(json.dumps({"markers": [p.to_json() for p in poses], **({"board": report} if report else {})}))
        return 0
    print(f"{args.image}: {len(poses)} marker(s), camera {camera.name}, {args.marker_mm:g} mm, {args.refinement}")
    for p in poses:
        x, y, z = p.tvec * 1000
        roll, pitch, yaw = p.rpy_deg
        print(f"  id {p.marker_id}: {p.distance_m * 1000:.2f} mm at ({x:.2f}, {y:.2f}, {z:.2f}) mm, "
              f"rpy ({roll:.2f}, {pitch:.2f}, {yaw:.2f}) deg, reprojection {p.reprojection_px:.3f} px, "
              f"ambiguity {p.ambiguity:.2f}, side {p.side_px:.1f} px")
    if report:
        print("  board: " + ", ".join(f"{key} {value}" for key, value in report.items()))
    return 0
