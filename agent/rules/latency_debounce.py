"""Rule "debounce by latency" (option `debounce_per_latency`)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

RISE_S_PER_S = 0.1  # how fast a mate's delay floor may rise without a shorter delay to hold it: 0.1 s per second


class LatencyWatch:
    """How late each swarm-mate's poses arrive (their `at` to now): per mate the floor of its recent delays.

    A received pose makes an FLS localize after a debounce; when the mates' poses take longer to arrive than that
    (processes far apart, or a loaded one), the frame is taken against news that is still on its way and the tree
    swings (docs/REPRODUCTION.md section 7: two processes 100 ms apart, 20.7 mm with the fixed 0.1 s debounce). So the
    debounce stretches to a multiple of the latest mate's delay. Only first copies are fed to it (a copy that rule
    "retries" sent again carries its first `at`, so its delay includes its back-offs); the floor, not the last delay,
    so that one pose held up in a queue does not stretch every debounce; it rises by `RISE_S_PER_S` at most, so a
    latency that grows is still followed."""

    def __init__(self, mates: int, rows: LatencyRows | None = None, row: int = 0) -> None:
        """`rows`, `row`: where the watch keeps its numbers (the core's row of its swarm's block, agent.core.swarm_view,
        so that a batched delivery updates every receiver's watch at once: `saw_row`); without them, a row of its
        own."""
        self.rows, self.row = (rows, row) if rows is not None else (LatencyRows(1, mates), 0)

    def saw(self, k: int, sent: float, now: float) -> None:
        """Mate k's pose sent at `sent` (its `at`) arrived at `now`."""
        saw_row(self.rows.floor, self.rows.when, self.rows.latest, self.row, k, sent, now)

    @property
    def floor_s(self) -> np.ndarray:
        """Per mate, the floor of its recent delays (inf: not heard yet)."""
        return self.rows.floor[self.row]

    def latest_s(self) -> float:
        """The delay floor of the latest swarm-mate (0 before any was heard)."""
        return float(self.rows.latest[self.row])

    def debounce_s(self, base_s: float, per_latency: float) -> float:
        """The debounce: `base_s`, or `per_latency` times the latest mate's delay floor if that is longer (0: off)."""
        if per_latency <= 0.0:
            return base_s
        return max(base_s, per_latency * self.latest_s())


class LatencyRows:
    """The watches of several cores, one row each: per mate k `floor[r, k]` and when it was last set `when[r, k]`, and
    the largest finite floor `latest[r]` (every pose of every mate passes here: kept, not searched)."""

    def __init__(self, capacity: int, mates: int) -> None:
        self.floor = np.full((capacity, mates), math.inf)
        self.when = np.zeros((capacity, mates))
        self.latest = np.zeros(capacity)


@njit(cache=True)
def saw_row(floor: np.ndarray, when: np.ndarray, latest: np.ndarray, r: int, k: int, sent: float, now: float) -> None:
    """Row r's watch (`LatencyRows` arrays) saw mate k's pose sent at `sent` arrive at `now`. Compiled: it runs for
    every receiver of every pose (agent.core.pose_delivery)."""
    old = floor[r, k]
    rise = old + (now - when[r, k]) * RISE_S_PER_S
    delay = now - sent
    new = rise if rise < delay else delay  # min(delay, rise), ties to the delay
    if new < 0.0:
        new = 0.0
    floor[r, k] = new
    when[r, k] = now
    if new >= latest[r]:
        latest[r] = new
    elif old != math.inf and old >= latest[r]:  # the latest mate came closer: which is latest now
        top = -math.inf
        for f in floor[r]:
            if f < math.inf and f > top:
                top = f
        latest[r] = top
