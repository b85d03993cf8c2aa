"""The emulated camera of the networked emulation: it measures neighbours from their latest `world/` truth.

In a real show a camera would see the neighbour; here the truth the neighbour's body published (or, for an FLS hosted
in the same process, its body directly) stands in for the light reaching the lens, and the sensor model turns the
true vectors into what the camera would report (error, and "not visible" beyond its range or the world's cap).
"""

from __future__ import annotations

import numpy as np

from agent.config import WorldConfig
from sensing.error_models import SensorModel, make_sensor


def sensor_for(world: WorldConfig, lens: str) -> SensorModel:
    """The sensor model of `world` for a plan made for camera `lens` (e.g. "wide"); the simulator's rule, here so the
    agent (which may not import the orchestrator) and the simulator measure alike."""
    if world.sensor == "model":
        return make_sensor("model", camera=lens)
    return make_sensor(world.sensor, camera=lens, visibility="camera" if world.camera_fov else "unlimited",
                       max_range_m=world.visibility_m)


class EmulatedCamera:
    """Holds the latest true position heard for every remote FLS and measures through one sensor model."""

    def __init__(self, sensor: SensorModel, rng: np.random.Generator, visibility_m: float | None = None) -> None:
        self._sensor = sensor
        self._rng = rng
        self._visibility_m = visibility_m
        self._truth: dict[int, np.ndarray] = {}

    def observe(self, fid: int, position: np.ndarray) -> None:
        """Remember FLS `fid`'s latest true position (from its `world/` message)."""
        self._truth[fid] = position

    def known(self, fid: int) -> np.ndarray | None:
        return self._truth.get(fid)

    def measure(self, own_position: np.ndarray, targets: np.ndarray, camera: str) -> np.ndarray:
        """Measured vectors (n, 3) from `own_position` to the true `targets` positions (n, 3; NaN rows: unknown).

        Rows the camera cannot see (or whose truth is unknown) are NaN.
        """
        true_vectors = np.asarray(targets, dtype=float).reshape(-1, 3) - own_position
        known = ~np.isnan(true_vectors).any(axis=1)
        out = np.full(true_vectors.shape, np.nan)
        if not known.any():
            return out
        vectors, visible = self._sensor.measure(true_vectors[known], np.full(int(known.sum()), camera), self._rng)
        if self._visibility_m is not None:
            near = np.einsum("ij,ij->i", true_vectors[known], true_vectors[known]) <= self._visibility_m ** 2
            visible = visible & near
        rows = np.flatnonzero(known)[visible]
        out[rows] = vectors[visible]
        return out
