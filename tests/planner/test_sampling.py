"""Mesh → FLS cloud: nearest-neighbour spacing inside [Tmin, Tmax], the paper's density bounds, seeded repeatability."""

from __future__ import annotations

import numpy as np
import pytest
from planner_testdata import DATA

from planner import builtins, sampling, shapes
from planner.plan import TrackingSensor

SENSOR = TrackingSensor(0.06, 0.08)


def test_densities_follow_the_paper_formula():
    d_min, d_max = sampling.densities(SENSOR)
    assert d_min == pytest.approx(1 / (np.pi * 0.04**2)) and d_max == pytest.approx(1 / (np.pi * 0.03**2))
    big = sampling.densities(TrackingSensor(0.06, 0.08, fls_radius_m=0.05))
    assert big == pytest.approx((1 / (np.pi * 0.05**2),) * 2)  # R dominates both


@pytest.mark.parametrize("mesh_name", ["bunny_lowres_pybullet.obj", "chess_pawn_knotted_chalice.stl"])
def test_meshes_at_1_5_m_get_99_percent_of_spacings_in_range(mesh_name):
    mesh = shapes.load_shape(str(DATA / "meshes" / mesh_name), 1.5, None, None, 0.07).mesh
    points, report = sampling.sample_mesh(mesh, SENSOR, np.random.default_rng(0))
    spacing = sampling.nearest_spacing(points)
    assert np.mean((spacing >= 0.06) & (spacing <= 0.08)) >= 0.99
    assert report.nn_in_range == pytest.approx(np.mean((spacing >= 0.06) & (spacing <= 0.08)))
    assert report.count == len(points) <= np.ceil(report.count_min)
    assert report.area_m2 == pytest.approx(mesh.area)


def test_sampled_points_lie_on_the_surface():
    mesh = builtins.sphere(1.0)
    points, _ = sampling.sample_mesh(mesh, SENSOR, np.random.default_rng(1))
    radius = np.linalg.norm(points, axis=1)
    assert np.abs(radius - 0.5).max() < 0.002  # the icosphere's facets sit within 2 mm of the true sphere


def test_same_seed_gives_the_same_cloud_and_another_seed_another():
    mesh = builtins.torus(0.8)
    a, _ = sampling.sample_mesh(mesh, SENSOR, np.random.default_rng(5))
    b, _ = sampling.sample_mesh(mesh, SENSOR, np.random.default_rng(5))
    c, _ = sampling.sample_mesh(mesh, SENSOR, np.random.default_rng(6))
    np.testing.assert_array_equal(a, b)
    assert a.shape != c.shape or not np.array_equal(a, c)
