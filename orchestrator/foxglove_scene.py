"""The show as Foxglove messages of the SDK's own schemas (foxglove-sdk `foxglove.messages`), built from numpy.

Shared by the live view (`hub serve --foxglove PORT`) and the file view (`hub replay --foxglove VIEW.mcap`): targets
as spheres (illuminating and dark in two colours), the FLS-tree and swarm-tree as line lists at the targets, and the
FLSs as a point cloud whose per-point colour says the swarm or the state. Frame `show`, metres, Z up.
"""

from __future__ import annotations

import numpy as np
from foxglove.messages import (
    Color,
    LinePrimitive,
    LinePrimitiveLineType,
    PackedElementField,
    PackedElementFieldNumericType,
    Point3,
    PointCloud,
    Pose,
    Quaternion,
    SceneEntity,
    SceneUpdate,
    SpherePrimitive,
    Timestamp,
    Vector3,
)
from scipy.spatial import cKDTree

from planner.plan import NO_FLS, Plan

FRAME = "show"
ILLUMINATING = (1.0, 0.85, 0.2, 1.0)  # warm yellow
DARK = (0.3, 0.35, 0.5, 0.8)  # grey-blue
FLS_TREE_COLOR = (0.6, 0.6, 0.6, 0.6)
SWARM_TREE_COLOR = (1.0, 0.2, 0.2, 1.0)
# The states the hub tells apart (orchestrator.live) and their colours (RGBA, 0-255)
STATE_COLORS = {
    "idle": (128, 128, 128, 255), "deploying": (80, 160, 255, 255), "localizing": (255, 160, 0, 255),
    "waiting": (200, 120, 255, 255), "settled": (40, 200, 80, 255), "astray": (255, 40, 200, 255),
    "failed": (230, 20, 20, 255),
}
UNKNOWN_STATE_COLOR = (255, 255, 255, 255)
# one point of an FLS cloud, little-endian as PackedElementField requires
POINT_DTYPE = np.dtype({"names": ["x", "y", "z", "fid", "swarm", "red", "green", "blue", "alpha"],
                        "formats": ["<f8", "<f8", "<f8", "<u4", "<u4", "u1", "u1", "u1", "u1"],
                        "offsets": [0, 8, 16, 24, 28, 32, 33, 34, 35], "itemsize": 36})
_NUMERIC = {"<f8": PackedElementFieldNumericType.Float64, "<u4": PackedElementFieldNumericType.Uint32,
            "u1": PackedElementFieldNumericType.Uint8}
_IDENTITY = Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)


def timestamp(t_ns: int) -> Timestamp:
    return Timestamp(sec=t_ns // 1_000_000_000, nsec=t_ns % 1_000_000_000)


def swarm_colors(swarm: np.ndarray) -> np.ndarray:
    """(N, 4) uint8 RGBA per FLS, one colour per swarm (golden-ratio hues, so neighbouring ids differ)."""
    from matplotlib.colors import hsv_to_rgb

    hue = (swarm.astype(float) * 0.618033988749895) % 1.0
    rgb = hsv_to_rgb(np.stack([hue, np.full_like(hue, 0.75), np.full_like(hue, 0.95)], axis=1))
    return np.concatenate([np.round(rgb * 255), np.full((swarm.size, 1), 255)], axis=1).astype(np.uint8)


def state_colors(states: list[str]) -> np.ndarray:
    """(N, 4) uint8 RGBA per FLS from its state's name (STATE_COLORS; white for a state this module does not know)."""
    return np.array([STATE_COLORS.get(s, UNKNOWN_STATE_COLOR) for s in states], dtype=np.uint8).reshape(-1, 4)


def tree_links(plan: Plan) -> tuple[np.ndarray, np.ndarray]:
    """(L, 2, 3) segments at the targets: FLS-tree (parent → child) and swarm-tree (anchor → child swarm's primary)."""
    children = np.flatnonzero(plan.parent != NO_FLS)
    anchored = np.flatnonzero(plan.anchor != NO_FLS)
    fls = np.stack([plan.positions[plan.parent[children]], plan.positions[children]], axis=1)
    swarm = np.stack([plan.positions[plan.anchor[anchored]], plan.positions[anchored]], axis=1)
    return fls, swarm


def target_sphere_size(positions: np.ndarray) -> float:
    """A third of the median target spacing, so spheres read as points without touching."""
    if positions.shape[0] < 2:
        return 0.01
    distance, _ = cKDTree(positions).query(positions, k=2)
    return float(np.median(distance[:, 1])) / 3


def targets_update(plan: Plan, t_ns: int = 0) -> SceneUpdate:
    """The ground truth as one entity: a sphere per target, illuminating and dark in different colours."""
    size = target_sphere_size(plan.positions)
    lit, dark = _color(ILLUMINATING), _color(DARK)
    spheres = [SpherePrimitive(pose=Pose(position=Vector3(x=x, y=y, z=z), orientation=_IDENTITY),
                               size=Vector3(x=size, y=size, z=size), color=dark if is_dark else lit)
               for (x, y, z), is_dark in zip(plan.positions.tolist(), plan.dark.tolist(), strict=True)]
    return _scene_update("targets", t_ns, spheres=spheres)


def lines_update(entity_id: str, segments: np.ndarray, color: tuple[float, ...], t_ns: int = 0) -> SceneUpdate:
    points = [Point3(x=x, y=y, z=z) for x, y, z in segments.reshape(-1, 3).tolist()]
    line = LinePrimitive(type=LinePrimitiveLineType.LineList, pose=Pose(position=Vector3(x=0.0, y=0.0, z=0.0),
                                                                         orientation=_IDENTITY),
                         thickness=2.0, scale_invariant=True, points=points, color=_color(color))
    return _scene_update(entity_id, t_ns, lines=[line])


def fls_cloud(t_ns: int, fid: np.ndarray, positions: np.ndarray, swarm: np.ndarray, rgba: np.ndarray) -> PointCloud:
    """The FLSs `fid` at `positions` as one point cloud (fields x, y, z, fid, swarm, red, green, blue, alpha)."""
    points = np.zeros(fid.size, dtype=POINT_DTYPE)
    points["x"], points["y"], points["z"] = positions.T
    points["fid"], points["swarm"] = fid, swarm
    points["red"], points["green"], points["blue"], points["alpha"] = rgba.T
    fields = [PackedElementField(name=name, offset=POINT_DTYPE.fields[name][1],
                                 type=_NUMERIC[POINT_DTYPE.fields[name][0].str.replace("|", "")])
              for name in POINT_DTYPE.names]
    return PointCloud(timestamp=timestamp(t_ns), frame_id=FRAME,
                      pose=Pose(position=Vector3(x=0.0, y=0.0, z=0.0), orientation=_IDENTITY),
                      point_stride=POINT_DTYPE.itemsize, fields=fields, data=points.tobytes())


def decode_points(data: bytes) -> np.ndarray:
    """The structured points of an FLS cloud's `data` (for readers and tests)."""
    return np.frombuffer(data, dtype=POINT_DTYPE)


def _color(rgba: tuple[float, ...]) -> Color:
    return Color(**dict(zip("rgba", rgba, strict=True)))


def _scene_update(entity_id: str, t_ns: int, spheres: list | None = None, lines: list | None = None) -> SceneUpdate:
    return SceneUpdate(entities=[SceneEntity(timestamp=timestamp(t_ns), frame_id=FRAME, id=entity_id,
                                             spheres=spheres or [], lines=lines or [])])


def message_class(schema_name: str, schema_data: bytes):
    """The protobuf message class a channel's schema (a serialized FileDescriptorSet, as foxglove-sdk writes and
    advertises it) describes: how a reader decodes these messages without Foxglove. Needs `protobuf` (the test
    extra)."""
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    pool = descriptor_pool.DescriptorPool()
    for file in descriptor_pb2.FileDescriptorSet.FromString(schema_data).file:
        pool.Add(file)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema_name))
