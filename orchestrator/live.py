"""The hub's live view: how far the show has got, from what crosses the bus (a tap sink, plus a printer).

From `world/` it keeps every FLS's latest true position (emulation only), from `status/` its state and last
correction, from its poses whether it is astray, from the hub's `Fault` records (orchestrator.failures) whether it
failed; it counts all messages, and those malformed or on a key that disagrees with their content (dropped). What the
hub shows of an FLS (`display_states`) is one of: failed (its token went away during the show), astray, settled
(localizing and its last correction below the threshold, i.e. converged), or the state it reports (idle, deploying,
localizing, waiting). A snapshot says how many FLSs joined, launched (seen flying at least once) and failed, those
states, the current Hausdorff and Chamfer distance of the illuminating FLSs to their targets (orchestrator.metrics:
after centroid alignment, as `hub metrics`; a failed FLS lights nothing, so its target is a hole),
and messages per second.
"""

from __future__ import annotations

import sys
import threading
import time
from collections import Counter
from dataclasses import dataclass
from typing import TextIO

import numpy as np

from agent import keys
from agent.body import flight_time_between
from agent.protocol import Fault, Flight, Pose, ProtocolError, Status, Vec3, World, decode
from orchestrator.tap import TapSample

SETTLED_BELOW_M = 5e-4  # the paper's convergence threshold (agent.config.CoreConfig.threshold_m)


@dataclass(frozen=True)
class LiveSnapshot:
    elapsed_s: float
    joined: int
    launched: int
    states: dict[str, int]
    hd_m: float | None   # Hausdorff distance of the illuminating FLSs' positions to their targets, metres
    cd_m2: float | None  # Chamfer distance (the paper's squared definition), m²
    messages_per_s: float
    malformed: int
    failed: int = 0

    def line(self) -> str:
        states = ", ".join(f"{name} {count}" for name, count in sorted(self.states.items())) or "-"
        if self.states and set(self.states) == {"settled"}:
            states += " (every FLS settled)"
        hd = "-" if self.hd_m is None else f"{self.hd_m * 1000:.1f} mm"
        cd = "-" if self.cd_m2 is None else f"{self.cd_m2 * 1e6:.1f} mm²"
        return (f"[{self.elapsed_s:6.1f} s] joined {self.joined}, launched {self.launched}, failed {self.failed}, """
                f"states: {states}; "
                f"HD {hd}, CD {cd}; {self.messages_per_s:,.0f} msg/s; malformed {self.malformed}")


class LiveView:
    """Tap sink keeping the show's latest truth and states; `snapshot()` may be called from any thread."""

    def __init__(self, show: str, targets: np.ndarray, dark: np.ndarray,
                 settled_below_m: float = SETTLED_BELOW_M) -> None:
        self._show = show
        self._alive_prefix = keys.alive(show, "")
        self._settled_below_m = settled_below_m
        self._corrections: dict[int, float] = {}
        self._astray: set[int] = set()
        self._failed: set[int] = set()
        self._targets = np.asarray(targets, dtype=float)
        self._lit = ~np.asarray(dark, dtype=bool)
        self._positions = np.full_like(self._targets, np.nan)
        self._states: dict[int, str] = {}
        self._launched: set[int] = set()
        self._landings: dict[int, tuple[float, Vec3]] = {}  # fid -> (when its flight ends, monotonic; where)
        self._lock = threading.Lock()
        self._messages = 0
        self.malformed = 0
        self._t0 = time.monotonic()
        self._last = (self._t0, 0)

    def on_sample(self, sample: TapSample) -> None:
        with self._lock:
            self._messages += 1
        if sample.key.startswith(self._alive_prefix):
            self._on_alive(sample)
            return
        try:
            message = decode(sample.payload)
        except ProtocolError:
            message = None
        if message is None or not keys.is_published_on(self._show, sample.key, message):
            with self._lock:
                self.malformed += 1
            return
        with self._lock:
            if isinstance(message, World | Flight) and 0 <= message.src < len(self._targets):
                flight = isinstance(message, Flight)  # a networked flight (agent.node): its start; its end comes later
                self._positions[message.src] = message.start if flight else message.position
                if flight:
                    ends = time.monotonic() + flight_time_between(message.start, message.destination)
                    self._landings[message.src] = (ends, message.destination)
                else:
                    self._landings.pop(message.src, None)
                if flight or message.moving:
                    self._launched.add(message.src)
            elif isinstance(message, Status):
                self._states[message.src] = message.state
                self._corrections[message.src] = message.correction_m
            elif isinstance(message, Pose):
                (self._astray.add if message.astray else self._astray.discard)(message.src)
            elif isinstance(message, Fault):
                (self._failed.add if message.failed else self._failed.discard)(message.fid)

    def _on_alive(self, sample: TapSample) -> None:
        """Joins and leaves are the presence's and the failure detector's business; here only a bad key counts."""
        if not sample.key[len(self._alive_prefix):].isdigit():
            with self._lock:
                self.malformed += 1

    def display_states(self) -> list[str]:
        """What the hub shows of each FLS (index = fid): failed, astray, settled or its own state; "" if unheard."""
        with self._lock:
            return [self._display_state(fid) for fid in range(len(self._targets))]

    def _display_state(self, fid: int) -> str:
        if fid in self._failed:
            return "failed"
        if fid in self._astray:
            return "astray"
        state = self._states.get(fid, "")
        if state == "localizing" and self._corrections.get(fid, float("inf")) < self._settled_below_m:
            return "settled"
        return state

    def positions(self) -> np.ndarray:
        """(N, 3) latest true positions, NaN where none was heard yet."""
        with self._lock:
            self._land(time.monotonic())
            return self._positions.copy()

    def _land(self, now: float) -> None:
        """The flights whose time is over have ended where they were headed (their end is not sent: agent.node)."""
        for fid in [f for f, (due, _) in self._landings.items() if due <= now]:
            self._positions[fid] = self._landings.pop(fid)[1]

    def snapshot(self, joined: int) -> LiveSnapshot:
        now = time.monotonic()
        with self._lock:
            self._land(now)
            lit = self._lit.copy()
            lit[[fid for fid in self._failed if 0 <= fid < len(lit)]] = False  # a failed FLS lights nothing
            positions = self._positions[lit]
            heard = set(self._states) | self._failed | self._astray
            states = Counter(self._display_state(fid) for fid in heard if 0 <= fid < len(self._targets))
            launched = len(self._launched)
            count = self._messages
            failed = len(self._failed)
        known = ~np.isnan(positions).any(axis=1)
        hd = cd = None
        if known.sum() > 1:
            from orchestrator.metrics import hausdorff_chamfer

            hd, cd, _ = hausdorff_chamfer(positions[known], self._targets[self._lit])
        last_t, last_count = self._last
        self._last = (now, count)
        rate = (count - last_count) / (now - last_t) if now > last_t else 0.0
        return LiveSnapshot(now - self._t0, joined, launched, dict(states), hd, cd, rate, self.malformed, failed)


class ProgressPrinter:
    """Prints a snapshot line every `period_s`: rewritten in place on a terminal, one line each otherwise."""

    def __init__(self, period_s: float, out: TextIO = sys.stderr) -> None:
        self._period_s = period_s
        self._out = out
        self._tty = out.isatty()
        self._next = 0.0

    def say(self, text: str) -> None:
        """A message of its own line (it does not overwrite the progress line)."""
        print(("\n" if self._tty else "") + text, file=self._out, flush=True)

    def maybe_print(self, view: LiveView, joined: int, force: bool = False, note: str = "") -> None:
        """The snapshot line (at most one per period unless `force`), `note` (what the hub waits for) in front."""
        now = time.monotonic()
        if not force and now < self._next:
            return
        self._next = now + self._period_s
        snap = view.snapshot(joined)
        end = "" if self._tty and not force else "\n"
        print(("\r" if self._tty else "") + note + snap.line(), end=end, file=self._out, flush=True)
