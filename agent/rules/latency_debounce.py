"""Rule "debounce by latency" (option `debounce_per_latency`)."""

from __future__ import annotations

FORGET_S_PER_S = 0.1  # how fast a long delay is forgotten: 0.1 s of it per second without a longer one


class LatencyWatch:
    """The longest recent delay between a swarm-mate's pose (its `at`) and its arrival here.

    A received pose makes an FLS localize after a debounce; when the mates' poses take longer to arrive than that
    (processes far apart, or a loaded one), the frame is taken against news that is still on its way and the tree
    swings (docs/REPRODUCTION.md section 7: two processes 100 ms apart, 20.7 mm with the fixed 0.1 s debounce). So the
    debounce stretches to a multiple of the delay seen, and shrinks back as the delays do."""

    def __init__(self) -> None:
        self.delay_s = 0.0
        self._when = 0.0

    def saw(self, sent: float, now: float) -> None:
        forgotten = self.delay_s - (now - self._when) * FORGET_S_PER_S
        self.delay_s = max(now - sent, forgotten, 0.0)
        self._when = now

    def debounce_s(self, base_s: float, per_latency: float) -> float:
        """The debounce: `base_s`, or `per_latency` times the delay seen if that is longer (0: off)."""
        return max(base_s, per_latency * self.delay_s)
