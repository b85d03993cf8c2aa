"""`hub replay RUN.mcap --foxglove VIEW.mcap`: a real simulated run converted, read back and checked field by field.

The scene channels carry foxglove-sdk's protobuf schemas; they are decoded here with the schema the file carries
(not with the SDK), so a message that does not match its channel's schema fails."""

import json
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from orchestrator import foxglove_schemas as fs
from orchestrator.cli import main
from orchestrator.foxglove_scene import decode_points, message_class
from orchestrator.foxglove_view import (
    TOPIC_FLS,
    TOPIC_FLS_TREE,
    TOPIC_METRICS,
    TOPIC_SWARM_TREE,
    TOPIC_TARGETS,
    positions_at,
)
from orchestrator.metrics import compute_metrics, read_trajectories
from planner.plan import NO_FLS
from planner.plan_file import load_plan
from swarical.mcap_log import McapLog

DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data"
RATE_HZ = 5.0


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A real 2-virtual-second simulation of the reference chess plan (199 FLSs, 99 dark, 2 swarms)."""
    d = tmp_path_factory.mktemp("foxglove")
    plan_path, log = d / "chess.npz", d / "run.mcap"
    assert main(["plan", str(DATA / "reference-plans" / "chess_100_50_spanning_2.txt"), "-o", str(plan_path),
                 "--scale", "0.023", "--range", "0.0598", "0.0805", "--dark", "reference", "--cameras",
                 "reference"]) == 0
    assert main(["simulate", str(plan_path), "-o", str(log), "--duration", "2", "--quiet"]) == 0
    view = d / "view.mcap"
    assert main(["replay", str(log), "--foxglove", str(view), "--rate", str(RATE_HZ)]) == 0
    return load_plan(plan_path), log, view


def _read_view(path):
    """{topic: (schema name, schema encoding, message encoding)} and {topic: [(log_time, message)]}: JSON records as
    dicts, protobuf messages decoded with the schema in the file."""
    schemas, messages, classes = {}, {}, {}
    with open(path, "rb") as stream:
        for schema, channel, message in make_reader(stream).iter_messages(log_time_order=True):
            schemas[channel.topic] = (schema.name, schema.encoding, channel.message_encoding)
            if channel.message_encoding == "json":
                decoded = json.loads(message.data)
            else:
                if channel.topic not in classes:
                    classes[channel.topic] = message_class(schema.name, schema.data)
                decoded = classes[channel.topic].FromString(message.data)
            messages.setdefault(channel.topic, []).append((message.log_time, decoded))
    return schemas, messages


def test_view_has_foxglove_channels_with_the_sdks_schemas(run):
    _, _, view = run
    schemas, _ = _read_view(view)
    assert {topic: s[0] for topic, s in schemas.items()} == {
        TOPIC_TARGETS: "foxglove.SceneUpdate", TOPIC_FLS_TREE: "foxglove.SceneUpdate",
        TOPIC_SWARM_TREE: "foxglove.SceneUpdate", TOPIC_FLS: "foxglove.PointCloud", TOPIC_METRICS: fs.METRICS}
    for topic, (_name, schema_encoding, message_encoding) in schemas.items():
        expected = ("jsonschema", "json") if topic == TOPIC_METRICS else ("protobuf", "protobuf")
        assert (schema_encoding, message_encoding) == expected, topic


def test_metrics_records_have_what_their_schema_requires(run):
    _, _, view = run
    _, messages = _read_view(view)
    required = set(fs.METRICS_SCHEMA["required"])
    assert all(set(record) == required for _, record in messages[TOPIC_METRICS])


def test_positions_are_sampled_at_the_rate_and_equal_the_trajectories(run):
    plan, log, view = run
    _, messages = _read_view(view)
    trajectories = read_trajectories(str(log), plan.fls_count)
    samples = np.arange(0.0, trajectories.t[-1] + 0.5 / RATE_HZ, 1.0 / RATE_HZ)
    assert trajectories.t[-1] > 1.0 and len(messages[TOPIC_FLS]) == len(messages[TOPIC_METRICS]) == samples.size
    times = np.array([t for t, _ in messages[TOPIC_FLS]])
    np.testing.assert_array_equal(times, np.round(samples * 1e9).astype(np.int64))
    for (t_ns, message), expected in zip(messages[TOPIC_FLS], positions_at(trajectories, samples, plan.fls_count),
                                         strict=True):
        assert (message.timestamp.seconds, message.timestamp.nanos) == (t_ns // 10**9, t_ns % 10**9)
        assert message.frame_id == "show" and message.point_stride == 36
        points = decode_points(message.data)
        present = np.flatnonzero(~np.isnan(expected[:, 0]))
        np.testing.assert_array_equal(points["fid"], present)
        np.testing.assert_array_equal(np.stack([points["x"], points["y"], points["z"]], axis=1), expected[present])
        np.testing.assert_array_equal(points["swarm"], plan.swarm[present])
        # independent of positions_at: the latest World record of each shown FLS at or before this sample
        k = np.searchsorted(trajectories.t, t_ns / 1e9 + 1e-12, side="right")
        for f, x in zip(points["fid"][:5], points["x"][:5], strict=False):
            assert x == trajectories.position[:k][trajectories.fid[:k] == f][-1, 0]
    first, last = (decode_points(messages[TOPIC_FLS][i][1].data) for i in (0, -1))
    assert first.size == last.size == plan.fls_count  # every FLS is shown from the start (at its dispatcher) ...
    assert np.median(np.abs(last["z"] - first["z"]) + np.abs(last["x"] - first["x"])) > 0.01  # ... and flew


def test_swarms_get_distinct_colours_in_the_cloud(run):
    plan, _, view = run
    _, messages = _read_view(view)
    points = decode_points(messages[TOPIC_FLS][-1][1].data)
    colours = {tuple(c) for c in np.stack([points["red"], points["green"], points["blue"]], axis=1).tolist()}
    assert len(np.unique(points["swarm"])) == plan.swarm_count == len(colours) == 2


def test_ground_truth_and_tree_links_are_static_at_the_targets(run):
    plan, _, view = run
    _, messages = _read_view(view)
    for topic in (TOPIC_TARGETS, TOPIC_FLS_TREE, TOPIC_SWARM_TREE):
        assert [t for t, _ in messages[topic]] == [0]
    spheres = messages[TOPIC_TARGETS][0][1].entities[0].spheres
    centres = np.array([[s.pose.position.x, s.pose.position.y, s.pose.position.z] for s in spheres])
    np.testing.assert_array_equal(centres, plan.positions)
    colours = [(s.color.r, s.color.g, s.color.b, s.color.a) for s in spheres]
    assert plan.dark.any() and ~plan.dark.all()
    assert {colours[i] for i in np.flatnonzero(plan.dark)}.isdisjoint(colours[i] for i in np.flatnonzero(~plan.dark))

    def segments(topic):
        line = messages[topic][0][1].entities[0].lines[0]
        assert line.type == 2  # LINE_LIST
        return np.array([[p.x, p.y, p.z] for p in line.points]).reshape(-1, 2, 3)

    children = np.flatnonzero(plan.parent != NO_FLS)
    fls = segments(TOPIC_FLS_TREE)
    np.testing.assert_array_equal(fls[:, 0], plan.positions[plan.parent[children]])
    np.testing.assert_array_equal(fls[:, 1], plan.positions[children])
    anchored = np.flatnonzero(plan.anchor != NO_FLS)
    swarm = segments(TOPIC_SWARM_TREE)
    assert swarm.shape[0] == plan.swarm_count - 1 == anchored.size
    np.testing.assert_array_equal(swarm[:, 1], plan.positions[anchored])


def test_metrics_channel_carries_the_hd_series_of_hub_metrics(run):
    _, log, view = run
    _, messages = _read_view(view)
    metrics, _ = compute_metrics(str(log), interval_s=1.0 / RATE_HZ)
    hd = [m["hd_mm"] for _, m in messages[TOPIC_METRICS]]
    assert hd == [None if np.isnan(v) else v * 1e3 for v in metrics.hd_m.tolist()]
    assert any(v is not None for v in hd)


def test_bad_input_is_a_one_line_error_with_exit_2(tmp_path, capsys):
    bogus = tmp_path / "bogus.mcap"
    bogus.write_bytes(b"not an mcap file")
    no_plan = tmp_path / "noplan.mcap"
    with McapLog(no_plan) as log:
        log.write("swarical/t/world/0", b"\x80", 1, 1)
    for source, expected in ((bogus, "not a readable MCAP file"), (no_plan, "no 'plan' attachment"),
                             (tmp_path / "missing.mcap", "no such MCAP file")):
        assert main(["replay", str(source), "--foxglove", str(tmp_path / "view.mcap")]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("hub: error: ") and expected in err and str(source.name) in err and "\n" not in err
    assert main(["replay", str(bogus), "--foxglove", str(tmp_path / "view.mcap"), "--rate", "0"]) == 2
    assert "--rate 0" in capsys.readouterr().err
    assert main(["replay", str(bogus), "--foxglove", str(tmp_path / "view.mcap"), "--republish"]) == 2
    assert "at most one" in capsys.readouterr().err
    assert not (tmp_path / "view.mcap").exists()
