"""SwarMer's thaw at the hub of a networked show (issue 9): the same rule as the simulator's (agent.swarmer.thaw),
polled every `thaw_poll_s` from the deploy, on the swarm ids the agent processes report (`swarmer/sids/<fid>`,
agent.swarmer.network) instead of the cores' own, and the thaw published on `swarmer/thaw`.

A tap sink (on Zenoh's thread: it only updates the table) plus one thread that polls. An FLS no report named yet
counts as a swarm of one, as every FLS starts.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

from agent import keys
from agent.protocol import Message, ProtocolError, SwarmerSids, decode
from agent.swarmer.config import SwarmerConfig
from agent.swarmer.thaw import ThawRule
from orchestrator.tap import TapSample


class ThawService:
    """`start()` at the deploy, `stop()` at the end; `rule.times` says when it thawed (seconds after the deploy)."""

    def __init__(self, show: str, fls_count: int, config: SwarmerConfig, publish: Callable[[Message], None]) -> None:
        self._show = show
        self._prefix = f"{keys.show_prefix(show)}/swarmer/sids/"
        self._sids = list(range(fls_count))
        self._lock = threading.Lock()
        self._publish = publish
        self._poll_s = config.thaw_poll_s
        self.rule = ThawRule(fls_count, config.thaw_period(fls_count))
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def on_sample(self, sample: TapSample) -> None:
        if not sample.key.startswith(self._prefix):
            return
        try:
            message = decode(sample.payload)
        except ProtocolError:
            return
        if not isinstance(message, SwarmerSids) or not keys.is_published_on(self._show, sample.key, message):
            return
        n = len(self._sids)
        with self._lock:
            for fid, sid in zip(message.fids, message.sids, strict=True):
                if 0 <= fid < n:
                    self._sids[fid] = sid

    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, args=(time.monotonic(),), name="swarmer-thaw", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5)

    def _run(self, t0: float) -> None:
        polls = 0
        while True:
            polls += 1
            t = polls * self._poll_s
            if self._stop.wait(max(0.0, t0 + t - time.monotonic())):
                return
            with self._lock:
                sids = list(self._sids)
            if self.rule.due(t, sids):
                self._publish(self.rule.message())
