"""The one MCAP layout every swarical log uses, written by the simulator and the recorder, read by metrics and replay.

Layout: one channel per Zenoh key (topic = the full key, e.g. `swarical/demo/swarm/3/pose/17`), message encoding
`msgpack` (the raw payload as it crossed the bus, schema-less); `log_time` is when the message was received and
`publish_time` when it was sent, both nanoseconds (virtual time from 0 in the simulator, Unix time in a recording).
The plan file rides along as the attachment `plan` and the run's manifest (plan digest, configuration, seeds,
versions) as the metadata record `manifest`. Liveliness changes are messages on `<prefix>/alive/<fid>` with the
payload `b"put"` or `b"delete"`.

MCAP numbers channels with 16 bits, and a show of more than about 16,000 FLSs has more keys than that (`world/`,
`alive/`, `notify` and a pose key per FLS). Past `KEYED_CHANNEL_FROM` channels every further key shares one channel,
`KEYED_TOPIC`, whose message encoding `swarical-keyed` prefixes each payload with its key (2-byte little-endian
length, then UTF-8); `read_messages` hands those back under their own keys, so readers see one layout at any size.

Views derived for viewers (docs/FORMATS.md "Foxglove view") use the same writer with channels that carry a schema
instead: Foxglove's own types in protobuf (their schemas from foxglove-sdk), our own records in JSON.
"""

from __future__ import annotations

import contextlib
import json
import os
import struct
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

from mcap._chunk_builder import ChunkBuilder
from mcap.opcode import Opcode
from mcap.reader import NonSeekingReader, make_reader
from mcap.records import MessageIndex, Statistics
from mcap.writer import CompressionType, Writer

from swarical import __version__
from swarical.errors import UserError
from swarical.files import atomic_output

FAST_PATH = True  # write through the writer's internals (see McapLog.__init__); tests turn it off
PROFILE = "swarical"
ENCODING = "msgpack"
PLAN_ATTACHMENT = "plan"
PLAN_MEDIA_TYPE = "application/x-swarical-plan"
MANIFEST = "manifest"
JSON_ENCODING = "json"
JSON_SCHEMA_ENCODING = "jsonschema"
KEYED_TOPIC = "swarical/+keyed"
KEYED_ENCODING = "swarical-keyed"
KEYED_CHANNEL_FROM = 65_000  # below MCAP's 65,535 channel ids, leaving room for a view's schema channels
_KEY_LENGTH = struct.Struct("<H")
# A message record: opcode, record length, then channel id, sequence, log time, publish time and the payload.
_MESSAGE_HEAD = struct.Struct("<BQHIQQ")
_MESSAGE_FIELDS_LEN = 22


@dataclass(frozen=True)
class LoggedMessage:
    key: str
    payload: bytes
    log_ns: int
    publish_ns: int


class McapLog:
    """Write a swarical MCAP file atomically: it appears under its name only once `close()` succeeded.

    Not thread-safe (nor is the mcap writer): give it one writer thread.
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self._output = atomic_output(path)
        self._tmp = self._output.__enter__()
        self._stream: BinaryIO = open(self._tmp, "wb")  # noqa: SIM115 (closed in close/abort)
        self._writer = Writer(self._stream, compression=CompressionType.ZSTD)
        self._writer.start(profile=PROFILE, library=f"swarical/{__version__}")
        # `Writer.add_message` costs ~10 µs a message (a record object, five struct calls, two seeks) and a simulation
        # writes up to half a million. `write` appends the very same record to the writer's open chunk and keeps the
        # writer's statistics and message index the same way (test_mcap_log checks the file is byte for byte what
        # add_message writes), through the writer's private state: mcap 1.6's `Writer` internals. pyproject.toml pins
        # mcap to the 1.6 series it was tested with; should those internals be missing all the same, `write` falls
        # back to the public `add_message` (slower, same file).
        self._chunk = None
        if FAST_PATH:
            try:
                self._chunk = self._writer._Writer__chunk_builder
                self._statistics = self._writer._Writer__statistics
                self._chunk_size = self._writer._Writer__chunk_size
                self._finish_chunk = self._writer._Writer__finalize_chunk
            except AttributeError:
                self._chunk = None
        self._channels: dict[str, int] = {}
        self._sequence = 0
        self.messages = 0

    def write(self, key: str, payload: bytes, log_ns: int, publish_ns: int) -> None:
        channel = self._channels.get(key)
        if channel is None:
            if len(self._channels) < KEYED_CHANNEL_FROM:
                channel = self._writer.register_channel(topic=key, message_encoding=ENCODING, schema_id=0)
                self._channels[key] = channel
            else:
                channel = self._keyed_channel()
                encoded = key.encode()
                payload = _KEY_LENGTH.pack(len(encoded)) + encoded + payload
        self._sequence += 1
        if self._chunk is None:
            self._writer.add_message(channel_id=channel, log_time=log_ns, data=payload, publish_time=publish_ns,
                                     sequence=self._sequence)
            self.messages += 1
            return
        stats = self._statistics
        _widen(stats, stats.message_count == 0, log_ns)
        stats.channel_message_counts[channel] += 1
        stats.message_count += 1
        chunk = self._chunk
        _widen(chunk, chunk.num_messages == 0, log_ns)
        buffer = chunk.record_writer._buffer
        index = chunk.message_indices.get(channel)
        if index is None:
            index = chunk.message_indices[channel] = MessageIndex(channel_id=channel, records=[])
        index.records.append((log_ns, buffer.tell()))
        chunk.num_messages += 1
        buffer.write(_MESSAGE_HEAD.pack(Opcode.MESSAGE, _MESSAGE_FIELDS_LEN + len(payload), channel, self._sequence,
                                        log_ns, publish_ns))
        buffer.write(payload)
        if buffer.tell() > self._chunk_size:
            self._finish_chunk()
        self.messages += 1

    def _keyed_channel(self) -> int:
        """The channel every key past the first `KEYED_CHANNEL_FROM` shares (registered on first use)."""
        channel = self._channels.get(KEYED_TOPIC)
        if channel is None:
            channel = self._writer.register_channel(topic=KEYED_TOPIC, message_encoding=KEYED_ENCODING, schema_id=0)
            self._channels[KEYED_TOPIC] = channel
        return channel

    def add_json_channel(self, topic: str, schema_name: str, schema: dict) -> None:
        """Register `topic` as a JSON channel described by a JSON schema; then `write(topic, json_bytes, ...)`."""
        self.add_schema_channel(topic, schema_name, JSON_SCHEMA_ENCODING, json.dumps(schema).encode(), JSON_ENCODING)

    def add_schema_channel(self, topic: str, schema_name: str, schema_encoding: str, schema_data: bytes,
                           message_encoding: str) -> None:
        """Register `topic` with a schema (e.g. a Foxglove SDK type's protobuf schema); then `write(topic, ...)`."""
        if topic in self._channels:
            raise ValueError(f"channel {topic!r} is already registered")
        schema_id = self._writer.register_schema(name=schema_name, encoding=schema_encoding, data=schema_data)
        self._channels[topic] = self._writer.register_channel(topic=topic, message_encoding=message_encoding,
                                                              schema_id=schema_id)

    def attach_plan(self, plan_bytes: bytes, at_ns: int = 0) -> None:
        self._writer.add_attachment(create_time=at_ns, log_time=at_ns, name=PLAN_ATTACHMENT,
                                    media_type=PLAN_MEDIA_TYPE, data=plan_bytes)

    def add_manifest(self, manifest: dict[str, str]) -> None:
        self._writer.add_metadata(MANIFEST, {str(k): str(v) for k, v in manifest.items()})

    def close(self) -> None:
        self._writer.finish()
        self._stream.close()
        self._output.__exit__(None, None, None)

    def abort(self) -> None:
        """Drop the partial file (used when the run fails, also after a `close()` that failed half-way)."""
        with contextlib.suppress(OSError, ValueError):
            self._stream.close()
        error = RuntimeError("aborted")
        self._output.__exit__(RuntimeError, error, None)

    def __enter__(self) -> McapLog:
        return self

    def __exit__(self, exc_type: object, exc: object, tb: object) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()


def _widen(span: Statistics | ChunkBuilder, first: bool, log_ns: int) -> None:
    """Stretch the message time range of the file's statistics or of the open chunk to cover `log_ns`."""
    if first or log_ns < span.message_start_time:
        span.message_start_time = log_ns
    if log_ns > span.message_end_time:
        span.message_end_time = log_ns


def _open(path: str | os.PathLike[str]) -> BinaryIO:
    p = Path(path)
    if not p.is_file():
        raise UserError(f"{p}: no such MCAP file")
    return open(p, "rb")


def read_messages(path: str | os.PathLike[str], log_time_order: bool = True) -> Iterator[LoggedMessage]:
    """Every message of a swarical MCAP file, in log-time order (or, much faster for large files, in the order they
    were written: read straight through, one chunk in memory at a time; mcap's seeking reader would first decompress
    every chunk of the file when not asked for log-time order)."""
    with _open(path) as stream:
        try:
            reader = make_reader(stream) if log_time_order else NonSeekingReader(stream)
            for _schema, channel, message in reader.iter_messages(log_time_order=log_time_order):
                key, data = channel.topic, message.data
                if channel.message_encoding == KEYED_ENCODING:
                    end = _KEY_LENGTH.size + _KEY_LENGTH.unpack_from(data)[0]
                    key, data = data[_KEY_LENGTH.size:end].decode(), data[end:]
                yield LoggedMessage(key, data, message.log_time, message.publish_time)
        except UserError:
            raise
        except Exception as exc:
            raise UserError(f"{path}: not a readable MCAP file ({exc.__class__.__name__}: {exc})") from None


def read_plan_bytes(path: str | os.PathLike[str]) -> bytes:
    """The plan attached to a log, as file bytes (load them with the planner's plan-file reader)."""
    with _open(path) as stream:
        try:
            for attachment in make_reader(stream).iter_attachments():
                if attachment.name == PLAN_ATTACHMENT:
                    return attachment.data
        except Exception as exc:
            raise UserError(f"{path}: not a readable MCAP file ({exc.__class__.__name__}: {exc})") from None
    raise UserError(f"{path}: no '{PLAN_ATTACHMENT}' attachment (not a swarical log?)")


def read_manifest(path: str | os.PathLike[str]) -> dict[str, str]:
    with _open(path) as stream:
        try:
            for record in make_reader(stream).iter_metadata():
                if record.name == MANIFEST:
                    return dict(record.metadata)
        except Exception as exc:
            raise UserError(f"{path}: not a readable MCAP file ({exc.__class__.__name__}: {exc})") from None
    return {}
