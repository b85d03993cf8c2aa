"""The plan file: one `.npz` zip holding every array of a `Plan` plus a `meta.json` member (see docs/FORMATS.md).

Why npz: numpy alone reads it (`np.load(path)`), arrays stay binary and compact (100k FLSs ≈ 3 MB), and the JSON
member is readable by anything. The zip entries carry a fixed timestamp and order, so the same plan always gives the
same bytes and `plan_digest` identifies a plan. Loading checks everything and names the file and field at fault.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import zipfile
import zlib
from pathlib import Path

import numpy as np

from planner.plan import CAMERA_TYPES, Plan, TrackingSensor
from planner.plan_checks import check_plan
from swarical.errors import UserError
from swarical.files import atomic_output

FORMAT_NAME = "swarical-plan"
FORMAT_VERSION = 1  # a plan without standbys: written as version 1, so its bytes (and digest) stay what they were
STANDBY_VERSION = 2  # version 2 adds the member `standby.npy` (issue 11, hub plan --standbys)
READ_VERSIONS = (FORMAT_VERSION, STANDBY_VERSION)
STANDBY = ("standby", "bool", (), "N")
META_MEMBER = "meta.json"
# (member name, dtype, trailing shape) of every array; the leading dimension is N (FLS) or S (swarm).
ARRAYS: tuple[tuple[str, str, tuple[int, ...], str], ...] = (
    ("positions", "float64", (3,), "N"),
    ("dark", "bool", (), "N"),
    ("swarm", "int32", (), "N"),
    ("parent", "int32", (), "N"),
    ("anchor", "int32", (), "N"),
    ("camera", "int8", (), "N"),
    ("swarm_parent", "int32", (), "S"),
)
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)


def plan_to_bytes(plan: Plan) -> bytes:
    """The plan file's bytes (deterministic: the same plan always gives the same bytes)."""
    arrays = (*ARRAYS, STANDBY) if plan.standby.any() else ARRAYS
    meta = {
        "format": FORMAT_NAME,
        "version": STANDBY_VERSION if plan.standby.any() else FORMAT_VERSION,
        "planner_version": plan.planner_version,
        "source": plan.source,
        "seed": int(plan.seed),
        "group_size": int(plan.group_size),
        "options": dict(sorted(plan.options.items())),
        "sensor": {
            "tmin_m": float(plan.sensor.tmin_m),
            "tmax_m": float(plan.sensor.tmax_m),
            "fls_radius_m": float(plan.sensor.fls_radius_m),
            "camera": plan.sensor.camera,
            "error_pct": None if plan.sensor.error_pct is None else float(plan.sensor.error_pct),
        },
        "camera_types": list(CAMERA_TYPES),
        "fls": plan.fls_count,
        "swarms": plan.swarm_count,
    }
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=6) as archive:
        _write_member(archive, META_MEMBER, json.dumps(meta, indent=1, sort_keys=True).encode())
        for name, dtype, _shape, _dim in arrays:
            array_buffer = io.BytesIO()
            np.lib.format.write_array(array_buffer, np.ascontiguousarray(getattr(plan, name), dtype=dtype),
                                      allow_pickle=False)
            _write_member(archive, f"{name}.npy", array_buffer.getvalue())
    return buffer.getvalue()


def _write_member(archive: zipfile.ZipFile, name: str, data: bytes) -> None:
    info = zipfile.ZipInfo(name, date_time=_ZIP_TIME)
    info.compress_type = zipfile.ZIP_DEFLATED
    info.external_attr = 0o644 << 16
    archive.writestr(info, data, compresslevel=6)


def plan_digest(plan: Plan) -> str:
    """sha256 (hex) of the plan file's bytes: the identity of a plan across hub, agents and logs."""
    return hashlib.sha256(plan_to_bytes(plan)).hexdigest()


def save_plan(plan: Plan, path: str | os.PathLike[str]) -> None:
    """Write the plan file atomically (a reader never sees half a file)."""
    data = plan_to_bytes(plan)
    with atomic_output(path) as tmp:
        tmp.write_bytes(data)


def is_plan_file(path: str | os.PathLike[str]) -> bool:
    """True if `path` is a zip holding a swarical `meta.json` (any suffix: `.plan` and `.npz` are both used)."""
    try:
        with zipfile.ZipFile(path) as archive:
            return META_MEMBER in archive.namelist() and FORMAT_NAME.encode() in archive.read(META_MEMBER)
    except (OSError, zipfile.BadZipFile, zlib.error, ValueError):
        return False


def load_plan(path: str | os.PathLike[str]) -> Plan:
    """Read and check a plan file; any problem is a `UserError` naming the file and what is wrong."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except FileNotFoundError:
        raise UserError(f"{p}: no such plan file") from None
    except OSError as exc:
        raise UserError(f"{p}: cannot read plan file ({exc.strerror or exc})") from None
    return plan_from_bytes(data, str(p))


def plan_from_bytes(data: bytes, source_name: str) -> Plan:
    """Decode and check plan-file bytes; `source_name` (a path or a description) prefixes every error."""
    try:
        archive = zipfile.ZipFile(io.BytesIO(data))
        members = set(archive.namelist())
    except (zipfile.BadZipFile, OSError, ValueError) as exc:
        raise UserError(f"{source_name}: not a swarical plan file (not a zip/npz archive: {exc})") from None
    with archive:
        meta = _read_meta(archive, members, source_name)
        layout = (*ARRAYS, STANDBY) if meta["version"] == STANDBY_VERSION else ARRAYS
        arrays = {name: _read_array(archive, members, source_name, name, dtype, shape)
                  for name, dtype, shape, _dim in layout}
    counts = {"N": meta["fls"], "S": meta["swarms"]}
    for name, _dtype, _shape, dim in layout:
        if arrays[name].shape[0] != counts[dim]:
            raise UserError(f"{source_name}: field '{name}' has {arrays[name].shape[0]} rows, "
                            f"expected {counts[dim]} ({'fls' if dim == 'N' else 'swarms'} in {META_MEMBER})")
    sensor_meta = meta["sensor"]
    plan = Plan(
        positions=arrays["positions"], dark=arrays["dark"], swarm=arrays["swarm"], parent=arrays["parent"],
        anchor=arrays["anchor"], camera=arrays["camera"], swarm_parent=arrays["swarm_parent"],
        sensor=TrackingSensor(tmin_m=sensor_meta["tmin_m"], tmax_m=sensor_meta["tmax_m"],
                              fls_radius_m=sensor_meta["fls_radius_m"], camera=sensor_meta["camera"],
                              error_pct=sensor_meta["error_pct"]),
        seed=meta["seed"], source=meta["source"], group_size=meta["group_size"], options=meta["options"],
        planner_version=meta["planner_version"], standby=arrays.get("standby"),
    )
    check_plan(plan, source_name)
    return plan


def _read_meta(archive: zipfile.ZipFile, members: set[str], source_name: str) -> dict:
    if META_MEMBER not in members:
        raise UserError(f"{source_name}: not a swarical plan file (no '{META_MEMBER}' member)")
    try:
        meta = json.loads(archive.read(META_MEMBER))
    except (zipfile.BadZipFile, OSError, ValueError, zlib.error) as exc:
        raise UserError(f"{source_name}: '{META_MEMBER}' is damaged ({exc})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT_NAME:
        raise UserError(f"{source_name}: not a swarical plan file ('{META_MEMBER}' field 'format' is not "
                        f"'{FORMAT_NAME}')")
    if meta.get("version") not in READ_VERSIONS or isinstance(meta.get("version"), bool):
        raise UserError(f"{source_name}: plan format version {meta.get('version')!r} is not supported "
                        f"(this swarical reads versions {', '.join(map(str, READ_VERSIONS))})")
    expected = {"planner_version": str, "source": str, "seed": int, "group_size": int, "options": dict,
                "sensor": dict, "fls": int, "swarms": int, "camera_types": list}
    for key, kind in expected.items():
        if not isinstance(meta.get(key), kind) or isinstance(meta.get(key), bool):
            raise UserError(f"{source_name}: '{META_MEMBER}' field '{key}' is missing or not a {kind.__name__}")
    if meta["camera_types"] != list(CAMERA_TYPES):
        raise UserError(f"{source_name}: '{META_MEMBER}' field 'camera_types' is {meta['camera_types']}, "
                        f"expected {list(CAMERA_TYPES)}")
    if not all(isinstance(k, str) and isinstance(v, str) for k, v in meta["options"].items()):
        raise UserError(f"{source_name}: '{META_MEMBER}' field 'options' must map strings to strings")
    sensor = meta["sensor"]
    for key in ("tmin_m", "tmax_m", "fls_radius_m"):
        if not isinstance(sensor.get(key), int | float) or isinstance(sensor.get(key), bool):
            raise UserError(f"{source_name}: '{META_MEMBER}' field 'sensor.{key}' is missing or not a number")
    if not isinstance(sensor.get("camera"), str):
        raise UserError(f"{source_name}: '{META_MEMBER}' field 'sensor.camera' is missing or not a string")
    if sensor.get("error_pct") is not None and not isinstance(sensor["error_pct"], int | float):
        raise UserError(f"{source_name}: '{META_MEMBER}' field 'sensor.error_pct' must be a number or null")
    return meta


def _read_array(archive: zipfile.ZipFile, members: set[str], source_name: str, name: str, dtype: str,
                shape: tuple[int, ...]) -> np.ndarray:
    member = f"{name}.npy"
    if member not in members:
        raise UserError(f"{source_name}: field '{name}' is missing (no '{member}' member)")
    try:
        array = np.lib.format.read_array(io.BytesIO(archive.read(member)), allow_pickle=False)
    except (zipfile.BadZipFile, OSError, ValueError, zlib.error) as exc:
        raise UserError(f"{source_name}: field '{name}' is damaged ({exc})") from None
    if array.dtype != np.dtype(dtype) or array.shape[1:] != shape or array.ndim != 1 + len(shape):
        want = "(n, " + ", ".join(map(str, shape)) + ")" if shape else "(n,)"
        raise UserError(f"{source_name}: field '{name}' is {array.dtype}{array.shape}, expected {dtype}{want}")
    return array

