"""`hub serve --foxglove PORT`: a real WebSocket client sees the advertised channels with the SDK's schemas,
subscribes, and receives the scene (targets, FLSs coloured by state) and the metrics while a show runs."""

from __future__ import annotations

import json

from net_helpers import AGENT, HUB, endpoint, finish, free_port, reaped, spawn, wait_for_text

from orchestrator import foxglove_live as fl
from orchestrator.foxglove_client import LiveViewClient
from orchestrator.foxglove_scene import POINT_DTYPE, STATE_COLORS, decode_points

ALL_TOPICS = {fl.TOPIC_TARGETS, fl.TOPIC_FLS_TREE, fl.TOPIC_SWARM_TREE, fl.TOPIC_FLS_SWARM, fl.TOPIC_FLS_STATE,
              fl.TOPIC_METRICS, fl.TOPIC_STATUS}


def test_live_view_advertises_sdk_schemas_and_streams_the_show(tmp_path, port, grid25):
    view_port = free_port()
    targets = cloud = None
    hd_mm: list[float] = []
    settled_seen = 0
    with reaped() as procs:
        hub = spawn([*HUB, "serve", str(grid25), "--show", "fox", "--listen", endpoint(port), "--duration", "12",
                     "--join-timeout", "30", "--foxglove", str(view_port)], tmp_path / "hub.log")
        procs.append(hub)
        wait_for_text(tmp_path / "hub.log", f"live view for Foxglove on ws://127.0.0.1:{view_port}", 30)
        with LiveViewClient(f"ws://127.0.0.1:{view_port}") as client:
            channels = client.wait_for_channels(len(ALL_TOPICS), 20)
            assert set(channels) == ALL_TOPICS
            for topic in (fl.TOPIC_TARGETS, fl.TOPIC_FLS_TREE, fl.TOPIC_SWARM_TREE):
                assert (channels[topic]["encoding"], channels[topic]["schemaName"]) == ("protobuf",
                                                                                        "foxglove.SceneUpdate")
            for topic in (fl.TOPIC_FLS_STATE, fl.TOPIC_FLS_SWARM):
                assert (channels[topic]["encoding"], channels[topic]["schemaName"]) == ("protobuf",
                                                                                        "foxglove.PointCloud")
            assert channels[fl.TOPIC_METRICS]["encoding"] == channels[fl.TOPIC_STATUS]["encoding"] == "json"
            assert "hd_mm" in json.loads(channels[fl.TOPIC_METRICS]["schema"])["properties"]
            client.subscribe([fl.TOPIC_TARGETS, fl.TOPIC_FLS_STATE, fl.TOPIC_METRICS])
            procs.append(spawn([*AGENT, "--ids", "0-24", "--show", "fox", "--connect", endpoint(port), "--wait",
                                "20"], tmp_path / "agent.log"))
            settled_color = tuple(STATE_COLORS["settled"])
            for topic, _log_ns, message in client.messages(40):
                if topic == fl.TOPIC_TARGETS:
                    targets = message
                elif topic == fl.TOPIC_FLS_STATE:
                    assert message.frame_id == "show" and message.point_stride == POINT_DTYPE.itemsize
                    cloud = decode_points(message.data)
                    rgba = cloud[["red", "green", "blue", "alpha"]].tolist()
                    settled_seen = max(settled_seen, sum(tuple(c) == settled_color for c in rgba))
                elif message["hd_mm"] is not None:
                    hd_mm.append(message["hd_mm"])
                if targets and settled_seen >= 20 and len(hd_mm) > 1 and min(hd_mm) < hd_mm[0] / 2:
                    break
        assert finish(hub, 60) == 0
    assert targets is not None and len(targets.entities[0].spheres) == 25
    assert cloud is not None and sorted(cloud["fid"].tolist()) == list(range(25)), "every FLS in the cloud"
    assert settled_seen >= 20, f"only {settled_seen} of 25 FLSs ever showed as settled while the show ran"
    assert len(hd_mm) > 1 and min(hd_mm) < hd_mm[0] / 2, f"HD never halved: {hd_mm}"


def test_a_taken_live_view_port_is_a_one_line_error(tmp_path, port, grid25):
    import socket

    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        view_port = taken.getsockname()[1]
        with reaped() as procs:
            hub = spawn([*HUB, "serve", str(grid25), "--show", "taken", "--listen", endpoint(port), "--foxglove",
                         str(view_port)], tmp_path / "hub.log")
            procs.append(hub)
            assert finish(hub, 60) == 2
    said = (tmp_path / "hub.log").read_text().strip()
    assert said.startswith(f"hub: error: --foxglove {view_port}: cannot serve on 127.0.0.1:{view_port}"), said
    assert len(said.splitlines()) == 1
