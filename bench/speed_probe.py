"""How fast this machine runs our kind of work at this moment: a fixed workload of small Python and numpy steps (the
shape of a core's hot path), timed. This shared machine changes speed from one minute to the next: in session 15 the
probe read 17–18 ms at some minutes and 29–32 ms at others, and the same simulation took 5.4 s or 8.7 s. So a
benchmark prints the probe before and after its runs: compare figures only between runs with similar probes, or run
the base and the change at once, one per core.

    .venv/bin/python bench/speed_probe.py
"""

from __future__ import annotations

import math
import time

import numpy as np

ROUNDS = 20_000


def probe_ms(repeat: int = 5) -> float:
    """Milliseconds for `ROUNDS` rounds of a dict lookup, a small array's row, scalar arithmetic and a short generator:
    the best of `repeat`."""
    rows = np.arange(12.0).reshape(4, 3)
    table = {i: float(i) for i in range(64)}
    best = math.inf
    for _ in range(repeat):
        start = time.perf_counter()
        total = 0.0
        for i in range(ROUNDS):
            row = rows[i & 3]
            total += table[i & 63] + float(row[0] * row[1] + row[2]) + sum(j for j in range(8))
        best = min(best, time.perf_counter() - start)
    return best * 1e3


if __name__ == "__main__":
    print(f"speed probe: {probe_ms():.1f} ms")
