"""Inputs: meshes (several bodies merged), point clouds with scale and axis permutation, built-ins without files."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from planner_testdata import DATA

from planner import builtins, shapes
from swarical.errors import UserError


def test_multi_body_mesh_is_merged_and_sized_to_its_longest_side():
    shape = shapes.load_shape(str(DATA / "meshes" / "quaternius_racecar.obj"), 1.5, None, None, 0.07)
    assert shape.kind == "mesh" and shape.points is None
    raw = trimesh.load(DATA / "meshes" / "quaternius_racecar.obj", process=False)
    assert isinstance(raw, trimesh.Scene) and len(raw.geometry) > 1
    assert len(shape.mesh.faces) == sum(len(g.faces) for g in raw.geometry.values())
    extent = shape.mesh.bounds[1] - shape.mesh.bounds[0]
    assert extent.max() == pytest.approx(1.5) and shape.mesh.bounds[0] == pytest.approx([0, 0, 0])


def test_point_cloud_is_permuted_then_scaled_like_the_reference():
    raw = np.loadtxt(DATA / "pointclouds" / "chess_408.xyz")
    shape = shapes.load_shape(str(DATA / "pointclouds" / "chess_408.xyz"), None, 1.36, "zxy", 0.07)
    np.testing.assert_allclose(shape.points, 1.36 * raw[:, [2, 0, 1]])


def test_csv_with_header_and_ply_point_cloud_are_read(tmp_path):
    points = np.random.default_rng(0).random((20, 3))
    csv = tmp_path / "cloud.csv"
    csv.write_text("x,y,z\n" + "\n".join(",".join(map(str, p)) for p in points))
    np.testing.assert_allclose(shapes.load_shape(str(csv), None, None, None, 0.07).points, points)
    ply = tmp_path / "cloud.ply"
    trimesh.PointCloud(points).export(ply)
    loaded = shapes.load_shape(str(ply), None, 2.0, None, 0.07)
    assert loaded.kind == "point-cloud"
    np.testing.assert_allclose(loaded.points, 2.0 * points)


@pytest.mark.parametrize("name", ["chess", "sphere", "torus"])
def test_builtin_meshes_are_closed_and_sized(name):
    shape = shapes.load_shape(f"builtin:{name}", 0.9, None, None, 0.07)
    assert shape.mesh.is_watertight
    assert (shape.mesh.bounds[1] - shape.mesh.bounds[0]).max() == pytest.approx(0.9, rel=1e-3)


def test_builtin_grid_has_the_requested_spacing():
    points = builtins.grid_points(0.7, 0.07)
    assert points.shape == (121, 3)
    spacing = np.sort(np.linalg.norm(points[1:] - points[0], axis=1))[0]
    assert spacing == pytest.approx(0.07)


def test_size_and_scale_together_are_refused():
    with pytest.raises(UserError, match="--size or --scale"):
        shapes.load_shape("builtin:chess", 1.0, 2.0, None, 0.07)
