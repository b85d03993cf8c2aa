"""Built-in shapes, made procedurally so the default job needs no data file.

  chess   a pawn-like chess piece: a profile revolved about Z (closed, watertight), height = size
  sphere  an icosphere, diameter = size
  torus   a ring lying flat, outer diameter = size
  grid    a flat square grid of points in the XY plane, side ≈ size, spacing (Tmin+Tmax)/2 (a point cloud)
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # imported by the mesh makers only: builtin:grid needs no trimesh
    import trimesh

BUILTIN_NAMES = ("chess", "sphere", "torus", "grid")
DEFAULT_SIZE_M = 1.0

# (radius, height) of the chess piece's outline, bottom to top, for a piece 1 unit tall.
_CHESS_PROFILE = (
    (0.0, 0.0), (0.30, 0.0), (0.30, 0.05), (0.26, 0.09), (0.26, 0.12), (0.18, 0.17), (0.12, 0.30),
    (0.09, 0.50), (0.16, 0.55), (0.16, 0.58), (0.08, 0.61), (0.06, 0.64),
)


def chess_piece(size_m: float) -> trimesh.Trimesh:
    """A chess pawn `size_m` tall: the outline above plus a round head, revolved about Z."""
    angles = np.linspace(-np.pi / 2, np.pi / 2, 13)[1:]
    head_r, head_z = 0.17, 0.64 + 0.17 * 0.8
    head = [(head_r * np.cos(a), head_z + head_r * np.sin(a)) for a in angles]
    profile = np.array([*_CHESS_PROFILE, *head], dtype=float)
    profile[-1, 0] = 0.0
    profile *= size_m / profile[:, 1].max()
    import trimesh

    return trimesh.creation.revolve(profile, sections=64)


def sphere(size_m: float) -> trimesh.Trimesh:
    import trimesh

    return trimesh.creation.icosphere(subdivisions=4, radius=size_m / 2)


def torus(size_m: float) -> trimesh.Trimesh:
    import trimesh

    minor = size_m / 8
    return trimesh.creation.torus(major_radius=size_m / 2 - minor, minor_radius=minor, major_sections=64,
                                  minor_sections=24)


def grid_points(size_m: float, spacing_m: float) -> np.ndarray:
    """A square lattice with `spacing_m` between neighbours, about `size_m` on a side (at least 2 × 2)."""
    per_side = max(2, round(size_m / spacing_m) + 1)
    axis = np.arange(per_side) * spacing_m
    x, y = np.meshgrid(axis, axis, indexing="ij")
    return np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
