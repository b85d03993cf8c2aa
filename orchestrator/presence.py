"""Who is here: the hub's view of the show's liveliness tokens (an FLS joins with its token and leaves when it drops).

A tap sink. Re-joins count too (a cut link and its repair, an agent host restarted), so the hub can say how often
each FLS came back.
"""

from __future__ import annotations

import threading
import time

from orchestrator.tap import ALIVE_PUT, TapSample


class Presence:
    """The set of FLS ids whose token is alive, with a wait for "at least these many"."""

    def __init__(self, alive_prefix: str) -> None:
        self._prefix = alive_prefix.rstrip("/") + "/"
        self._alive: set[int] = set()
        self._ever: set[int] = set()
        self.rejoins = 0
        self.leaves = 0
        self._changed = threading.Condition()

    def on_sample(self, sample: TapSample) -> None:
        if not sample.key.startswith(self._prefix):
            return
        fid_text = sample.key[len(self._prefix):]
        if not fid_text.isdigit():
            return
        fid = int(fid_text)
        with self._changed:
            if sample.payload == ALIVE_PUT:
                if fid in self._ever and fid not in self._alive:
                    self.rejoins += 1
                self._alive.add(fid)
                self._ever.add(fid)
            elif fid in self._alive:
                self._alive.discard(fid)
                self.leaves += 1
            self._changed.notify_all()

    def alive(self) -> frozenset[int]:
        with self._changed:
            return frozenset(self._alive)

    def wait_until(self, predicate, timeout_s: float) -> bool:
        """Wait until `predicate(alive_set)` holds or `timeout_s` passes; True if it held."""
        deadline = time.monotonic() + timeout_s
        with self._changed:
            while not predicate(self._alive):
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return False
                self._changed.wait(min(remaining, 0.5))
            return True
