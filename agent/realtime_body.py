"""The body of agent.body flown against the wall clock: where an FLS truly is at any instant of a real-time flight.

agent.body decides where a move ends (dead reckoning) and how long it takes (the trapezoidal profile); the simulator
jumps to the end. Here the flight takes its time, and the position in between follows the same profile (accelerate,
cruise, decelerate along the straight line to the true destination), so the `world/` truth the node publishes about
every `WORLD_PERIOD_S` seconds during a flight shows the FLS where it would be.
"""

from __future__ import annotations

import math

import numpy as np

from agent.body import ACCELERATION_M_S2, MAX_SPEED_M_S, Body, DrawSource, flight_time

WORLD_PERIOD_S = 0.1


def distance_flown(t: float, length_m: float, accel: float = ACCELERATION_M_S2, vmax: float = MAX_SPEED_M_S) -> float:
    """Metres covered `t` seconds into a rest-to-rest flight of `length_m` (the profile of agent.body.flight_time)."""
    total = flight_time(length_m, accel, vmax)
    if t <= 0.0:
        return 0.0
    if t >= total:
        return length_m
    peak = min(vmax, math.sqrt(length_m * accel))  # the speed reached (triangle profile when the cap is not reached)
    ramp = peak / accel
    if t <= ramp:
        return 0.5 * accel * t * t
    remaining = total - t
    if remaining <= ramp:
        return length_m - 0.5 * accel * remaining * remaining
    return 0.5 * accel * ramp * ramp + peak * (t - ramp)


class RealtimeBody:
    """One FLS body in real time; `now` values are the caller's clock (seconds)."""

    def __init__(self, fid: int, position: np.ndarray, draws: DrawSource) -> None:
        self._body = Body(fid, (float(position[0]), float(position[1]), float(position[2])), draws)
        self._start = np.asarray(position, dtype=float)
        self._end = self._start
        self._t0 = 0.0
        self._length = 0.0
        self._flying = False

    def start_move(self, vector: np.ndarray, now: float) -> float:
        """Begin flying the commanded `vector` (from where the body is now); returns the flight time in seconds."""
        if self._flying:
            self.finish_move()  # a new command ends the old flight where it was headed (the core waits, normally)
        v = (float(vector[0]), float(vector[1]), float(vector[2]))
        duration = self._body.start_move(v)
        self._start = np.array(self._body.position)
        self._end = np.array(self._body.destination)
        self._length = float(np.linalg.norm(self._end - self._start))
        self._t0 = now
        self._flying = True
        return duration

    def finish_move(self) -> None:
        self._body.finish_move()
        self._start = self._end = np.array(self._body.position)
        self._flying = False

    def position(self, now: float) -> np.ndarray:
        if not self._flying or self._length == 0.0:
            return self._start
        fraction = distance_flown(now - self._t0, self._length) / self._length
        return self._start + fraction * (self._end - self._start)

    def moving(self) -> bool:
        return self._flying

    @property
    def moves(self) -> int:
        return self._body.moves

    @property
    def distance_m(self) -> float:
        return self._body.distance_m
