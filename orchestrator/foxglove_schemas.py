"""JSON schemas of the Foxglove well-known types the Foxglove view uses, plus the view's own `/metrics` record.

Foxglove recognises a JSON channel by its schema *name* (`foxglove.SceneUpdate`, `foxglove.PointCloud`); the schema
text tells other readers what the messages hold. These follow Foxglove's published schemas for the fields we write
(every field listed is required, as in Foxglove's); times are `{"sec", "nsec"}` objects and `bytes` fields are
base64 strings.
"""

from __future__ import annotations

SCENE_UPDATE = "foxglove.SceneUpdate"
POINT_CLOUD = "foxglove.PointCloud"
METRICS = "swarical.ViewMetrics"

# NumericType values of foxglove.PackedElementField
UINT8, UINT32, FLOAT64 = 1, 5, 8
# LineType value of foxglove.LinePrimitive
LINE_LIST = 2


def _object(title: str, properties: dict) -> dict:
    return {"title": title, "type": "object", "properties": properties, "required": list(properties)}


def _array(items: dict) -> dict:
    return {"type": "array", "items": items}


_NUMBER = {"type": "number"}
_INTEGER = {"type": "integer", "minimum": 0}
_STRING = {"type": "string"}
_BOOLEAN = {"type": "boolean"}
TIME = _object("time", {"sec": _INTEGER, "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}})
DURATION = _object("duration", {"sec": {"type": "integer"}, "nsec": TIME["properties"]["nsec"]})
VECTOR3 = _object("foxglove.Vector3", {"x": _NUMBER, "y": _NUMBER, "z": _NUMBER})
POINT3 = _object("foxglove.Point3", {"x": _NUMBER, "y": _NUMBER, "z": _NUMBER})
QUATERNION = _object("foxglove.Quaternion", {"x": _NUMBER, "y": _NUMBER, "z": _NUMBER, "w": _NUMBER})
POSE = _object("foxglove.Pose", {"position": VECTOR3, "orientation": QUATERNION})
COLOR = _object("foxglove.Color", {"r": _NUMBER, "g": _NUMBER, "b": _NUMBER, "a": _NUMBER})
SPHERE = _object("foxglove.SpherePrimitive", {"pose": POSE, "size": VECTOR3, "color": COLOR})
LINE = _object("foxglove.LinePrimitive", {
    "type": {"type": "integer", "enum": [0, 1, 2]}, "pose": POSE, "thickness": _NUMBER, "scale_invariant": _BOOLEAN,
    "points": _array(POINT3), "color": COLOR, "colors": _array(COLOR), "indices": _array(_INTEGER)})
KEY_VALUE = _object("foxglove.KeyValuePair", {"key": _STRING, "value": _STRING})
_ANY_OBJECT = {"type": "object"}  # primitive kinds the view never fills (always empty lists)
SCENE_ENTITY = _object("foxglove.SceneEntity", {
    "timestamp": TIME, "frame_id": _STRING, "id": _STRING, "lifetime": DURATION, "frame_locked": _BOOLEAN,
    "metadata": _array(KEY_VALUE), "arrows": _array(_ANY_OBJECT), "cubes": _array(_ANY_OBJECT),
    "spheres": _array(SPHERE), "cylinders": _array(_ANY_OBJECT), "lines": _array(LINE),
    "triangles": _array(_ANY_OBJECT), "texts": _array(_ANY_OBJECT), "models": _array(_ANY_OBJECT)})
SCENE_ENTITY_DELETION = _object("foxglove.SceneEntityDeletion", {
    "timestamp": TIME, "type": {"type": "integer", "enum": [0, 1]}, "id": _STRING})
SCENE_UPDATE_SCHEMA = _object(SCENE_UPDATE, {"deletions": _array(SCENE_ENTITY_DELETION),
                                             "entities": _array(SCENE_ENTITY)})
PACKED_ELEMENT_FIELD = _object("foxglove.PackedElementField", {
    "name": _STRING, "offset": _INTEGER, "type": {"type": "integer", "enum": list(range(9))}})
POINT_CLOUD_SCHEMA = _object(POINT_CLOUD, {
    "timestamp": TIME, "frame_id": _STRING, "pose": POSE, "point_stride": _INTEGER,
    "fields": _array(PACKED_ELEMENT_FIELD), "data": {"type": "string", "contentEncoding": "base64"}})
_NUMBER_OR_NULL = {"type": ["number", "null"]}  # null while the metric is undefined (fewer than two FLSs landed)
METRICS_SCHEMA = _object(METRICS, {
    "timestamp": TIME, "t_s": _NUMBER, "hd_mm": _NUMBER_OR_NULL, "cd_mm": _NUMBER_OR_NULL, "cd_mm2": _NUMBER_OR_NULL,
    "parent_within": _NUMBER_OR_NULL, "fls_in_view": _INTEGER})
