"""A minimal client of the live view (`hub serve --foxglove PORT`), for tests and tools that read what Foxglove would
see: connect, read the advertised channels, subscribe, and decode the messages with the advertised schemas.

The Foxglove WebSocket protocol: JSON text frames (`serverInfo`, `advertise` with each channel's id, topic, encoding,
schema name and schema), a JSON `subscribe` from the client, then binary frames `0x01, subscription id (u32 LE), log
time (u64 LE), payload`. Needs websocket-client and protobuf (the test extra).
"""

from __future__ import annotations

import base64
import json
import struct
import time
from collections.abc import Iterator

from orchestrator.foxglove_scene import message_class

SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA = 0x01


class LiveViewClient:
    """One WebSocket connection to a live view on `url` (ws://127.0.0.1:PORT)."""

    def __init__(self, url: str, timeout_s: float = 10.0) -> None:
        import websocket

        self._ws = websocket.create_connection(url, subprotocols=[SUBPROTOCOL], timeout=timeout_s)
        self._text_opcode = websocket.ABNF.OPCODE_TEXT
        self._binary_opcode = websocket.ABNF.OPCODE_BINARY
        self.channels: dict[str, dict] = {}
        self._subscribed: list[str] = []
        self._decoders: dict[str, object] = {}

    def wait_for_channels(self, count: int, timeout_s: float) -> dict[str, dict]:
        """Read until `count` channels were advertised (or the time is up); {topic: advertised channel}."""
        deadline = time.monotonic() + timeout_s
        while len(self.channels) < count and time.monotonic() < deadline:
            op, data = self._ws.recv_data()
            if op == self._text_opcode:
                message = json.loads(data)
                if message.get("op") == "advertise":
                    self.channels.update({c["topic"]: c for c in message["channels"]})
        return self.channels

    def subscribe(self, topics: list[str]) -> None:
        self._subscribed = list(topics)
        self._ws.send(json.dumps({"op": "subscribe", "subscriptions": [
            {"id": i, "channelId": self.channels[topic]["id"]} for i, topic in enumerate(topics)]}))

    def messages(self, timeout_s: float) -> Iterator[tuple[str, int, object]]:
        """(topic, log time ns, message) for every message of the subscribed channels until `timeout_s` is up:
        protobuf messages decoded with their channel's advertised schema, JSON ones as dicts; ends early when the
        server closes."""
        import websocket

        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            try:
                op, data = self._ws.recv_data()
            except (websocket.WebSocketConnectionClosedException, ConnectionError):
                return  # the hub ended its show (and its server)
            if op != self._binary_opcode or data[0] != MESSAGE_DATA:
                continue
            subscription, log_ns = struct.unpack_from("<IQ", data, 1)
            topic = self._subscribed[subscription]
            yield topic, log_ns, self._decode(topic, data[13:])

    def _decode(self, topic: str, payload: bytes) -> object:
        channel = self.channels[topic]
        if channel["encoding"] == "json":
            return json.loads(payload)
        if topic not in self._decoders:
            self._decoders[topic] = message_class(channel["schemaName"], base64.b64decode(channel["schema"]))
        return self._decoders[topic].FromString(payload)

    def close(self) -> None:
        self._ws.close()

    def __enter__(self) -> LiveViewClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
