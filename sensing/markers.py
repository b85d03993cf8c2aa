"""ArUco markers: dictionaries by name, and the marker's own coordinate frame shared by renderer and pose estimator.

The marker frame (OpenCV's): origin at the centre of the black square, x to the right, y up, z out of the printed
face toward the viewer. Corner order is ArUco's: top-left, top-right, bottom-right, bottom-left.
"""

from __future__ import annotations

import cv2
import numpy as np

from swarical.errors import UserError

DEFAULT_DICTIONARY = "DICT_4X4_50"


def get_dictionary(name: str) -> cv2.aruco.Dictionary:
    """A predefined ArUco dictionary by its OpenCV name (DICT_4X4_50 … DICT_APRILTAG_36h11)."""
    code = getattr(cv2.aruco, name, None) if name.startswith("DICT_") else None
    if not isinstance(code, int):
        raise UserError(f"ArUco dictionary {name!r}: expected an OpenCV name such as DICT_4X4_50 or DICT_6X6_250")
    return cv2.aruco.getPredefinedDictionary(code)


def cells_across(dictionary: cv2.aruco.Dictionary) -> int:
    """Cells across the black square: the data bits plus a one-cell black border on each side."""
    return int(dictionary.markerSize) + 2


def object_points(side_m: float) -> np.ndarray:
    """(4, 3) float64: the square's corners in the marker frame, ArUco corner order."""
    h = side_m / 2.0
    return np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])
