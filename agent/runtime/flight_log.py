"""Flight logs: every input an FLS core received, with the actions it answered, so a run can be re-driven offline.

One MCAP file per process (`DIR/<name>.mcap`, the one swarical layout, swarical.mcap_log), one channel per hosted FLS,
`flight/<fid>`. The channel's first record is the FLS's header (its assignment, encoded with the protocol codec, and
its `CoreConfig` as JSON); each later record is one input event with the actions the core returned for it. Vectors
travel as the raw bytes of their float64 arrays, so re-driving is exact to the bit. `hub replay --redrive DIR` feeds
the inputs to fresh cores and compares what they answer with what was logged (orchestrator.redrive).
"""

from __future__ import annotations

import heapq
import json
import os
from collections.abc import Container, Iterator
from dataclasses import asdict, dataclass
from pathlib import Path

import msgspec
import numpy as np

from agent.config import CoreConfig
from agent.events import (
    Action,
    Event,
    Measure,
    MeasureBatch,
    Measured,
    MeasuredBatch,
    MessageReceived,
    Move,
    MoveFinished,
    Publish,
    Started,
    StartTimer,
    TimerFired,
)
from agent.protocol import Assignment, decode, encode
from swarical.mcap_log import McapLog, read_messages

TOPIC = "flight/{fid}"
NS = 1_000_000_000


def encode_event(event: Event) -> list:
    kind = type(event)
    if kind is MessageReceived:
        return ["message", event.now, encode(event.message)]
    if kind is MeasuredBatch:
        return ["frame", event.now, list(event.targets), np.ascontiguousarray(event.vectors, dtype=float).tobytes()]
    if kind is TimerFired:
        return ["timer", event.now, event.name]
    if kind is MoveFinished:
        return ["landed", event.now]
    if kind is Started:
        return ["started", event.now]
    if kind is Measured:
        vector = None if event.vector is None else np.asarray(event.vector, dtype=float).tobytes()
        return ["measured", event.now, event.target, vector]
    raise TypeError(f"not an FLS core event: {event!r}")


def decode_event(item: list, messages: dict[bytes, object] | None = None) -> Event:
    """The event of `encode_event`; `messages` memoises decoded messages by their bytes (a broadcast is logged once
    per receiver, and messages are immutable)."""
    kind, now = item[0], item[1]
    if kind == "message":
        if messages is None:
            return MessageReceived(now, decode(item[2]))
        message = messages.get(item[2])
        if message is None:
            message = messages[item[2]] = decode(item[2])
        return MessageReceived(now, message)
    if kind == "frame":
        return MeasuredBatch(now, tuple(item[2]), np.frombuffer(item[3], dtype=float).reshape(-1, 3).copy())
    if kind == "timer":
        return TimerFired(now, item[2])
    if kind == "landed":
        return MoveFinished(now)
    if kind == "started":
        return Started(now)
    if kind == "measured":
        return Measured(now, item[2], None if item[3] is None else np.frombuffer(item[3], dtype=float).copy())
    raise ValueError(f"unknown event kind {kind!r}")


def encode_action(action: Action) -> list:
    """An action in a canonical form: two actions are the same iff their encodings are equal."""
    kind = type(action)
    if kind is Publish:
        return ["publish", encode(action.message)]
    if kind is MeasureBatch:
        return ["measure", list(action.targets)]
    if kind is Move:
        return ["move", np.asarray(action.vector, dtype=float).tobytes()]
    if kind is StartTimer:
        return ["timer", action.name, action.delay]
    if kind is Measure:
        return ["measure_one", action.target]
    raise TypeError(f"not an action: {action!r}")


def describe_action(item: list) -> str:
    """A person's reading of an encoded action (for the first difference of a redrive)."""
    kind = item[0]
    if kind == "publish":
        return f"publish {decode(item[1])!r}"
    if kind == "move":
        return f"move {np.frombuffer(item[1], dtype=float).tolist()}"
    if kind == "timer":
        return f"timer {item[1]!r} in {item[2]:g} s"
    return f"{kind} {item[1]}"


class FlightLog:
    """Writes one process's flight log (a `FlightLogWriter` for agent.runtime.kernel). Not thread-safe: the kernel's
    thread writes it."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        self._log = McapLog(path)
        self._log.add_manifest({"kind": "flight-log"})
        self._packer = msgspec.msgpack.Encoder()
        self._last: tuple[Event | None, list | None] = (None, None)  # a broadcast is one event for all its receivers

    def header(self, assignment: Assignment, config: CoreConfig) -> None:
        """FLS `assignment.fid` is hosted with `config`: the first record of its channel."""
        body = {"assignment": encode(assignment), "core_config": json.dumps(asdict(config), sort_keys=True)}
        self._log.write(TOPIC.format(fid=assignment.fid), self._packer.encode(body), 0, 0)

    def record(self, fid: int, event: Event, actions: list[Action]) -> None:
        ns = round(event.now * NS)
        last, encoded = self._last
        if event is not last:
            encoded = encode_event(event)
            self._last = (event, encoded)
        body = [encoded, [encode_action(a) for a in actions]]
        self._log.write(TOPIC.format(fid=fid), self._packer.encode(body), ns, ns)

    def close(self) -> None:
        self._log.close()

    def abort(self) -> None:
        self._log.abort()


@dataclass(frozen=True)
class FlightHeader:
    """The first record of an FLS's channel: what its core was made with."""

    assignment: Assignment
    config: CoreConfig


def read_flight_records(folder: str | os.PathLike[str], fids: Container[int] | None = None
                        ) -> Iterator[tuple[int, int, FlightHeader | tuple[list, list]]]:
    """Every record of every flight log in `folder` (or only of the FLSs in `fids`), the files merged by time, each
    file read as it was written: (fid, file, header) for an FLS's header, then (fid, file, (event, actions)) for each
    of its inputs, `file` the log's index in name order (an FLS that two processes hosted, one
    after the other, has a flight in each). Each file is in time order (its kernel logs inputs as it handles them),
    so the merge is too; memory holds one chunk per file, not the logs."""
    streams = [_records(path, fids, k) for k, path in enumerate(_flight_log_files(folder))]
    for _ns, fid, k, item in heapq.merge(*streams, key=lambda record: record[0]):
        yield fid, k, item


def _flight_log_files(folder: str | os.PathLike[str]) -> list[Path]:
    files = sorted(Path(folder).glob("*.mcap"))
    if not files:
        raise FileNotFoundError(f"{folder}: no flight logs (*.mcap) there")
    return files


def _records(path: Path, fids: Container[int] | None,
             source: int = 0) -> Iterator[tuple[int, int, int, FlightHeader | tuple[list, list]]]:
    """(log time ns, fid, `source`, header or (event, actions)) of one flight log, in the order written."""
    for logged in read_messages(path, log_time_order=False):
        fid = int(logged.key.rsplit("/", 1)[1])
        if fids is not None and fid not in fids:
            continue
        body = msgspec.msgpack.decode(logged.payload)
        if isinstance(body, dict):
            header = FlightHeader(decode(body["assignment"]), CoreConfig(**json.loads(body["core_config"])))
            yield logged.log_ns, fid, source, header
        else:
            yield logged.log_ns, fid, source, (body[0], body[1])
