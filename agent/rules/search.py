"""Rule "search" (options `search_step_m`, `search_dwell_s`, `search_reach`)."""

from __future__ import annotations

import numpy as np


class HeightSearch:
    """While lost, fly a zigzag of heights around where I was when I got lost (+s, -s, +2s, -2s, ... as far as
    `reach`, then back), dwelling `dwell_s` at each height. The cameras' fields of view are bands of elevation, so a
    change of height brings FLSs into view (mine of them, or theirs of me). Each cycle that finds nothing doubles the
    dwell (up to 16×), so a search that cannot succeed from here (a small swarm whose anchor none of its members sees)
    does not keep flying. A step of 0 switches it off."""

    def __init__(self, step_m: float, dwell_s: float, reach_m: float) -> None:
        self.step_m, self.dwell_s, self.reach_m = step_m, dwell_s, reach_m
        self.reset()

    def reset(self) -> None:
        self.since: float | None = None  # lost since (the last step)
        self.k = 0
        self.z = 0.0
        self.cycles = 0  # full zigzags flown without success
        self.started: float | None = None  # when this zigzag started from its nearest heights

    def restart_after(self, landed: float, now: float) -> None:
        """Someone I look for came to rest at `landed`: if that was after my zigzag started, zigzag again from the
        nearest heights around the same centre (a zigzag already out at ±25 cm visits the heights near its centre
        only on its way back, a cycle later, with twice the dwell)."""
        if self.started is not None and landed > self.started:
            self.k, self.cycles, self.started, self.since = 0, 0, now, now

    def due(self, now: float) -> bool:
        """Has a search under way dwelt long enough at this height?"""
        if self.step_m <= 0 or self.since is None:
            return False
        return now - self.since >= self.dwell_s * 2 ** min(self.cycles, 4)

    def step(self, now: float) -> np.ndarray | None:
        """The move to the next height if it is due, else None."""
        if self.step_m <= 0:
            return None
        if self.since is None:
            self.since = self.started = now
        if not self.due(now):
            return None
        self.since = now
        self.k += 1
        z = self.step_m * ((self.k + 1) // 2) * (1 if self.k % 2 else -1)
        if abs(z) > self.reach_m:
            self.k, z = 0, 0.0
            self.cycles += 1
        dz, self.z = z - self.z, z
        return np.array([0.0, 0.0, dz])
