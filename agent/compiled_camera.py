"""The emulated camera's frame through the distance-dependent sensor model, compiled with numba.

`sensing.error_models.MarkerSensor.measure` is the model's definition, in numpy: some sixty array operations on the
~14 rows of one frame, each costing more to call than to compute, and the camera was the largest share of a
model-sensor simulation (docs/BENCHMARKS.md "Compiled camera frame"). This is the same arithmetic, row by row, giving
the same bits: the C library's `pow`, `tanh` and `hypot` (what `swarical.portable` and numpy's hypot call), numpy's
order for the three-term dot products of `einsum("ij,ij->i")` (lanes of two: (x0·y0 + x2·y2) + x1·y1), no fastmath.
The random draws stay in numpy (`numpy.random.Generator`), made before the frame in the model's order.
tests/agent/test_compiled_camera.py checks it against the numpy model bit for bit; sensing stays free of numba, so the
planner does not import it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from agent.compiled import dot3
from sensing.error_models import REFERENCE_MARKER_M, MarkerSensor
from sensing.visibility import BOTTOM, TOP, camera_codes, get_lens, single_code


@njit(cache=True, inline="always")
def _sigmoid(x: float) -> float:
    return 0.5 * (1.0 + math.tanh(0.5 * x))


@njit(cache=True)
def _frame(true: np.ndarray, codes: np.ndarray, limits: np.ndarray, terms: np.ndarray, mean: bool,
           draws: np.ndarray, noise: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """`limits`: (use the field of view, cos(HFoV/2), sin(VFoV/2), cap on the range or NaN for none); `terms`: the
    model's numbers in `_terms`' order. Returns the measured vectors (NaN where not seen) and the visibility mask."""
    use_fov, cos_half_h, sin_half_v, cap = limits[0] != 0.0, limits[1], limits[2], limits[3]
    fx_marker, fx, min_px, width_px, z50, focus_w = terms[0], terms[1], terms[2], terms[3], terms[4], terms[5]
    bias_pct, bias_coef, bias_exp = terms[6], terms[7], terms[8]
    sd_floor, sd_coef, sd_exp, lat_coef, lat_exp = terms[9], terms[10], terms[11], terms[12], terms[13]
    n = true.shape[0]
    measured = np.full((n, 3), np.nan)
    visible = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        v0, v1, v2 = true[i, 0], true[i, 1], true[i, 2]
        dot = dot3(v0, v1, v2, v0, v1, v2)
        if not math.isnan(cap) and not dot <= cap * cap:
            continue
        if use_fov:
            norm = math.sqrt(dot)
            if not norm > 0:
                continue
            cos_up = v2 / norm
            code = codes[i]
            if code == TOP:
                sees, z = cos_up >= cos_half_h, v2
            elif code == BOTTOM:
                sees, z = -cos_up >= cos_half_h, -v2
            else:
                sees, z = abs(cos_up) <= sin_half_v, math.hypot(v0, v1)
            if not sees:
                continue
        else:
            z = math.sqrt(dot)
        side = fx_marker / z if z > 0 else 0.0
        if not side > 0:
            continue  # never detected: detection 0
        inv = 1.0 / side
        detection = _sigmoid((side - min_px) / width_px) * (_sigmoid((z - z50) / focus_w) if focus_w > 0 else 1.0)
        range_mean = bias_pct + bias_coef * inv ** bias_exp
        if mean:
            if not detection >= 0.5:
                continue
            factor = 1.0 + range_mean / 100.0
            a0 = a1 = a2 = 0.0
        else:
            if not draws[i] < detection:
                continue
            range_sd = math.hypot(sd_floor, sd_coef * inv ** sd_exp)
            lateral = (z / fx) * lat_coef * inv ** lat_exp
            factor = 1.0 + (range_mean + range_sd * noise[i, 0]) / 100.0
            length = math.sqrt(dot)
            u0, u1, u2 = (v0 / length, v1 / length, v2 / length) if length > 0 else (0.0, 0.0, 0.0)
            s = lateral if math.isfinite(lateral) else 0.0
            g0, g1, g2 = s * noise[i, 1], s * noise[i, 2], s * noise[i, 3]
            along = dot3(g0, g1, g2, u0, u1, u2)
            a0, a1, a2 = g0 - along * u0, g1 - along * u1, g2 - along * u2
        measured[i, 0] = v0 * factor + a0
        measured[i, 1] = v1 * factor + a1
        measured[i, 2] = v2 * factor + a2
        visible[i] = True
    return measured, visible


def _terms(sensor: MarkerSensor) -> tuple[np.ndarray, np.ndarray]:
    """A sensor's numbers as `_frame` takes them (computed in Python, as the numpy model computes them)."""
    seen, p = sensor.visibility, sensor.visibility.params
    lens = get_lens(seen.camera)
    ratio = seen.marker_m / REFERENCE_MARKER_M
    focus_width = p.near_width_m * ratio
    z_min = seen.camera.min_focus_m
    z50 = z_min - (z_min - p.near_z50_m) * ratio if focus_width > 0 else math.nan
    cap = math.nan if sensor.max_range_m is None else sensor.max_range_m
    limits = np.array([float(sensor.fov), math.cos(math.radians(lens.hfov_deg / 2)),
                       math.sin(math.radians(lens.vfov_deg / 2)), cap])
    terms = np.array([seen.camera.fx * seen.marker_m, seen.camera.fx, p.min_side_px, p.min_side_width_px,
                      z50, focus_width,
                      p.range_bias_pct, p.range_bias_coef, p.range_bias_exp, p.range_sd_floor_pct, p.range_sd_coef,
                      p.range_sd_exp, p.lateral_coef_px, p.lateral_exp])
    return limits, terms


class CompiledMarkerSensor:
    """A `MarkerSensor` measuring through `_frame`: the same vectors from the same draws, several times faster."""

    def __init__(self, sensor: MarkerSensor) -> None:
        self.model = sensor
        self.name = sensor.name
        self.max_range_m = sensor.max_range_m
        self._limits, self._terms = _terms(sensor)
        self._codes: dict[tuple[int, int], np.ndarray] = {}  # (n, camera code) -> n codes (read by `_frame` only)

    def measure(self, true_vectors: np.ndarray, cameras, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        true = np.ascontiguousarray(true_vectors, dtype=float).reshape(-1, 3)
        n = true.shape[0]
        code = single_code(cameras)
        if code is None:
            codes = np.ascontiguousarray(camera_codes(cameras, n))
        else:
            codes = self._codes.get((n, code))
            if codes is None:
                codes = self._codes[(n, code)] = np.full(n, code, dtype=np.int8)
        if self.model.mean:
            draws, noise = np.empty(0), np.empty((0, 4))
        else:
            draws, noise = rng.random(n), rng.standard_normal((n, 4))
        return _frame(true, codes, self._limits, self._terms, self.model.mean, draws, noise)
