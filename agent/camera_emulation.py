"""The emulated camera of the networked emulation: it measures neighbours from their latest `world/` truth.

In a real show a camera would see the neighbour; here the truth the neighbour's body published (or, for an FLS hosted
in the same process, its body directly) stands in for the light reaching the lens, and the sensor model turns the
true vectors into what the camera would report (error, and "not visible" beyond its range or the world's cap).
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from agent.body import distance_flown
from agent.compiled_camera import CompiledMarkerSensor
from agent.config import WorldConfig
from sensing.error_models import MarkerSensor, SensorModel, make_sensor
from swarical.portable import length as vector_length


def sensor_for(world: WorldConfig, lens: str) -> SensorModel:
    """The sensor model of `world` for a plan made for camera `lens` (e.g. "wide"): the one rule the simulator and the
    networked agents share (it lives here because the agent may not import the orchestrator); the distance-dependent
    models measure through their compiled frame."""
    if world.sensor == "model":  # the world's cap as the sensor's own: no second pass over the frame
        sensor = make_sensor("model", camera=lens, max_range_m=world.visibility_m)
    else:
        sensor = make_sensor(world.sensor, camera=lens, visibility="camera" if world.camera_fov else "unlimited",
                             max_range_m=world.visibility_m)
    return CompiledMarkerSensor(sensor) if isinstance(sensor, MarkerSensor) else sensor


def camera_for(world: WorldConfig, lens: str, seed: int) -> EmulatedCamera:
    """The emulated camera of `world` (the simulator's and the networked agents' alike): its sensor, and a second
    one for a primary's look at its anchor where `world.anchor_visibility_m` reaches farther than `visibility_m`."""
    anchor_m = world.anchor_reach_m()
    anchor = None if anchor_m is None else (sensor_for(replace(world, visibility_m=anchor_m), lens), anchor_m)
    return EmulatedCamera(sensor_for(world, lens), seed, world.visibility_m, anchor=anchor)


CAMERA_STREAM = 0  # FLS fid's camera draws from spawn key (0, fid); its dead reckoning uses (fid,) (agent.body)


def camera_rng(seed: int, fid: int) -> np.random.Generator:
    """FLS `fid`'s camera draws for the show's `seed`: its own stream, the same whichever process hosts it."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(CAMERA_STREAM, fid)))


class EmulatedCamera:
    """Holds the latest true position heard for every remote FLS and measures through one sensor model, each
    observer FLS drawing from its own stream (`camera_rng`), so a run does not depend on how FLSs share processes."""

    def __init__(self, sensor: SensorModel, seed: int, visibility_m: float | None = None,
                 anchor: tuple[SensorModel, float] | None = None) -> None:
        """`anchor`: the sensor and cap a primary's look at its anchor uses instead (None: the same as any look)."""
        self._seed = seed
        self._rngs: dict[int, np.random.Generator] = {}
        # The world's cap on what a camera sees; the exact and reference sensors already apply it (`sensor_for` gives
        # them it as their range), so only the others need it applied again.
        self._looks = {False: self._look(sensor, visibility_m)}
        self._looks[True] = self._looks[False] if anchor is None else self._look(*anchor)
        self.anchor_reaches_farther = anchor is not None
        self._truth: dict[int, np.ndarray] = {}
        self._flights: dict[int, tuple[np.ndarray, np.ndarray, float, float]] = {}  # fid -> start, end, t0, length

    def observe(self, fid: int, position: np.ndarray) -> None:
        """Remember FLS `fid`'s latest true position (from its `World` message); it ends any flight of it."""
        self._truth[fid] = position
        self._flights.pop(fid, None)

    def observe_flight(self, fid: int, start: np.ndarray, destination: np.ndarray, started_unix_s: float) -> None:
        """FLS `fid` flies from `start` to `destination` from the wall-clock instant `started_unix_s` (its `Flight`)."""
        length = vector_length(destination - start)
        if length > 0.0:
            self._flights[fid] = (start, destination, started_unix_s, length)

    def known(self, fid: int) -> np.ndarray | None:
        """Where FLS `fid` truly is now, as far as its messages tell: along its flight, or where it last rested."""
        flight = self._flights.get(fid)
        if flight is None:
            return self._truth.get(fid)
        start, end, t0, length = flight
        return start + (distance_flown(time.time() - t0, length) / length) * (end - start)

    @staticmethod
    def _look(sensor: SensorModel, visibility_m: float | None) -> tuple[SensorModel, float | None]:
        return sensor, None if getattr(sensor, "max_range_m", None) == visibility_m else visibility_m

    def measure(self, fid: int, own_position: np.ndarray, targets: np.ndarray, camera: str,
                anchor: bool = False, all_known: bool = False) -> np.ndarray:
        """Measured vectors (n, 3) seen by FLS `fid` from `own_position` to the true `targets` positions (n, 3; NaN
        rows: unknown); `anchor`: the frame is a primary's look at its anchor; `all_known`: the caller knows there
        is no NaN row (the simulator's kernel: every body is its own), so none is searched for.

        Rows the camera cannot see (or whose truth is unknown) are NaN.
        """
        sensor, visibility_m = self._looks[anchor]
        true_vectors = np.asarray(targets, dtype=float).reshape(-1, 3) - own_position
        if all_known:
            known = None  # None: every truth known (the simulator's case)
        else:
            unknown = np.isnan(true_vectors)
            known = ~unknown.any(axis=1) if unknown.any() else None
        if known is not None and not known.any():
            return np.full(true_vectors.shape, np.nan)
        rng = self._rngs.get(fid)
        if rng is None:
            rng = self._rngs[fid] = camera_rng(self._seed, fid)
        if known is None:  # sensors leave NaN where they do not see
            vectors, _visible = sensor.measure(true_vectors, camera, rng)
            if visibility_m is not None:
                far = np.einsum("ij,ij->i", true_vectors, true_vectors) > visibility_m ** 2
                vectors[far] = np.nan
            return vectors
        out = np.full(true_vectors.shape, np.nan)
        vectors, visible = sensor.measure(true_vectors[known], camera, rng)
        if visibility_m is not None:
            near = np.einsum("ij,ij->i", true_vectors[known], true_vectors[known]) <= visibility_m ** 2
            visible = visible & near
        rows = np.flatnonzero(known)[visible]
        out[rows] = vectors[visible]
        return out
