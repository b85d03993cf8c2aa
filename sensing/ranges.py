"""The planner's tracking range [Tmin, Tmax]: where a sensor model keeps the range error within what the application
tolerates and still detects the marker."""

from __future__ import annotations

import numpy as np

from sensing.error_models import MarkerSensor, make_sensor
from swarical.errors import UserError

_DEPTHS_M = np.round(np.arange(0.005, 1.0, 0.0001), 4)


def derive_range(lens: str, marker_mm: float, max_error_pct: float, model: str | MarkerSensor = "model",
                 min_detection: float = 0.99, spread_sigmas: float = 0.0) -> tuple[float, float]:
    """(tmin_m, tmax_m): the longest interval of head-on depths where the detection probability is at least
    `min_detection` and |mean range error| + spread_sigmas·spread ≤ max_error_pct (in % of the range).

    lens: a camera preset or calibration file; model: a distance-dependent sensor name ("model", "paper",
    "fitted:<file or name>") or a `MarkerSensor`. Resolution 0.1 mm.
    """
    if not max_error_pct > 0:
        raise UserError(f"tolerated error {max_error_pct} %: expected a positive number")
    sensor = make_sensor(model, camera=lens, marker_mm=marker_mm) if isinstance(model, str) else model
    if not isinstance(sensor, MarkerSensor):
        raise UserError(f"sensor {model!r} has no distance-dependent error; use model, paper or fitted:<name>")
    err = sensor.visibility.errors(_DEPTHS_M)
    ok = (err.detection >= min_detection) & (np.abs(err.range_mean_pct) + spread_sigmas * err.range_sd_pct
                                             <= max_error_pct)
    if not ok.any():
        raise UserError(f"no range keeps the error within {max_error_pct} % for a {marker_mm} mm marker on {lens}")
    edges = np.flatnonzero(np.diff(np.concatenate([[0], ok.astype(np.int8), [0]])))
    starts, stops = edges[::2], edges[1::2]
    longest = int(np.argmax(stops - starts))
    return float(_DEPTHS_M[starts[longest]]), float(_DEPTHS_M[stops[longest] - 1])
