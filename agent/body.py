"""The FLS body: how long a flight takes and where a commanded move really ends (SPEC.md 3.5).

Truth lives here, never in the core. A move of commanded displacement v (length L) keeps its length but deviates
in direction by up to the dead-reckoning angle α (5°): ṽ = v + s(sin φ î + cos φ ĵ), φ ~ U[0, 2π), s ~ U[0, L tan α],
actual = L ṽ/|ṽ|. Flights follow a trapezoidal velocity profile (2 m/s², 2 m/s, as the reference).

A body flies in one of two ways: it jumps to its destination when the flight time has passed (the simulator, as the
reference does), or (`interpolate=True`, the networked emulation against the wall clock) it is found along the
profile at any instant in between, so the truth a camera sees shows the FLS where it would be.

The random draws (φ, s/L) come from a `DrawSource`: `IndependentDraws` (each FLS its own seeded stream, the
default) or `SharedDraws` (the k-th move of every FLS uses the same draws, as the reference on Linux where forked
processes inherit one numpy RNG state).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from swarical.portable import length as vector_length

ACCELERATION_M_S2 = 2.0
MAX_SPEED_M_S = 2.0
DEAD_RECKONING_DEG = 5.0
DR_RNG_POLICIES = ("independent", "shared_per_move_index")


def flight_time(length_m: float, accel: float = ACCELERATION_M_S2, vmax: float = MAX_SPEED_M_S) -> float:
    """Seconds to fly `length_m` from rest to rest (equal acceleration and deceleration, speed capped at vmax)."""
    if length_m <= vmax * vmax / accel:
        return 2.0 * math.sqrt(length_m / accel)
    return 2.0 * vmax / accel + (length_m - vmax * vmax / accel) / vmax


def flight_time_between(start: tuple[float, float, float], destination: tuple[float, float, float]) -> float:
    """Seconds a `Flight` from `start` to `destination` lasts: when readers of an agent's truth, which sends no
    `World` as a flight ends, take it as landed (orchestrator.metrics, orchestrator.live)."""
    return flight_time(vector_length(np.subtract(destination, start)))


def distance_flown(t: float, length_m: float, accel: float = ACCELERATION_M_S2, vmax: float = MAX_SPEED_M_S) -> float:
    """Metres covered `t` seconds into a rest-to-rest flight of `length_m` (the profile of `flight_time`)."""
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


def perturb(v: tuple[float, float, float], phi: float, u: float,
            angle_deg: float = DEAD_RECKONING_DEG) -> tuple[float, float, float]:
    """The displacement actually flown for commanded `v`, given the draws φ and u = s/L ∈ [0, 1) (SPEC.md 3.5)."""
    vx, vy, vz = v
    length = math.sqrt(vx * vx + vy * vy + vz * vz)
    if length == 0.0:
        return (0.0, 0.0, 0.0)
    if vx != 0.0 or vy != 0.0:
        ix, iy, iz = vy, -vx, 0.0
    else:
        ix, iy, iz = vz, 0.0, -vx
    n = math.sqrt(ix * ix + iy * iy + iz * iz)
    ix, iy, iz = ix / n, iy / n, iz / n
    jx, jy, jz = vy * iz - vz * iy, vz * ix - vx * iz, vx * iy - vy * ix
    n = math.sqrt(jx * jx + jy * jy + jz * jz)
    jx, jy, jz = jx / n, jy / n, jz / n
    s = u * length * math.tan(math.radians(angle_deg))
    a, b = s * math.sin(phi), s * math.cos(phi)
    wx, wy, wz = vx + a * ix + b * jx, vy + a * iy + b * jy, vz + a * iz + b * jz
    scale = length / math.sqrt(wx * wx + wy * wy + wz * wz)
    return (wx * scale, wy * scale, wz * scale)


class IndependentDraws:
    """Every FLS draws from its own stream, spawned from the run's seed (reproducible, uncorrelated)."""

    def __init__(self, seed: int, fls_count: int) -> None:
        children = np.random.SeedSequence(seed).spawn(fls_count)
        self._rngs = [np.random.default_rng(c) for c in children]

    def draw(self, fid: int, move_index: int) -> tuple[float, float]:
        phi, u = self._rngs[fid].random(2)
        return 2.0 * math.pi * float(phi), float(u)


class SharedDraws:
    """The k-th move of every FLS uses the same (φ_k, u_k): the reference's forked-process behaviour on Linux."""

    def __init__(self, seed: int, fls_count: int) -> None:
        self._rng = np.random.default_rng(seed)
        self._table: list[tuple[float, float]] = []

    def draw(self, fid: int, move_index: int) -> tuple[float, float]:
        while len(self._table) <= move_index:
            phi, u = self._rng.random(2)
            self._table.append((2.0 * math.pi * float(phi), float(u)))
        return self._table[move_index]


DrawSource = IndependentDraws | SharedDraws


def make_draws(policy: str, seed: int, fls_count: int) -> DrawSource:
    if policy == "independent":
        return IndependentDraws(seed, fls_count)
    if policy == "shared_per_move_index":
        return SharedDraws(seed, fls_count)
    raise ValueError(f"dead-reckoning RNG policy {policy!r}: expected one of {DR_RNG_POLICIES}")


@dataclass
class Body:
    """One FLS's true state: where it rests (`position`), whether it is flying, how far it has flown (commanded
    lengths, metres)."""

    fid: int
    position: tuple[float, float, float]
    draws: DrawSource
    angle_deg: float = DEAD_RECKONING_DEG
    interpolate: bool = False
    moves: int = 0
    distance_m: float = 0.0
    moving: bool = False
    destination: tuple[float, float, float] = field(default=(0.0, 0.0, 0.0))
    started_at: float = 0.0

    def start_move(self, v: tuple[float, float, float], now: float = 0.0) -> float:
        """Begin flying commanded `v` at time `now`; returns the flight time. The resting position becomes the
        destination at `finish_move`; a new command in flight first ends the old flight where it was headed."""
        if self.moving:
            self.finish_move()
        self.started_at = now
        phi, u = self.draws.draw(self.fid, self.moves)
        dx, dy, dz = perturb(v, phi, u, self.angle_deg)
        x, y, z = self.position
        self.destination = (x + dx, y + dy, z + dz)
        length = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        self.moves += 1
        self.distance_m += length
        self.moving = True
        return flight_time(length)

    def finish_move(self) -> tuple[float, float, float]:
        self.position = self.destination
        self.moving = False
        return self.position

    def position_at(self, now: float) -> tuple[float, float, float]:
        """Where the body truly is at `now`: its resting position, or (interpolating) along its flight."""
        if not (self.moving and self.interpolate):
            return self.position
        (x0, y0, z0), (x1, y1, z1) = self.position, self.destination
        dx, dy, dz = x1 - x0, y1 - y0, z1 - z0
        length = math.sqrt(dx * dx + dy * dy + dz * dz)
        if length == 0.0:
            return self.position
        f = distance_flown(now - self.started_at, length) / length
        return (x0 + f * dx, y0 + f * dy, z0 + f * dz)
