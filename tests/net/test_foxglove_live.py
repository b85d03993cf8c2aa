"""`hub serve --foxglove PORT`: a real WebSocket client sees the advertised channels with the SDK's schemas,
subscribes, and receives the scene (targets, FLSs coloured by state) and the metrics while a show runs."""

from __future__ import annotations

import base64
import json
import struct
import time

import websocket
from net_helpers import AGENT, HUB, endpoint, finish, free_port, reaped, spawn, wait_for_text

from orchestrator import foxglove_live as fl
from orchestrator.foxglove_scene import POINT_DTYPE, STATE_COLORS, decode_points, message_class

SUBPROTOCOL = "foxglove.sdk.v1"


def _protobuf_class(channel: dict):
    """The message class the channel's advertised schema (a base64 FileDescriptorSet) describes."""
    return message_class(channel["schemaName"], base64.b64decode(channel["schema"]))


def test_live_view_advertises_sdk_schemas_and_streams_the_show(tmp_path, port, grid25):
    view_port = free_port()
    with reaped() as procs:
        hub = spawn([*HUB, "serve", str(grid25), "--show", "fox", "--listen", endpoint(port), "--duration", "12",
                     "--join-timeout", "30", "--foxglove", str(view_port)], tmp_path / "hub.log")
        procs.append(hub)
        wait_for_text(tmp_path / "hub.log", f"live view for Foxglove on ws://127.0.0.1:{view_port}", 30)
        ws = websocket.create_connection(f"ws://127.0.0.1:{view_port}", subprotocols=[SUBPROTOCOL], timeout=10)
        channels: dict[str, dict] = {}
        deadline = time.monotonic() + 20
        while len(channels) < 7 and time.monotonic() < deadline:
            op, data = ws.recv_data()
            if op == websocket.ABNF.OPCODE_TEXT:
                message = json.loads(data)
                if message["op"] == "advertise":
                    channels.update({c["topic"]: c for c in message["channels"]})
        assert set(channels) == {fl.TOPIC_TARGETS, fl.TOPIC_FLS_TREE, fl.TOPIC_SWARM_TREE, fl.TOPIC_FLS_SWARM,
                                 fl.TOPIC_FLS_STATE, fl.TOPIC_METRICS, fl.TOPIC_STATUS}
        for topic in (fl.TOPIC_TARGETS, fl.TOPIC_FLS_TREE, fl.TOPIC_SWARM_TREE):
            assert (channels[topic]["encoding"], channels[topic]["schemaName"]) == ("protobuf", "foxglove.SceneUpdate")
        assert channels[fl.TOPIC_FLS_STATE]["schemaName"] == "foxglove.PointCloud"
        assert channels[fl.TOPIC_METRICS]["encoding"] == "json"
        assert "hd_mm" in json.loads(channels[fl.TOPIC_METRICS]["schema"])["properties"]
        decoders = {topic: _protobuf_class(channels[topic]) for topic in (fl.TOPIC_TARGETS, fl.TOPIC_FLS_STATE)}
        wanted = [fl.TOPIC_TARGETS, fl.TOPIC_FLS_STATE, fl.TOPIC_METRICS]
        ws.send(json.dumps({"op": "subscribe", "subscriptions": [
            {"id": i, "channelId": channels[topic]["id"]} for i, topic in enumerate(wanted)]}))
        procs.append(spawn([*AGENT, "--ids", "0-24", "--show", "fox", "--connect", endpoint(port), "--wait", "20"],
                           tmp_path / "agent.log"))
        targets = clouds = None
        hd_mm: list[float] = []
        settled_color = bytes(STATE_COLORS["settled"])
        settled_seen = 0
        deadline = time.monotonic() + 40
        def done() -> bool:
            return bool(targets and settled_seen >= 20 and len(hd_mm) > 1 and min(hd_mm) < hd_mm[0] / 2)

        while time.monotonic() < deadline and not done():
            op, data = ws.recv_data()
            if op != websocket.ABNF.OPCODE_BINARY or data[0] != 1:
                continue
            subscription, _log_ns = struct.unpack_from("<IQ", data, 1)
            payload = data[13:]
            topic = wanted[subscription]
            if topic == fl.TOPIC_TARGETS:
                targets = decoders[topic].FromString(payload)
            elif topic == fl.TOPIC_FLS_STATE:
                cloud = decoders[topic].FromString(payload)
                assert cloud.frame_id == "show" and cloud.point_stride == POINT_DTYPE.itemsize
                points = decode_points(cloud.data)
                clouds = points
                rgba = points[["red", "green", "blue", "alpha"]].tolist()
                settled_seen = max(settled_seen, sum(bytes(c) == settled_color for c in rgba))
            elif json.loads(payload)["hd_mm"] is not None:
                hd_mm.append(json.loads(payload)["hd_mm"])
        ws.close()
        assert finish(hub, 60) == 0
    assert targets is not None and len(targets.entities[0].spheres) == 25
    assert clouds is not None and sorted(clouds["fid"].tolist()) == list(range(25)), "every FLS in the cloud"
    assert settled_seen >= 20, f"only {settled_seen} of 25 FLSs ever showed as settled while the show ran"
    print("HD over the live view, mm:", [round(v, 2) for v in hd_mm])
    assert len(hd_mm) > 1 and min(hd_mm) < hd_mm[0] / 2, f"HD never halved: {hd_mm}"
