"""One process, one wildcard subscriber: the hub's tap on a show, fanning every sample out to its components.

The tap subscribes to `swarical/<show>/**` and to the show's liveliness tokens (with history, so FLSs that joined
before the hub are seen at once) and hands each sample to every sink as a `TapSample`. Liveliness changes become
samples on `<prefix>/alive/<fid>` with the payload `b"put"` or `b"delete"` (the MCAP layout of swarical.mcap_log).
Sinks run on Zenoh's threads: they must return quickly (queue the work, or update a small table).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

from agent import keys
from agent.wire import publish_ns_of

ALIVE_PUT = b"put"
ALIVE_DELETE = b"delete"


@dataclass(frozen=True)
class TapSample:
    key: str
    payload: bytes
    log_ns: int      # when the tap received it (Unix ns)
    publish_ns: int  # when the sender published it (its attachment), else the receive time


class Sink(Protocol):
    def on_sample(self, sample: TapSample) -> None: ...


class Tap:
    """Start/stop component: one data subscriber and one liveliness subscriber feeding `sinks`."""

    def __init__(self, session, show: str, sinks: Sequence[Sink]) -> None:
        self._session = session
        self._show = show
        self._sinks = tuple(sinks)
        self._subscribers: list = []

    def start(self) -> None:
        import zenoh

        self._subscribers = [
            self._session.declare_subscriber(keys.everything(self._show), self._on_data),
            self._session.liveliness().declare_subscriber(keys.alive(self._show, "*"), self._on_alive, history=True),
        ]
        self._put_kind = zenoh.SampleKind.PUT

    def stop(self) -> None:
        for subscriber in self._subscribers:
            subscriber.undeclare()
        self._subscribers = []

    def _emit(self, sample: TapSample) -> None:
        for sink in self._sinks:
            sink.on_sample(sample)

    def _on_data(self, sample) -> None:
        now = time.time_ns()
        attachment = sample.attachment
        publish_ns = publish_ns_of(None if attachment is None else attachment.to_bytes(), now)
        self._emit(TapSample(str(sample.key_expr), sample.payload.to_bytes(), now, publish_ns))

    def _on_alive(self, sample) -> None:
        now = time.time_ns()
        payload = ALIVE_PUT if sample.kind == self._put_kind else ALIVE_DELETE
        self._emit(TapSample(str(sample.key_expr), payload, now, now))
