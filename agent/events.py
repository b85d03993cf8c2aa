"""The sans-IO interface of the FLS core: events in (each carrying `now`, seconds), actions out.

The core never reads a clock, a socket or a true position. A runtime (the simulator, the Zenoh node, replay) feeds it
events and carries out the actions it returns: publishing, measuring a neighbour with the camera, moving the body and
arming timers. Vectors are numpy float64 arrays of shape (3,), metres, show frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agent.protocol import Message


# ---- events -------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Started:
    """The FLS has its assignment and is at its dispatcher; the show wants it deployed."""

    now: float


@dataclass(frozen=True)
class MessageReceived:
    now: float
    message: Message


@dataclass(frozen=True)
class Measured:
    """Answer to `Measure(target)`: the measured vector from this FLS to `target`, or None if not visible."""

    now: float
    target: int
    vector: np.ndarray | None


@dataclass(frozen=True)
class TimerFired:
    now: float
    name: str


@dataclass(frozen=True)
class MoveFinished:
    """The last `Move` is done (the body flew it, with its dead-reckoning error the core cannot know)."""

    now: float


@dataclass(frozen=True)
class MeasuredBatch:
    """Answer to `MeasureBatch(targets)`: one camera frame. `vectors` is (n, 3) metres, row k the measured vector
    from this FLS to `targets[k]`, NaN where that FLS was not visible."""

    now: float
    targets: tuple[int, ...]
    vectors: np.ndarray


Event = Started | MessageReceived | Measured | MeasuredBatch | TimerFired | MoveFinished


# ---- actions ------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Publish:
    message: Message


@dataclass(frozen=True)
class Measure:
    """Point the camera at FLS `target` and measure it; the answer comes back as a `Measured` event."""

    target: int


@dataclass(frozen=True)
class MeasureBatch:
    """Measure several FLSs in one camera frame; the answer is one `MeasuredBatch` event (what the core uses: one
    frame sees many markers, and a runtime answers the whole batch with one vectorised sensor call)."""

    targets: tuple[int, ...]


@dataclass(frozen=True)
class Move:
    """Fly the commanded displacement `vector`; a `MoveFinished` event follows after the flight time."""

    vector: np.ndarray


@dataclass(frozen=True)
class StartTimer:
    """Fire `TimerFired(name)` after `delay` seconds; starting a timer of the same name replaces it."""

    name: str
    delay: float


Action = Publish | Measure | MeasureBatch | Move | StartTimer
