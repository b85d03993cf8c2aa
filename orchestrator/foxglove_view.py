"""A Foxglove-viewable companion of a run log: JSON channels with Foxglove's well-known schemas (docs/FORMATS.md).

Foxglove cannot decode our schema-less msgpack channels, so `hub replay RUN.mcap --foxglove VIEW.mcap` derives a
second MCAP from the log alone: the plan's targets and tree links (static, at the targets), the FLSs' true positions
(`world/` channels via `metrics.read_trajectories`) sampled every 1/rate s, and the HD series of `metrics`. All in
frame `show`, metres, on a clock that starts at the first `world/` record (the metrics' clock).
"""

from __future__ import annotations

import base64
import json
import math
import os
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from orchestrator import foxglove_schemas as fs
from orchestrator.metrics import Trajectories, measure_run, read_run
from planner.plan import NO_FLS, Plan
from swarical.errors import UserError
from swarical.mcap_log import McapLog, read_manifest

FRAME = "show"
DEFAULT_RATE_HZ = 10.0
TOPIC_TARGETS = "/targets"
TOPIC_FLS_TREE = "/links/fls_tree"
TOPIC_SWARM_TREE = "/links/swarm_tree"
TOPIC_FLS = "/fls"
TOPIC_METRICS = "/metrics"
ILLUMINATING = (1.0, 0.85, 0.2, 1.0)  # warm yellow
DARK = (0.3, 0.35, 0.5, 0.8)  # grey-blue
FLS_TREE_COLOR = (0.6, 0.6, 0.6, 0.6)
SWARM_TREE_COLOR = (1.0, 0.2, 0.2, 1.0)
# one point of the /fls cloud, little-endian as PackedElementField requires
POINT_DTYPE = np.dtype({"names": ["x", "y", "z", "fid", "swarm", "red", "green", "blue", "alpha"],
                        "formats": ["<f8", "<f8", "<f8", "<u4", "<u4", "u1", "u1", "u1", "u1"],
                        "offsets": [0, 8, 16, 24, 28, 32, 33, 34, 35], "itemsize": 36})
_FIELD_TYPES = {"<f8": fs.FLOAT64, "<u4": fs.UINT32, "u1": fs.UINT8}
POINT_FIELDS = [{"name": name, "offset": POINT_DTYPE.fields[name][1],
                 "type": _FIELD_TYPES[POINT_DTYPE.fields[name][0].str.replace("|", "")]}
                for name in POINT_DTYPE.names]
_IDENTITY_POSE = {"position": {"x": 0.0, "y": 0.0, "z": 0.0}, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}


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
    colors = swarm_colors(plan.swarm)
    with McapLog(output) as view:
        view.add_manifest({**read_manifest(log), "foxglove_view_of": os.fspath(log), "foxglove_rate_hz": rate_hz})
        view.add_json_channel(TOPIC_TARGETS, fs.SCENE_UPDATE, fs.SCENE_UPDATE_SCHEMA)
        view.add_json_channel(TOPIC_FLS_TREE, fs.SCENE_UPDATE, fs.SCENE_UPDATE_SCHEMA)
        view.add_json_channel(TOPIC_SWARM_TREE, fs.SCENE_UPDATE, fs.SCENE_UPDATE_SCHEMA)
        view.add_json_channel(TOPIC_FLS, fs.POINT_CLOUD, fs.POINT_CLOUD_SCHEMA)
        view.add_json_channel(TOPIC_METRICS, fs.METRICS, fs.METRICS_SCHEMA)
        _write(view, TOPIC_TARGETS, targets_update(plan), 0)
        fls_links, swarm_links = tree_links(plan)
        _write(view, TOPIC_FLS_TREE, lines_update("fls-tree", fls_links, FLS_TREE_COLOR), 0)
        _write(view, TOPIC_SWARM_TREE, lines_update("swarm-tree", swarm_links, SWARM_TREE_COLOR), 0)
        series = metrics.as_json()["series"]
        cd_mm = [None if math.isnan(v) else v * 1e3 for v in metrics.cd_m.tolist()]
        for j, positions in enumerate(positions_at(trajectories, metrics.t_s, plan.fls_count)):
            t_ns = round(float(metrics.t_s[j]) * 1e9)
            present = np.flatnonzero(~np.isnan(positions[:, 0]))
            _write(view, TOPIC_FLS, point_cloud(t_ns, present, positions[present], plan.swarm[present],
                                                colors[present]), t_ns)
            _write(view, TOPIC_METRICS, {"timestamp": _time(t_ns), "t_s": float(metrics.t_s[j]),
                                         "hd_mm": series["hd_mm"][j], "cd_mm": cd_mm[j],
                                         "cd_mm2": series["cd_mm2"][j], "parent_within": series["parent_within"][j],
                                         "fls_in_view": int(present.size)}, t_ns)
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


def swarm_colors(swarm: np.ndarray) -> np.ndarray:
    """(N, 4) uint8 RGBA per FLS, one colour per swarm (golden-ratio hues, so neighbouring ids differ)."""
    from matplotlib.colors import hsv_to_rgb

    hue = (swarm.astype(float) * 0.618033988749895) % 1.0
    rgb = hsv_to_rgb(np.stack([hue, np.full_like(hue, 0.75), np.full_like(hue, 0.95)], axis=1))
    return np.concatenate([np.round(rgb * 255), np.full((swarm.size, 1), 255)], axis=1).astype(np.uint8)


def tree_links(plan: Plan) -> tuple[np.ndarray, np.ndarray]:
    """(L, 2, 3) segments at the targets: FLS-tree (parent → child) and swarm-tree (anchor → child swarm's primary)."""
    children = np.flatnonzero(plan.parent != NO_FLS)
    anchored = np.flatnonzero(plan.anchor != NO_FLS)
    fls = np.stack([plan.positions[plan.parent[children]], plan.positions[children]], axis=1)
    swarm = np.stack([plan.positions[plan.anchor[anchored]], plan.positions[anchored]], axis=1)
    return fls, swarm


def targets_update(plan: Plan) -> dict:
    """The ground truth as one static entity: a sphere per target, illuminating and dark in different colours."""
    size = target_sphere_size(plan.positions)
    spheres = [{"pose": _pose(p), "size": {"x": size, "y": size, "z": size}, "color": _color(DARK if dark else
                                                                                              ILLUMINATING)}
               for p, dark in zip(plan.positions.tolist(), plan.dark.tolist(), strict=True)]
    return _scene_update("targets", spheres=spheres)


def target_sphere_size(positions: np.ndarray) -> float:
    """A third of the median target spacing, so spheres read as points without touching."""
    if positions.shape[0] < 2:
        return 0.01
    distance, _ = cKDTree(positions).query(positions, k=2)
    return float(np.median(distance[:, 1])) / 3


def lines_update(entity_id: str, segments: np.ndarray, color: tuple[float, ...]) -> dict:
    points = [{"x": x, "y": y, "z": z} for x, y, z in segments.reshape(-1, 3).tolist()]
    line = {"type": fs.LINE_LIST, "pose": _IDENTITY_POSE, "thickness": 2.0, "scale_invariant": True,
            "points": points, "color": _color(color), "colors": [], "indices": []}
    return _scene_update(entity_id, lines=[line])


def point_cloud(t_ns: int, fid: np.ndarray, positions: np.ndarray, swarm: np.ndarray, rgba: np.ndarray) -> dict:
    points = np.zeros(fid.size, dtype=POINT_DTYPE)
    points["x"], points["y"], points["z"] = positions.T
    points["fid"], points["swarm"] = fid, swarm
    points["red"], points["green"], points["blue"], points["alpha"] = rgba.T
    return {"timestamp": _time(t_ns), "frame_id": FRAME, "pose": _IDENTITY_POSE, "point_stride": POINT_DTYPE.itemsize,
            "fields": POINT_FIELDS, "data": base64.b64encode(points.tobytes()).decode("ascii")}


def decode_point_cloud(message: dict) -> np.ndarray:
    """The structured points of a `/fls` message (for readers and tests)."""
    return np.frombuffer(base64.b64decode(message["data"]), dtype=POINT_DTYPE)


def _scene_update(entity_id: str, spheres: list | None = None, lines: list | None = None) -> dict:
    entity = {"timestamp": _time(0), "frame_id": FRAME, "id": entity_id, "lifetime": {"sec": 0, "nsec": 0},
              "frame_locked": False, "metadata": [], "arrows": [], "cubes": [], "spheres": spheres or [],
              "cylinders": [], "lines": lines or [], "triangles": [], "texts": [], "models": []}
    return {"deletions": [], "entities": [entity]}


def _write(view: McapLog, topic: str, message: dict, t_ns: int) -> None:
    view.write(topic, json.dumps(message, separators=(",", ":")).encode(), t_ns, t_ns)


def _time(t_ns: int) -> dict:
    return {"sec": t_ns // 1_000_000_000, "nsec": t_ns % 1_000_000_000}


def _pose(p: list[float]) -> dict:
    return {"position": {"x": p[0], "y": p[1], "z": p[2]}, "orientation": _IDENTITY_POSE["orientation"]}


def _color(rgba: tuple[float, ...]) -> dict:
    return dict(zip("rgba", rgba, strict=True))
