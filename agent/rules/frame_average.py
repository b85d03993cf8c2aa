"""Rules "average before moving" and "settle within the noise" (options `average_frames`, `settle_sigmas`)."""

from __future__ import annotations

import math

import numpy as np


class FrameAverager:
    """A member takes `frames` camera frames (without moving) and acts on the mean of their corrections; with
    `sigmas` > 0 it also reports the standard error of that mean, from the frames' own spread, times `sigmas`: the
    settle threshold grows by it and only the correction beyond it counts. One frame: the paper."""

    def __init__(self, frames: int, sigmas: float) -> None:
        self.count, self.sigmas = frames, sigmas
        self.frames: list[np.ndarray] = []  # corrections of the frames taken since my last move

    @property
    def active(self) -> bool:
        return self.count > 1

    def add(self, v: np.ndarray) -> tuple[np.ndarray, float] | None:
        """None: look again before moving; else (the mean correction, its noise floor in metres)."""
        self.frames.append(v)
        if len(self.frames) < self.count:
            return None
        frames = np.array(self.frames)
        self.frames.clear()
        noise = self.sigmas * math.sqrt(float(frames.var(axis=0, ddof=1).sum()) / len(frames))
        return frames.mean(axis=0), noise

    def clear(self) -> None:
        """Frames taken before a move (or a new epoch) no longer describe where I am."""
        self.frames.clear()
