"""A Foxglove-viewable companion of a run log: Foxglove's own types with the SDK's schemas (docs/FORMATS.md).

Foxglove cannot decode our schema-less msgpack channels, so `hub replay RUN.mcap --foxglove VIEW.mcap` derives a
second MCAP from the log alone: the plan's targets and tree links (static, at the targets), the FLSs' true positions
(`world/` channels via `metrics.read_trajectories`) sampled every 1/rate s, and the HD series of `metrics`. All in
frame `show`, metres, on a clock that starts at the first `world/` record (the metrics' clock). The scene messages
are foxglove-sdk's (protobuf, built by orchestrator.foxglove_scene, the same as the live view's); `/metrics` is our
own JSON record.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from orchestrator import foxglove_scene as scene
from orchestrator import foxglove_schemas as fs
from orchestrator.metrics import Trajectories, measure_run, read_run
from swarical.errors import UserError
from swarical.mcap_log import McapLog, read_manifest

FRAME = scene.FRAME
DEFAULT_RATE_HZ = 10.0
TOPIC_TARGETS = "/targets"
TOPIC_FLS_TREE = "/links/fls_tree"
TOPIC_SWARM_TREE = "/links/swarm_tree"
TOPIC_FLS = "/fls"
TOPIC_METRICS = "/metrics"
PROTOBUF = "protobuf"


@dataclass(frozen=True)
class ViewSummary:
    output: str
    samples: int
    duration_s: float
    fls_count: int
    messages: int


def write_view(log: str | os.PathLike[str], output: str | os.PathLike[str],
               rate_hz: float = DEFAULT_RATE_HZ) -> ViewSummary:
    """Write the Foxglove view of the run log `log` to `output` (atomically), positions sampled at `rate_hz`."""
    if not (rate_hz > 0 and math.isfinite(rate_hz)):
        raise UserError(f"--rate {rate_hz}: expected a positive number of samples per second")
    plan, trajectories = read_run(str(log))
    metrics = measure_run(plan, trajectories, interval_s=1.0 / rate_hz)
    colors = scene.swarm_colors(plan.swarm)
    with McapLog(output) as view:
        view.add_manifest({**read_manifest(log), "foxglove_view_of": os.fspath(log), "foxglove_rate_hz": rate_hz})
        fls_links, swarm_links = scene.tree_links(plan)
        for topic, message in ((TOPIC_TARGETS, scene.targets_update(plan)),
                               (TOPIC_FLS_TREE, scene.lines_update("fls-tree", fls_links, scene.FLS_TREE_COLOR)),
                               (TOPIC_SWARM_TREE, scene.lines_update("swarm-tree", swarm_links,
                                                                     scene.SWARM_TREE_COLOR))):
            _add_sdk_channel(view, topic, message)
            view.write(topic, message.encode(), 0, 0)
        view.add_json_channel(TOPIC_METRICS, fs.METRICS, fs.METRICS_SCHEMA)
        series = metrics.as_json()["series"]
        cd_mm = [None if math.isnan(v) else v * 1e3 for v in metrics.cd_m.tolist()]
        for j, positions in enumerate(positions_at(trajectories, metrics.t_s, plan.fls_count)):
            t_ns = round(float(metrics.t_s[j]) * 1e9)
            present = np.flatnonzero(~np.isnan(positions[:, 0]))
            cloud = scene.fls_cloud(t_ns, present, positions[present], plan.swarm[present], colors[present])
            if j == 0:
                _add_sdk_channel(view, TOPIC_FLS, cloud)
            view.write(TOPIC_FLS, cloud.encode(), t_ns, t_ns)
            record = {"timestamp": {"sec": t_ns // 1_000_000_000, "nsec": t_ns % 1_000_000_000},
                      "t_s": float(metrics.t_s[j]), "hd_mm": series["hd_mm"][j], "cd_mm": cd_mm[j],
                      "cd_mm2": series["cd_mm2"][j], "parent_within": series["parent_within"][j],
                      "fls_in_view": int(present.size)}
            view.write(TOPIC_METRICS, json.dumps(record, separators=(",", ":")).encode(), t_ns, t_ns)
        messages = view.messages
    return ViewSummary(os.fspath(output), int(metrics.t_s.size), float(metrics.t_s[-1]), plan.fls_count, messages)


def positions_at(tr: Trajectories, samples: np.ndarray, fls_count: int) -> Iterator[np.ndarray]:
    """(N, 3) true positions at each sample time: each FLS's latest World record at or before it, NaN before its first.

    Yields the same buffer each time (copy it to keep it)."""
    ends = np.searchsorted(tr.t, samples + 1e-12, side="right")
    positions = np.full((fls_count, 3), np.nan)
    start = 0
    for end in ends:
        if end > start:
            fid = tr.fid[start:end]
            _, last_reversed = np.unique(fid[::-1], return_index=True)  # the latest record of each FLS in the slice
            latest = end - 1 - last_reversed
            positions[tr.fid[latest]] = tr.position[latest]
            start = end
        yield positions


def _add_sdk_channel(view: McapLog, topic: str, message) -> None:
    """Register `topic` with the protobuf schema foxglove-sdk ships for `message`'s type."""
    schema = type(message).get_schema()
    view.add_schema_channel(topic, schema.name, schema.encoding, bytes(schema.data), PROTOBUF)
