"""Fit the distance-dependent sensor model (`MarkerModelParams`) to a calibration sweep, and save it as a small JSON
file that `make_sensor("fitted:<file or name>")` loads.

Everything is fitted against the marker's side in pixels L (SENSING.md): detection by maximum likelihood over every
image (size term and near-focus term together), the range error's mean and spread by least squares over the
(marker size, distance) groups, and the lateral, tilt and yaw spreads as power laws of their groups' RMS.
"""

from __future__ import annotations

import json
import math
from collections import defaultdict
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from scipy.optimize import curve_fit, minimize

from sensing.cameras import Camera
from sensing.error_models import REFERENCE_MARKER_M, MarkerModelParams, default_params
from sensing.sweep import SweepRow
from swarical.errors import UserError
from swarical.files import atomic_output

FORMAT = "swarical-sensor-model/1"
MIN_GROUP = 3


@dataclass(frozen=True)
class GroupStats:
    """One (marker size, distance) group of a sweep for one refinement ((n,) arrays over groups)."""

    marker_mm: np.ndarray
    distance_mm: np.ndarray
    side_px: np.ndarray
    detection: np.ndarray
    count: np.ndarray
    error_mean_pct: np.ndarray
    error_sd_pct: np.ndarray
    lateral_rms_px: np.ndarray
    tilt_rms_deg: np.ndarray
    yaw_rms_deg: np.ndarray


def group_stats(rows: list[SweepRow], camera: Camera, refinement: str) -> GroupStats:
    groups: dict[tuple[float, float], list[SweepRow]] = defaultdict(list)
    for row in rows:
        if row.refinement == refinement:
            groups[(row.marker_mm, row.distance_mm)].append(row)
    if not groups:
        raise UserError(f"the sweep has no rows for refinement {refinement!r}")
    out = defaultdict(list)
    for (marker, distance), members in sorted(groups.items()):
        seen = [r for r in members if r.detected]
        err = np.array([r.error_pct for r in seen])
        lat = np.array([[r.lateral_x_mm, r.lateral_y_mm] for r in seen]).reshape(-1, 2)
        lat_px = lat * camera.fx / np.array([r.depth_mm for r in seen]).reshape(-1, 1)
        tilt = np.array([[r.tilt_x_deg, r.tilt_y_deg] for r in seen]).reshape(-1, 2)
        yaw = np.array([r.yaw_deg for r in seen])
        for key, value in (("marker_mm", marker), ("distance_mm", distance),
                           ("side_px", np.mean([r.side_px for r in members])),
                           ("detection", len(seen) / len(members)), ("count", len(seen)),
                           ("error_mean_pct", err.mean() if len(seen) else math.nan),
                           ("error_sd_pct", err.std(ddof=1) if len(seen) > 1 else math.nan),
                           ("lateral_rms_px", _rms(lat_px)), ("tilt_rms_deg", _rms(tilt)), ("yaw_rms_deg", _rms(yaw))):
            out[key].append(value)
    return GroupStats(**{k: np.array(v, dtype=float) for k, v in out.items()})


def _rms(values: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(values)))) if values.size else math.nan


def fit_params(rows: list[SweepRow], camera: Camera, refinement: str = "subpix") -> MarkerModelParams:
    """The model fitted to one refinement's rows of a sweep made with `camera`."""
    stats = group_stats(rows, camera, refinement)
    params = _fit_detection(rows, camera, refinement, default_params(camera))
    ok = (stats.count >= MIN_GROUP) & np.isfinite(stats.error_sd_pct)
    if ok.sum() < 4:
        raise UserError(f"too few detected groups to fit ({int(ok.sum())}; need 4 with {MIN_GROUP}+ detections each)")
    L = stats.side_px[ok]
    sem = np.maximum(stats.error_sd_pct[ok], 1e-3) / np.sqrt(stats.count[ok])
    (b0, b1, q), _ = curve_fit(_bias, L, stats.error_mean_pct[ok], p0=(params.range_bias_pct, params.range_bias_coef,
                                                                      1.0), sigma=sem, maxfev=20000)
    (c0, c1, p), _ = curve_fit(_spread, L, stats.error_sd_pct[ok], p0=(0.02, 100.0, 1.9),
                               bounds=([0, 0, 0.1], [10, 1e6, 5]), maxfev=20000)
    lat_c, lat_e = _power_law(L, stats.lateral_rms_px[ok])
    tilt_c, tilt_e = _power_law(camera.fx / L**2, stats.tilt_rms_deg[ok])
    yaw_c, yaw_e = _power_law(L, stats.yaw_rms_deg[ok])
    return replace(params, range_bias_pct=float(b0), range_bias_coef=float(b1), range_bias_exp=float(q),
                   range_sd_floor_pct=float(c0), range_sd_coef=float(c1), range_sd_exp=float(p),
                   lateral_coef_px=lat_c, lateral_exp=-lat_e, tilt_coef_deg=tilt_c, tilt_exp=tilt_e,
                   yaw_coef_deg=yaw_c, yaw_exp=-yaw_e, source=f"fitted to a sweep ({refinement})")


def _bias(L, b0, b1, q):
    return b0 + b1 * L ** (-q)


def _spread(L, c0, c1, p):
    return np.hypot(c0, c1 * L ** (-p))


def _power_law(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """(c, e) of y = c·x^e, by least squares in log-log."""
    good = np.isfinite(y) & (y > 0)
    e, log_c = np.polyfit(np.log(x[good]), np.log(y[good]), 1)
    return float(math.exp(log_c)), float(e)


def _fit_detection(rows: list[SweepRow], camera: Camera, refinement: str,
                   start: MarkerModelParams) -> MarkerModelParams:
    """Maximum likelihood of detected/not over all images: size term σ((L − a)/b), near-focus term with Z50 and w at
    4.7 mm (kept at `start` when the sweep shows no near-focus losses)."""
    mine = [r for r in rows if r.refinement == refinement]
    L = np.array([r.side_px for r in mine])
    z = np.array([r.depth_mm for r in mine]) / 1000.0
    s = np.array([r.marker_mm for r in mine]) / 1000.0 / REFERENCE_MARKER_M
    hit = np.array([r.detected for r in mine])
    z_min = camera.min_focus_m
    near_losses = np.any(~hit & (z < z_min)) and z_min > 0

    def nll(x):
        a, log_b, z50, log_w = x
        p = _sig((L - a) / math.exp(log_b))
        if near_losses:
            p = p * _sig((z - (z_min - (z_min - z50) * s)) / (math.exp(log_w) * s))
        p = np.clip(p, 1e-9, 1 - 1e-9)
        return -np.sum(np.where(hit, np.log(p), np.log1p(-p)))

    x0 = (start.min_side_px, math.log(start.min_side_width_px), start.near_z50_m, math.log(max(start.near_width_m,
                                                                                                 1e-4)))
    best = minimize(nll, x0, method="Nelder-Mead", options={"maxiter": 4000, "xatol": 1e-6, "fatol": 1e-6})
    a, log_b, z50, log_w = best.x
    fitted = replace(start, min_side_px=float(a), min_side_width_px=float(math.exp(log_b)))
    if near_losses:
        fitted = replace(fitted, near_z50_m=float(z50), near_width_m=float(math.exp(log_w)))
    return fitted


def _sig(x: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.tanh(0.5 * x))


def save_fitted(path: Path, params: MarkerModelParams, camera: str, refinement: str, seed: int, images: int) -> None:
    """Write the fitted model; `camera` is how to find the camera again (preset name or calibration file)."""
    record = {"format": FORMAT, "camera": camera, "refinement": refinement, "seed": seed, "images": images,
              "params": params.to_dict()}
    with atomic_output(path) as tmp:
        tmp.write_text(json.dumps(record, indent=1) + "\n")
