"""Sensor error models: what a camera measurement of a neighbour returns, and whether the neighbour is seen at all.

Every model answers for many observer→target pairs at once (the simulator measures thousands per virtual second):
`measure(true_vectors, cameras, rng)` takes the true vectors from observer to target, (n, 3) metres in the show frame,
and the observer's camera type per pair ("top", "side" or "bottom", or their codes 0/1/2), and returns the measured
vectors (n, 3) and a visibility mask (n,). Rows that are not visible hold NaN. All randomness comes from the `rng`.

Models: `ExactSensor` (no error), `ReferenceBiasSensor` (the reference's fixed +1.13537 %), `MarkerSensor` (the
distance-dependent model of SENSING.md, parameters in `MarkerModelParams`). `make_sensor(name, **options)` builds any
of them by name; see its docstring for the names and options.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Protocol

import numpy as np

from sensing.cameras import Camera, get_camera
from sensing.visibility import camera_sees, depth_along_axis
from swarical import portable
from swarical.errors import UserError

# The reference implementation's wide-lens calibration points (distance cm, error %), fitted by a quadratic and
# lowered by 0.015 on the constant term, then always evaluated at 7 cm (SPEC.md 3.4).
_REFERENCE_WIDE_POINTS = ((20, 30.46), (15, 11.68), (10, 5.82), (7.5, 0.893333), (5, 2.14), (4.5, 5.4),
                          (4.25, 4.16471), (4, 6.05))
_REFERENCE_DISTANCE_CM = 7.0


def reference_error_fraction(distance_cm: float = _REFERENCE_DISTANCE_CM) -> float:
    """e(ρ) of the reference's wide-lens curve as a fraction; e(7 cm) = 0.0113537."""
    d, pct = np.array(_REFERENCE_WIDE_POINTS, dtype=float).T
    a, b, c = np.polyfit(d, pct / 100.0, 2)
    return float(a * distance_cm**2 + b * distance_cm + c - 0.015)


class SensorModel(Protocol):
    """What the simulator and the agents' emulated cameras call."""

    name: str

    def measure(self, true_vectors: np.ndarray, cameras: np.ndarray,
                rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]: ...


@dataclass(frozen=True)
class ExactSensor:
    """No error at all; visible up to `max_range_m` (None: no range limit) and, if `camera` is given, only what that
    camera sees (`CameraVisibility`: field of view, marker large enough and in focus)."""

    max_range_m: float | None = None
    name: str = "none"
    camera: CameraVisibility | None = None

    def measure(self, true_vectors: np.ndarray, cameras: np.ndarray,
                rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        vectors = np.array(true_vectors, dtype=float, copy=True).reshape(-1, 3)
        visible = _within(vectors, self.max_range_m)
        if self.camera is not None:
            visible &= self.camera.sees(vectors, cameras)
        vectors[~visible] = np.nan
        return vectors, visible


@dataclass(frozen=True)
class ReferenceBiasSensor:
    """The reference's model: every vector lengthened by e(7 cm) = 1.13537 %, no noise; visible within 8 cm (and, if
    `camera` is given, only what that camera sees)."""

    max_range_m: float | None = 0.08
    bias: float = reference_error_fraction()
    name: str = "reference"
    camera: CameraVisibility | None = None

    def measure(self, true_vectors: np.ndarray, cameras: np.ndarray,
                rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        true = np.asarray(true_vectors, dtype=float).reshape(-1, 3)
        vectors = true * (1.0 + self.bias)
        visible = _within(true, self.max_range_m)
        if self.camera is not None:
            visible &= self.camera.sees(true, cameras)
        vectors[~visible] = np.nan
        return vectors, visible


def _within(vectors: np.ndarray, max_range_m: float | None) -> np.ndarray:
    if max_range_m is None:
        return np.ones(vectors.shape[0], dtype=bool)
    return np.einsum("ij,ij->i", vectors, vectors) <= max_range_m * max_range_m


REFERENCE_MARKER_M = 0.0047


@dataclass(frozen=True)
class MarkerModelParams:
    """Every number of the distance-dependent model (SENSING.md "A sensor error model that fits the sweep").

    All terms are functions of the marker's side in pixels, L = fx·s/Z (s printed side, Z depth along the axis):
      detection   σ((L − min_side_px)/min_side_width_px) × σ((Z − Z50(s))/w(s)), the second factor being the near-focus
                  cut-off with Z50(s) = Zmin − (Zmin − near_z50_m)·s/s_ref and w(s) = near_width_m·s/s_ref (s_ref =
                  4.7 mm; Zmin the camera's minimum focus; no cut-off if near_width_m is 0)
      range       error in % of range ~ N(range_bias_pct + range_bias_coef·L^−range_bias_exp,
                                          sqrt(range_sd_floor_pct² + (range_sd_coef·L^−range_sd_exp)²))
      lateral     per image axis ~ N(0, (Z/fx)·lateral_coef_px·L^−lateral_exp) metres
      tilt        about each in-plane marker axis ~ N(0, tilt_coef_deg·(fx/L²)^tilt_exp)
      yaw         (in-plane) ~ N(0, yaw_coef_deg·L^−yaw_exp)
    """

    min_side_px: float = 13.5
    min_side_width_px: float = 0.93
    near_z50_m: float = 0.0463
    near_width_m: float = 0.00141
    range_bias_pct: float = -0.21
    range_bias_coef: float = 32.2
    range_bias_exp: float = 1.0
    range_sd_floor_pct: float = 0.016
    range_sd_coef: float = 133.0
    range_sd_exp: float = 1.91
    lateral_coef_px: float = 0.566
    lateral_exp: float = 0.516
    tilt_coef_deg: float = 3.37
    tilt_exp: float = 0.625
    yaw_coef_deg: float = 8.14
    yaw_exp: float = 0.97
    source: str = "SENSING.md"

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict, source: str) -> MarkerModelParams:
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise UserError(f"{source}: unknown sensor model parameter {unknown[0]!r}")
        try:
            values = {k: (str(v) if k == "source" else float(v)) for k, v in data.items()}
        except (TypeError, ValueError):
            raise UserError(f"{source}: sensor model parameters must be numbers") from None
        return cls(**values)


# The near-focus cut-off fitted to the paper's detection rates (4.7 mm marker), per lens.
_NEAR_FOCUS = {"regular": (0.0808, 0.00188), "wide": (0.0463, 0.00141)}
# The paper's measured curve (Figure 7, 4.7 mm): mean error % = −2.84 + 14.69·(30/L)^2.1.
PAPER_RANGE_BIAS = {"range_bias_pct": -2.84, "range_bias_coef": 14.69 * 30.0**2.1, "range_bias_exp": 2.1}


def default_params(camera: Camera, **overrides) -> MarkerModelParams:
    """The SENSING.md model for this camera: the near-focus cut-off of its lens (a lens other than the two presets
    gets the wide lens's cut-off scaled by its minimum focus; none if the minimum focus is unknown)."""
    base = camera.name.removesuffix("-datasheet")
    if base in _NEAR_FOCUS:
        z50, width = _NEAR_FOCUS[base]
    else:
        wide_z50, wide_width = _NEAR_FOCUS["wide"]
        scale = camera.min_focus_m / 0.050
        z50, width = wide_z50 * scale, wide_width * scale
    return replace(MarkerModelParams(near_z50_m=z50, near_width_m=width), **overrides)


def _sigmoid(x: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + portable.tanh(0.5 * x))


@dataclass(frozen=True)
class MarkerErrors:
    """The model's error statistics for markers seen head-on at the given depths ((n,) arrays; % of range, metres,
    degrees). `detection` includes the near-focus cut-off but not the field of view."""

    depth_m: np.ndarray
    side_px: np.ndarray
    detection: np.ndarray
    range_mean_pct: np.ndarray
    range_sd_pct: np.ndarray
    lateral_sd_m: np.ndarray
    tilt_sd_deg: np.ndarray
    yaw_sd_deg: np.ndarray


@dataclass(frozen=True)
class CameraVisibility:
    """What one camera sees of a marker of printed side `marker_m`: its field of view, then whether the marker is
    large enough in pixels and in focus (`MarkerModelParams` detection terms)."""

    camera: Camera
    marker_m: float = REFERENCE_MARKER_M
    params: MarkerModelParams = field(default_factory=MarkerModelParams)

    def errors(self, depth_m) -> MarkerErrors:
        """Detection probability and error spreads at these depths (at Z ≤ 0: never detected, errors NaN)."""
        p, cam = self.params, self.camera
        z = np.asarray(depth_m, dtype=float)
        side, inv, detection, bias, sd, lateral = self.range_errors(z)
        with np.errstate(invalid="ignore"):
            tilt = p.tilt_coef_deg * portable.power(cam.fx * inv * inv, p.tilt_exp)
            yaw = p.yaw_coef_deg * portable.power(inv, p.yaw_exp)
        return MarkerErrors(z, side, detection, bias, sd, lateral, tilt, yaw)

    def range_errors(self, z: np.ndarray) -> tuple[np.ndarray, ...]:
        """(side px, 1/side, detection, range mean %, range sd %, lateral sd m) at depths `z`: the terms a
        measurement draws from (an emulated camera takes thousands of frames a second, so the angles are left out)."""
        p, cam = self.params, self.camera
        side = np.divide(cam.fx * self.marker_m, z, out=np.zeros_like(z), where=z > 0)
        inv = np.divide(1.0, side, out=np.full_like(side, np.nan), where=side > 0)
        detection = np.where(side > 0, _sigmoid((side - p.min_side_px) / p.min_side_width_px) * self._in_focus(z), 0.0)
        with np.errstate(invalid="ignore"):
            bias = p.range_bias_pct + p.range_bias_coef * portable.power(inv, p.range_bias_exp)
            sd = np.hypot(p.range_sd_floor_pct, p.range_sd_coef * portable.power(inv, p.range_sd_exp))
            lateral = (z / cam.fx) * p.lateral_coef_px * portable.power(inv, p.lateral_exp)
        return side, inv, detection, bias, sd, lateral

    def _in_focus(self, z: np.ndarray) -> np.ndarray:
        p, ratio = self.params, self.marker_m / REFERENCE_MARKER_M
        width = p.near_width_m * ratio
        if width <= 0:
            return np.ones_like(z)
        z_min = self.camera.min_focus_m
        z50 = z_min - (z_min - p.near_z50_m) * ratio
        return _sigmoid((z - z50) / width)

    def detection_probability(self, vectors: np.ndarray, cameras) -> np.ndarray:
        """(n,) probability that the marker at the end of each vector is detected (0 outside the field of view)."""
        v = np.asarray(vectors, dtype=float).reshape(-1, 3)
        fov = camera_sees(cameras, v, self.camera)
        return np.where(fov, self.errors(depth_along_axis(cameras, v)).detection, 0.0)

    def sees(self, vectors: np.ndarray, cameras) -> np.ndarray:
        """(n,) bool, deterministic: in the field of view and detected at least half the time."""
        return self.detection_probability(vectors, cameras) >= 0.5


@dataclass(frozen=True)
class MarkerSensor:
    """The distance-dependent model: detection drawn with the camera's detection probability, range error along the
    line of sight, lateral error across it. With `mean=True` it is deterministic: seen iff the detection probability
    is at least 1/2, and every vector lengthened by the mean range error. With `fov=False` the field of view is
    ignored (the camera is taken to point straight at every target, depth = distance); `max_range_m` caps the range
    on top of the model's own detection."""

    visibility: CameraVisibility
    mean: bool = False
    name: str = "model"
    fov: bool = True
    max_range_m: float | None = None

    def measure(self, true_vectors: np.ndarray, cameras: np.ndarray,
                rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        true = np.asarray(true_vectors, dtype=float).reshape(-1, 3)
        n = true.shape[0]
        fov = _within(true, self.max_range_m)
        if self.fov:
            fov &= camera_sees(cameras, true, self.visibility.camera)
            depth = depth_along_axis(cameras, true)
        else:
            depth = np.sqrt(np.einsum("ij,ij->i", true, true))
        # The error terms only for what is in view (the rest is never seen); the draws for every row, so that a
        # camera's stream does not depend on what it happened to see. Row by row the same numbers either way.
        rows = np.flatnonzero(fov)
        seen = true[rows]
        _side, _inv, detection, range_mean_pct, range_sd_pct, lateral_sd_m = self.visibility.range_errors(depth[rows])
        if self.mean:
            detected = detection >= 0.5
            measured_rows = seen * (1.0 + range_mean_pct / 100.0)[:, None]
        else:
            draws = rng.random(n)
            noise = rng.standard_normal((n, 4))[rows]
            detected = draws[rows] < detection
            pct = range_mean_pct + range_sd_pct * noise[:, 0]
            measured_rows = seen * (1.0 + pct / 100.0)[:, None] + _across(seen, noise[:, 1:], lateral_sd_m)
        visible = np.zeros(n, dtype=bool)
        visible[rows[detected]] = True
        measured = np.full((n, 3), np.nan)
        measured[rows[detected]] = measured_rows[detected]
        return measured, visible


def _across(vectors: np.ndarray, gauss: np.ndarray, sd: np.ndarray) -> np.ndarray:
    """Isotropic Gaussian offsets (sd per axis) in the plane perpendicular to each vector."""
    norm = np.sqrt(np.einsum("ij,ij->i", vectors, vectors))
    unit = np.divide(vectors, norm[:, None], out=np.zeros_like(vectors), where=norm[:, None] > 0)
    g = np.where(np.isfinite(sd), sd, 0.0)[:, None] * gauss
    return g - np.einsum("ij,ij->i", g, unit)[:, None] * unit


FITTED_DIR = Path(__file__).resolve().parent / "models"


def load_fitted(spec: str) -> tuple[MarkerModelParams, str]:
    """A fitted model file (JSON written by `sensing.fit`), by path or by name in sensing/models/; returns its
    parameters and the camera it was fitted for."""
    path = Path(spec)
    if not path.is_file():
        path = FITTED_DIR / f"{spec}.json"
    if not path.is_file():
        names = sorted(p.stem for p in FITTED_DIR.glob("*.json"))
        raise UserError(f"fitted sensor model {spec!r}: no such file, and not one of {', '.join(names) or 'none'}")
    try:
        data = json.loads(path.read_text())
        params, camera = data["params"], str(data["camera"])
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise UserError(f"{path}: not a fitted sensor model file (expected 'params' and 'camera': {exc})") from None
    return MarkerModelParams.from_dict(params, str(path)), camera


SENSOR_NAMES = ("none", "reference", "model", "paper", "fitted:<file or name>")


def make_sensor(name: str, *, camera: str | Camera | None = None, marker_mm: float = REFERENCE_MARKER_M * 1000,
                visibility: str | None = None, max_range_m: float | None = None, mean: bool = False) -> SensorModel:
    """A sensor model by name.

    none        exact vectors; seen only what `camera` can see (FoV, marker large enough, in focus: deterministic)
    reference   the reference's fixed +1.13537 %, seen within 8 cm (the reference's rule)
    model       SENSING.md's distance-dependent model for `camera` and a `marker_mm` marker
    paper       the same, with the mean range error of the paper's own measured curve
    fitted:X    the distance-dependent model with parameters fitted by `hub calibrate` (file X, or name X in
                sensing/models/); its camera is the one it was fitted for unless `camera` is given
    Options: camera (preset name, calibration file or Camera; default "wide"), marker_mm (default 4.7),
    visibility "camera" (the camera's own, the default but for "reference") or "unlimited" (for none and reference:
    everything within max_range_m; for the distance-dependent models: no field of view, detection by distance only),
    max_range_m, mean (deterministic mean errors of the distance-dependent models).
    """
    kind, _, arg = name.partition(":")
    if visibility not in (None, "camera", "unlimited"):
        raise UserError(f"sensor visibility {visibility!r}: expected 'camera' or 'unlimited'")
    if marker_mm <= 0 or not math.isfinite(marker_mm):
        raise UserError(f"marker size {marker_mm} mm: expected a positive number")
    if kind == "fitted" and arg:
        params, fitted_camera = load_fitted(arg)
        cam = get_camera(camera if camera is not None else fitted_camera)
    elif kind in ("none", "reference", "model", "paper") and not arg:
        cam = get_camera(camera if camera is not None else "wide")
        params = default_params(cam, **(PAPER_RANGE_BIAS if kind == "paper" else {}))
    else:
        raise UserError(f"sensor {name!r}: expected one of {', '.join(SENSOR_NAMES)}")
    seen = CameraVisibility(cam, marker_mm / 1000.0, params)
    if kind in ("none", "reference"):
        own = visibility == "camera" or (visibility is None and kind == "none")
        limit = max_range_m if max_range_m is not None or kind == "none" else 0.08
        sensor_cls = ExactSensor if kind == "none" else ReferenceBiasSensor
        return sensor_cls(max_range_m=limit, camera=seen if own else None)
    return MarkerSensor(seen, mean=mean, name=name, fov=visibility != "unlimited", max_range_m=max_range_m)
