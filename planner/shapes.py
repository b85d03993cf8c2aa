"""Planner inputs: meshes (trimesh; several bodies in one file are merged), point clouds (.xyz, .csv, .ply without
faces), reference plans (.txt, read by `reference_io`) and built-in shapes (`builtin:NAME`).

Coordinates are permuted first (`axes="zxy"` makes (x, y, z) := (z, x, y), as the reference does to put the
paper's clouds Z up), then sized: `size_m` scales the longest bounding-box side to that many metres and moves the
bounding box's low corner to the origin; `scale` multiplies coordinates (metres per input unit). Meshes and
built-ins default to `size_m` = 1.5 m and 1 m; clouds default to scale 1 (already metres).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from planner import builtins
from swarical.errors import UserError

if TYPE_CHECKING:  # trimesh is imported only for meshes: a point cloud plans without its 0.1–0.2 s import
    import trimesh

MESH_SUFFIXES = (".obj", ".stl", ".ply", ".off", ".glb", ".gltf")
CLOUD_SUFFIXES = (".xyz", ".csv", ".ply")
REFERENCE_SUFFIX = ".txt"
BUILTIN_PREFIX = "builtin:"
DEFAULT_MESH_SIZE_M = 1.5


@dataclass(frozen=True, eq=False)
class Shape:
    """A loaded input in metres: exactly one of `mesh` (to be sampled) and `points` (FLS positions) is set."""

    kind: str  # "mesh", "point-cloud" or "builtin"
    mesh: trimesh.Trimesh | None
    points: np.ndarray | None


def is_reference_plan(spec: str) -> bool:
    return not spec.startswith(BUILTIN_PREFIX) and Path(spec).suffix.lower() == REFERENCE_SUFFIX


def load_shape(spec: str, size_m: float | None, scale: float | None, axes: str | None,
               grid_spacing_m: float) -> Shape:
    """Load `spec` (a path or builtin:NAME) as a mesh or point cloud in metres."""
    if size_m is not None and scale is not None:
        raise UserError("give --size or --scale, not both")
    order = _axis_order(axes)
    if spec.startswith(BUILTIN_PREFIX):
        if axes is not None or scale is not None:
            raise UserError(f"{spec}: built-in shapes take --size only")
        return _builtin(spec, size_m or builtins.DEFAULT_SIZE_M, grid_spacing_m)
    path = Path(spec)
    if not path.is_file():
        raise UserError(f"{path}: no such file")
    if not os.access(path, os.R_OK):
        raise UserError(f"{path}: not readable")
    suffix = path.suffix.lower()
    if suffix in (".xyz", ".csv"):
        points = _read_cloud_text(path)
        return Shape("point-cloud", None, _sized(points[:, order], size_m, scale))
    if suffix not in MESH_SUFFIXES:
        raise UserError(f"{path}: not a mesh or point cloud (expected one of "
                        f"{', '.join(sorted(set(MESH_SUFFIXES + CLOUD_SUFFIXES)))}, or builtin:NAME)")
    import trimesh

    loaded = _read_trimesh(path)
    if isinstance(loaded, trimesh.PointCloud):
        points = _finite(np.asarray(loaded.vertices, dtype=float), path)
        return Shape("point-cloud", None, _sized(points[:, order], size_m, scale))
    mesh = _as_mesh(loaded, path)
    vertices = _finite(np.asarray(mesh.vertices, dtype=float), path)[:, order]
    if size_m is None and scale is None:
        size_m = DEFAULT_MESH_SIZE_M
    mesh = trimesh.Trimesh(vertices=_sized(vertices, size_m, scale), faces=mesh.faces, process=False)
    if not mesh.area > 0:
        raise UserError(f"{path}: the mesh has zero surface area")
    return Shape("mesh", mesh, None)


def _axis_order(axes: str | None) -> list[int]:
    if axes is None:
        return [0, 1, 2]
    if sorted(axes.lower()) != ["x", "y", "z"]:
        raise UserError(f"--axes must be a permutation of xyz (e.g. zxy), got {axes!r}")
    return ["xyz".index(a) for a in axes.lower()]


def _sized(points: np.ndarray, size_m: float | None, scale: float | None) -> np.ndarray:
    if scale is not None:
        return points * scale
    if size_m is None:
        return points
    low = points.min(axis=0)
    extent = float((points.max(axis=0) - low).max())
    if extent <= 0:
        raise UserError("the shape has no extent (all points coincide); cannot scale it to --size")
    return (points - low) * (size_m / extent)


def _finite(points: np.ndarray, path: Path) -> np.ndarray:
    if len(points) == 0:
        raise UserError(f"{path}: no points or vertices (empty shape)")
    bad = np.flatnonzero(~np.isfinite(points).all(axis=1))
    if bad.size:
        raise UserError(f"{path}: coordinate {int(bad[0]) + 1} is NaN or infinite")
    return points


def _read_cloud_text(path: Path) -> np.ndarray:
    """x y z per line (whitespace for .xyz, commas for .csv); one header line is allowed."""
    delimiter = "," if path.suffix.lower() == ".csv" else None
    try:
        try:
            points = np.loadtxt(path, delimiter=delimiter, ndmin=2, usecols=(0, 1, 2))
        except ValueError:
            points = np.loadtxt(path, delimiter=delimiter, ndmin=2, usecols=(0, 1, 2), skiprows=1)
    except (ValueError, IndexError) as exc:
        raise UserError(f"{path}: not a point cloud (expected x y z per line): {exc}") from None
    except OSError as exc:
        raise UserError(f"{path}: cannot read ({exc.strerror or exc})") from None
    return _finite(points, path)


def _read_trimesh(path: Path):
    import trimesh

    try:
        return trimesh.load(path, process=False)
    except Exception as exc:  # trimesh raises many kinds for a bad file
        raise UserError(f"{path}: not a mesh ({exc.__class__.__name__}: {exc})") from None


def _as_mesh(loaded, path: Path) -> trimesh.Trimesh:
    import trimesh

    if isinstance(loaded, trimesh.Scene):
        meshes = [g for g in loaded.dump() if isinstance(g, trimesh.Trimesh)] if loaded.geometry else []
        if not meshes:
            raise UserError(f"{path}: not a mesh, or an empty one (no triangles found)")
        loaded = trimesh.util.concatenate(meshes)
    if not isinstance(loaded, trimesh.Trimesh):
        raise UserError(f"{path}: not a triangle mesh ({type(loaded).__name__})")
    if len(loaded.faces) == 0:
        raise UserError(f"{path}: not a mesh, or an empty one (no faces)")
    return loaded


def _builtin(spec: str, size_m: float, grid_spacing_m: float) -> Shape:
    name = spec[len(BUILTIN_PREFIX):]
    if name == "grid":
        return Shape("builtin", None, builtins.grid_points(size_m, grid_spacing_m))
    makers = {"chess": builtins.chess_piece, "sphere": builtins.sphere, "torus": builtins.torus}
    if name not in makers:
        raise UserError(f"{spec}: unknown built-in shape (choose from {', '.join(builtins.BUILTIN_NAMES)})")
    return Shape("builtin", makers[name](size_m), None)
