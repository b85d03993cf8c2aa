"""Our closest point on a triangle (planner.triangles, BLAS-free for the same bits on every machine) is trimesh's."""

import numpy as np
import trimesh

from planner.triangles import closest_points


def test_closest_points_agree_with_trimesh_in_every_region_of_the_triangle():
    rng = np.random.default_rng(7)
    triangles = rng.normal(size=(5000, 3, 3))
    points = rng.normal(size=(5000, 3)) * 3  # far and near: vertex, edge and face regions all occur
    ours, theirs = closest_points(triangles, points), trimesh.triangles.closest_point(triangles, points)
    assert np.abs(ours - theirs).max() < 1e-12
    # which region each answer lies in: at a vertex, on an edge (not at a vertex) or inside the face
    bary = trimesh.triangles.points_to_barycentric(triangles, ours)
    at_vertex = np.isclose(bary, 1.0, atol=1e-9).any(axis=1)
    on_edge = ~at_vertex & np.isclose(bary, 0.0, atol=1e-9).any(axis=1)
    inside = ~at_vertex & ~on_edge
    assert min(at_vertex.sum(), on_edge.sum(), inside.sum()) > 100
