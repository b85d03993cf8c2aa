"""The Foxglove view's own record, `/metrics` (JSON with a JSON schema); Foxglove's types (SceneUpdate, PointCloud)
come with their schemas from foxglove-sdk (orchestrator.foxglove_scene), none is written by hand."""

from __future__ import annotations

METRICS = "swarical.ViewMetrics"


def _object(title: str, properties: dict) -> dict:
    return {"title": title, "type": "object", "properties": properties, "required": list(properties)}


_NUMBER_OR_NULL = {"type": ["number", "null"]}  # null while the metric is undefined (fewer than two FLSs landed)
TIME = _object("time", {"sec": {"type": "integer", "minimum": 0},
                        "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}})
METRICS_SCHEMA = _object(METRICS, {
    "timestamp": TIME, "t_s": {"type": "number"}, "hd_mm": _NUMBER_OR_NULL, "cd_mm": _NUMBER_OR_NULL,
    "cd_mm2": _NUMBER_OR_NULL, "parent_within": _NUMBER_OR_NULL, "fls_in_view": {"type": "integer", "minimum": 0}})
