"""Sensor error models: what a camera measurement of a neighbour returns, and whether the neighbour is seen at all.

Every model answers for many observer→target pairs at once (the simulator measures thousands per virtual second):
`measure(true_vectors, cameras, rng)` takes the true vectors from observer to target, (n, 3) metres in the show frame,
and the observer's camera type per pair ("top", "side" or "bottom"), and returns the measured vectors (n, 3) and a
visibility mask (n,). Rows that are not visible hold NaN. All randomness comes from the `rng` passed in.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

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
    """No error at all; visible up to `max_range_m` (None: always visible)."""

    max_range_m: float | None = None
    name: str = "none"

    def measure(self, true_vectors: np.ndarray, cameras: np.ndarray,
                rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        vectors = np.array(true_vectors, dtype=float, copy=True).reshape(-1, 3)
        visible = _within(vectors, self.max_range_m)
        vectors[~visible] = np.nan
        return vectors, visible


@dataclass(frozen=True)
class ReferenceBiasSensor:
    """The reference's model: every vector lengthened by e(7 cm) = 1.13537 %, no noise; visible within 8 cm."""

    max_range_m: float | None = 0.08
    bias: float = reference_error_fraction()
    name: str = "reference"

    def measure(self, true_vectors: np.ndarray, cameras: np.ndarray,
                rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        vectors = np.asarray(true_vectors, dtype=float).reshape(-1, 3) * (1.0 + self.bias)
        visible = _within(np.asarray(true_vectors, dtype=float).reshape(-1, 3), self.max_range_m)
        vectors[~visible] = np.nan
        return vectors, visible


def _within(vectors: np.ndarray, max_range_m: float | None) -> np.ndarray:
    if max_range_m is None:
        return np.ones(vectors.shape[0], dtype=bool)
    return np.einsum("ij,ij->i", vectors, vectors) <= max_range_m * max_range_m
