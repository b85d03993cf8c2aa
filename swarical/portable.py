"""Arithmetic that gives the same bits on every x86-64 machine, where numpy's would not.

Two things in numpy depend on the CPU: `np.linalg.norm` of a 1-D array, `np.dot` and `@` go through BLAS, whose
kernels are chosen by CPU (Haswell, SkylakeX, ...) and round differently; and numpy's own loops for exp, log, power,
tanh, arctan2 and a few more have AVX2 or AVX-512 versions that differ from the baseline in the last bit (measured with
numpy 2.4: `NPY_DISABLE_CPU_FEATURES` changes np.tanh, np.power, np.exp). A simulation, or a plan sampled from a mesh,
that depends on one last bit differs entirely. The simulator promises one run per seed on any machine, so its and the
planner's numerics use these instead: sums and products by numpy's baseline loops, transcendental functions by the C
library per element (a few microseconds for the tens of values of one camera frame). tests/sim/test_golden_logs.py
holds the pinned streams to it under other BLAS kernels and with numpy's AVX2/AVX-512 loops switched off.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np


def length(v: Sequence[float]) -> float:
    """Euclidean length of one vector."""
    return math.hypot(*v)


def elementwise(f: Callable[[float], float], x: np.ndarray) -> np.ndarray:
    """f applied to every element of x, by the C library's function (not numpy's CPU-dependent loop)."""
    x = np.asarray(x, dtype=float)
    return np.fromiter(map(f, x.ravel().tolist()), float, x.size).reshape(x.shape)


def tanh(x: np.ndarray) -> np.ndarray:
    return elementwise(math.tanh, x)


def power(x: np.ndarray, exponent: float) -> np.ndarray:
    """x ** exponent for x >= 0 or NaN (NaN stays NaN)."""
    return elementwise(lambda v: v**exponent, x)


def arctan2(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    y, x = np.broadcast_arrays(np.asarray(y, dtype=float), np.asarray(x, dtype=float))
    return np.fromiter(map(math.atan2, y.ravel().tolist(), x.ravel().tolist()), float, y.size).reshape(y.shape)


def row_dots(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(n, d) x (n, d) -> (n,): the dot product of each row pair, summed by numpy's own loops."""
    return np.einsum("ij,ij->i", a, b)
