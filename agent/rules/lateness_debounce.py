"""Rule "debounce by lateness" (option `debounce_per_lateness`).

A loaded agent process (more falls due than its CPU handles) fires its timers late, and its FLSs localize as fast as
it can handle them. Each frame then acts on swarm-mates' edges that their own late frames are about to change: the
swarm swings, with ever more small moves, and every move loads the process further. On this 2-core machine the
networked skateboard had not settled at 30 s in slow minutes, and `hub simulate --host-cost` reproduces that
(docs/BENCHMARKS.md, "A loaded process"). So an FLS whose last debounce fired late waits at least
`debounce_per_lateness` times that lateness before its next frame: a loaded process's FLSs localize less often, its
load falls, and each frame holds more of the mates' news. Timers that fire on time (the simulator's) change nothing.
With a noisy camera (`CoreConfig.for_sensor`) it is off: a loaded show with the model sensor ended 1-5 mm worse with
it, over three seeds.
"""

from __future__ import annotations


class TimerLateness:
    """How late my last debounce fired: from when it was due to when it fired."""

    def __init__(self) -> None:
        self.due = 0.0
        self.late_s = 0.0

    def armed(self, now: float, delay_s: float) -> None:
        self.due = now + delay_s

    def fired(self, now: float) -> None:
        self.late_s = max(0.0, now - self.due)

    def debounce_s(self, base_s: float, per_lateness: float) -> float:
        """`base_s`, or `per_lateness` times the last lateness if that is longer (0: off)."""
        return max(base_s, per_lateness * self.late_s)
