"""Rule "debounce by latency" (option `debounce_per_latency`)."""

from __future__ import annotations

import math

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

    def __init__(self, mates: int) -> None:
        self.floor_s = [math.inf] * mates
        self._when = [0.0] * mates
        self._latest = 0.0  # the largest finite floor (every pose of every mate passes here: kept, not searched)

    def saw(self, k: int, sent: float, now: float) -> None:
        """Mate k's pose sent at `sent` (its `at`) arrived at `now`."""
        floor = self.floor_s[k]
        new = min(now - sent, floor + (now - self._when[k]) * RISE_S_PER_S)
        if new < 0.0:
            new = 0.0
        self.floor_s[k] = new
        self._when[k] = now
        if new >= self._latest:
            self._latest = new
        elif floor != math.inf and floor >= self._latest:  # the latest mate came closer: which one is latest now
            self._latest = max(f for f in self.floor_s if f < math.inf)

    def latest_s(self) -> float:
        """The delay floor of the latest swarm-mate (0 before any was heard)."""
        return self._latest

    def debounce_s(self, base_s: float, per_latency: float) -> float:
        """The debounce: `base_s`, or `per_latency` times the latest mate's delay floor if that is longer (0: off)."""
        if per_latency <= 0.0:
            return base_s
        return max(base_s, per_latency * self.latest_s())
