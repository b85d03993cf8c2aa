"""What an FLS's camera can see: the field of view of its lens, for the three camera mounts.

An FLS carries its camera looking up ("top", optical axis +Z), down ("bottom", −Z) or sideways ("side", horizontal).
The FLS stays level but can yaw freely, so the rule per mount is:
  top / bottom  the FLS yaws until the target lies on the image's horizontal axis; the target is seen if its angle from
                the optical axis is at most HFoV/2 (the larger half-angle; the image corners are not used)
  side          the FLS yaws the camera toward the target's azimuth; the target is seen if its elevation above or below
                the horizontal is at most VFoV/2. A target straight above or below is never seen by a side camera.
Vectors point from the observer to the target in the show frame (Z up, metres). Range does not enter here (a
marker too small or out of focus is the sensor model's business) and a zero vector is never seen.

Camera types are the strings of `CAMERA_TYPES` or their indices 0/1/2. The planner's `planner.plan.CAMERA_TYPES` must be
the same tuple in the same order (a test checks it), since plans store the index.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sensing.cameras import CAMERAS, Camera
from swarical.errors import UserError

CAMERA_TYPES = ("top", "side", "bottom")
TOP, SIDE, BOTTOM = range(3)


@dataclass(frozen=True)
class Lens:
    """A lens's field of view, degrees, horizontal and vertical (full angles)."""

    name: str
    hfov_deg: float
    vfov_deg: float

    @classmethod
    def of_camera(cls, camera: Camera) -> Lens:
        return cls(camera.name, camera.hfov_deg, camera.vfov_deg)


# "wide"/"regular": the authors' 720p calibration (cropped sensor mode, H≈75°/47°); "-datasheet": the full sensor.
LENSES: dict[str, Lens] = {name: Lens.of_camera(camera) for name, camera in CAMERAS.items()}
LENSES["wide-datasheet"] = Lens("wide-datasheet", 102.0, 67.0)
LENSES["regular-datasheet"] = Lens("regular-datasheet", 66.0, 41.0)


def get_lens(spec: str | Lens | Camera) -> Lens:
    if isinstance(spec, Lens):
        return spec
    if isinstance(spec, Camera):
        return Lens.of_camera(spec)
    if spec not in LENSES:
        raise UserError(f"lens {spec!r}: expected one of {', '.join(LENSES)}")
    return LENSES[spec]


def camera_codes(camera_types, n: int | None = None) -> np.ndarray:
    """(n,) int8 indices into CAMERA_TYPES from strings or ints (a single value is broadcast to n rows)."""
    arr = np.asarray(camera_types)
    if arr.dtype.kind in "iu":
        codes = arr.astype(np.int8)
        if codes.size and (codes.min() < 0 or codes.max() >= len(CAMERA_TYPES)):
            raise UserError(f"camera type codes must be 0..{len(CAMERA_TYPES) - 1} ({'/'.join(CAMERA_TYPES)})")
    elif arr.dtype.kind in "UO":
        names, inverse = np.unique(arr.astype(str), return_inverse=True)
        unknown = sorted(set(names) - set(CAMERA_TYPES))
        if unknown:
            raise UserError(f"camera type {unknown[0]!r}: expected one of {', '.join(CAMERA_TYPES)}")
        codes = np.array([CAMERA_TYPES.index(name) for name in names], dtype=np.int8)[inverse.reshape(arr.shape)]
    else:
        raise UserError(f"camera types must be strings or integer codes, not {arr.dtype}")
    if n is not None:
        codes = np.broadcast_to(codes.reshape(-1) if codes.ndim else codes, (n,))
    return codes


def cosine_from_up(vectors: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """((n,) cosine of the angle between each (n, 3) vector and +Z, (n,) bool: the vector is not zero); a zero
    vector gets cosine 0 (no NaN) and is seen by no camera."""
    norm = np.sqrt(np.einsum("ij,ij->i", vectors, vectors))
    nonzero = norm > 0
    return np.divide(vectors[:, 2], norm, out=np.zeros_like(norm), where=nonzero), nonzero


def camera_sees(camera_types, vectors: np.ndarray, lens: str | Lens | Camera) -> np.ndarray:
    """(n,) bool: which targets lie in the field of view of the observer's camera (rules in the module docstring).

    camera_types: (n,) strings or int codes, or one value for all rows; vectors: (n, 3) observer → target, metres.
    """
    lens = get_lens(lens)
    v = np.asarray(vectors, dtype=float).reshape(-1, 3)
    cos_up, nonzero = cosine_from_up(v)
    cos_half_h = math.cos(math.radians(lens.hfov_deg / 2))
    sin_half_v = math.sin(math.radians(lens.vfov_deg / 2))
    code = single_code(camera_types)
    if code == TOP:
        sees = cos_up >= cos_half_h
    elif code == BOTTOM:
        sees = -cos_up >= cos_half_h
    elif code == SIDE:
        sees = np.abs(cos_up) <= sin_half_v
    else:
        codes = camera_codes(camera_types, v.shape[0])
        sees = np.where(codes == TOP, cos_up >= cos_half_h,
                        np.where(codes == BOTTOM, -cos_up >= cos_half_h, np.abs(cos_up) <= sin_half_v))
    return sees & nonzero


def depth_along_axis(camera_types, vectors: np.ndarray) -> np.ndarray:
    """(n,) distance along the optical axis of each row's camera (for a side camera yawed toward the target: the
    horizontal distance), metres; negative when the target is behind the camera."""
    v = np.asarray(vectors, dtype=float).reshape(-1, 3)
    code = single_code(camera_types)
    if code == TOP:
        return v[:, 2].copy()
    if code == BOTTOM:
        return -v[:, 2]
    if code == SIDE:
        return np.hypot(v[:, 0], v[:, 1])
    codes = camera_codes(camera_types, v.shape[0])
    return np.where(codes == TOP, v[:, 2], np.where(codes == BOTTOM, -v[:, 2], np.hypot(v[:, 0], v[:, 1])))


def single_code(camera_types) -> int | None:
    """The code of a single camera type given as a string or an integer code (the emulated camera's case, once per
    frame: the per-row selection is then not needed; the simulator passes the plan's int8 codes), else None."""
    if isinstance(camera_types, str):
        return CAMERA_TYPES.index(camera_types) if camera_types in CAMERA_TYPES else None
    if isinstance(camera_types, int | np.integer) and 0 <= camera_types < len(CAMERA_TYPES):
        return int(camera_types)
    return None  # several, or a bad name or code (which `camera_codes` names in its error)
