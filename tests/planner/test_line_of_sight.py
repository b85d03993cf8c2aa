"""Line of sight (paper step 2: a localizing FLS's camera must see its anchor): sighted trees use links some camera
type sees wherever the in-range graph allows, and the sighted dark rule detours the rest through one dark FLS."""

from __future__ import annotations

import numpy as np
import pytest
from planner_testdata import DATA
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from orchestrator.cli import main
from planner import trees
from planner.cameras import assign_cameras, seen_by_some_camera
from planner.dark import insert_dark
from planner.layout import layout_in_fid_order
from planner.pipeline import PlanRequest, check_request, plan_from_input
from planner.plan import NO_FLS
from planner.plan_file import load_plan
from planner.stats import plan_statistics
from sensing.visibility import camera_sees, get_lens
from swarical.errors import UserError

TMIN, TMAX, LENS = 0.06, 0.08, "wide"
SIGHT = trees.LineOfSight(TMAX, LENS)


def _elevated(deg: float, length: float = 0.07) -> np.ndarray:
    rad = np.radians(deg)
    return np.array([np.cos(rad), 0.0, np.sin(rad)]) * length


def _unseen(points: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> int:
    return int((~seen_by_some_camera(points[cols] - points[rows], LENS)).sum())


def _pieces_of_seen_links(points: np.ndarray) -> int:
    """The oracle, by brute force over all pairs: pieces of the graph of seen links ≤ Tmax."""
    i, j = np.triu_indices(len(points), 1)
    keep = (np.linalg.norm(points[j] - points[i], axis=1) <= TMAX) & seen_by_some_camera(points[j] - points[i], LENS)
    n = len(points)
    return connected_components(coo_matrix((np.ones(keep.sum()), (i[keep], j[keep])), shape=(n, n)),
                                directed=False)[0]


def test_seen_by_some_camera_misses_exactly_the_wide_lens_gap():
    vectors = np.array([_elevated(d) for d in (0, 23, 24, 40, 52, 53, 90, -35, -60)])
    assert list(seen_by_some_camera(vectors, LENS)) == [True, True, False, False, False, True, True, False, True]


@pytest.mark.parametrize("lens", ["wide", "regular", "wide-datasheet"])
def test_seen_by_some_camera_is_the_union_of_camera_sees_over_the_three_types(lens):
    """The one-pass union must agree with `camera_sees` everywhere, edges of the fields of view and zero included."""
    rng = np.random.default_rng(3)
    lens_fov = get_lens(lens)
    edges = [lens_fov.vfov_deg / 2, 90 - lens_fov.hfov_deg / 2, -lens_fov.vfov_deg / 2, lens_fov.hfov_deg / 2 - 90]
    vectors = np.vstack([rng.normal(size=(5000, 3)), [_elevated(d) for d in edges], np.zeros((2, 3)),
                         [[0.0, 0.0, 1.0], [0.0, 0.0, -2.0]]])
    union = np.logical_or.reduce([camera_sees(kind, vectors, lens) for kind in ("top", "side", "bottom")])
    assert 0 < union.sum() < len(vectors)
    np.testing.assert_array_equal(seen_by_some_camera(vectors, lens), union)


def test_sighted_mst_takes_the_longer_seen_link_over_the_shorter_unseen_one():
    """0–1 (65 mm at 35°, unseen) is shorter than 0–2 (73 mm, level, seen); 2–1 is steep (62°, seen)."""
    one = _elevated(35, 0.065)
    points = np.array([[0.0, 0.0, 0.0], one, [one[0] + 0.02, 0.0, 0.0]])
    plain = trees.euclidean_mst(points)
    assert _unseen(points, *plain) == 1
    rows, cols = trees.sighted_mst(points, SIGHT)
    assert len(rows) == 2 and _unseen(points, rows, cols) == 0


def test_sighted_mst_falls_back_to_unseen_and_long_links_only_to_span():
    points = np.array([[0.0, 0.0, 0.0], _elevated(35), [0.5, 0.0, 0.0]])  # 0–1 unseen; 2 is 0.43 m away from both
    rows, cols = trees.sighted_mst(points, SIGHT)
    assert len(rows) == 2
    assert {frozenset(e) for e in zip(rows.tolist(), cols.tolist(), strict=True)} >= {frozenset((0, 1))}


@pytest.mark.parametrize("seed", [0, 1])
def test_sighted_mst_has_the_fewest_unseen_links_a_spanning_tree_can_have(seed):
    """A jittered lattice tilted 35° (its links are in and out of the gap): the tree reaches the lower bound."""
    rng = np.random.default_rng(seed)
    grid = np.stack(np.meshgrid(np.arange(12), np.arange(12), indexing="ij"), axis=-1).reshape(-1, 2) * 0.066
    tilt = np.radians(35)
    points = np.column_stack([grid[:, 0] * np.cos(tilt), grid[:, 1], grid[:, 0] * np.sin(tilt)])
    points += rng.normal(scale=0.003, size=points.shape)
    rows, cols = trees.sighted_mst(points, SIGHT)
    assert len(rows) == len(points) - 1
    assert np.linalg.norm(points[rows] - points[cols], axis=1).max() <= TMAX
    unseen = _unseen(points, rows, cols)
    assert unseen == trees.unseen_lower_bound(points, SIGHT) == _pieces_of_seen_links(points) - 1
    assert unseen < _unseen(points, *trees.euclidean_mst(points))


def test_closest_seen_pair_prefers_a_seen_link_within_tmax_to_the_closest_one():
    a = np.array([[0.0, 0.0, 0.0]])
    b = np.array([_elevated(35, 0.062), _elevated(5, 0.075), _elevated(0, 0.2)])
    assert trees.closest_seen_pair(a, b, SIGHT) == (0, 1)
    assert trees.closest_pair(a, b) == (0, 0)
    assert trees.closest_seen_pair(a, b[[0, 2]], SIGHT) == (0, 0)  # nothing seen within Tmax: the closest pair


def _star(vectors):
    positions = np.vstack([[0, 0, 0], -np.asarray(vectors, dtype=float)])
    n = len(positions)
    return layout_in_fid_order(positions, swarm=np.zeros(n, int), parent=np.array([NO_FLS] + [0] * (n - 1)),
                               anchor=np.full(n, NO_FLS), swarm_parent=np.array([NO_FLS]))


@pytest.mark.parametrize("deg", [30, 40, 50, -45])
def test_sighted_dark_detours_an_unseen_link_through_two_seen_legs_in_range(deg):
    layout = _star([_elevated(deg), _elevated(0)])
    assert assign_cameras(layout, "fov", LENS)[1].size == 1
    out, report = insert_dark(layout, "sighted", TMIN, TMAX, lens=LENS)
    assert report.added == out.fls_count - 3 == 1 and report.crowded == 0
    unseen = assign_cameras(out, "fov", LENS)[1]
    assert unseen.size == 0
    dark = 3
    legs = [out.positions[0] - out.positions[dark], out.positions[dark] - out.positions[1]]
    assert out.parent[1] == dark and out.parent[dark] == 0
    assert all(TMIN <= np.linalg.norm(leg) <= TMAX for leg in legs)
    assert insert_dark(layout, "chain", TMIN, TMAX)[1].added == 0  # the chain rule fixes range only


@pytest.fixture(scope="module")
def chess_plans():
    return {(t, d): plan_from_input(PlanRequest("builtin:chess", trees=t, dark=d)).plan
            for t, d in (("sighted", "sighted"), ("sighted", "chain"), ("mst", "chain"))}


def test_default_chess_plan_leaves_no_link_unseen_and_every_link_in_range(chess_plans):
    stats = plan_statistics(chess_plans["sighted", "sighted"])
    assert stats["unseen_links"] == 0
    assert stats["links_over_tmax"] == stats["links_under_tmin"] == 0
    assert stats["options"]["trees"] == "sighted" and stats["options"]["dark"] == "sighted"


def test_sighted_chess_trees_reach_the_unseen_lower_bound_and_each_detour_costs_one_dark_fls(chess_plans):
    sighted, plain = (plan_statistics(chess_plans[t, "chain"]) for t in ("sighted", "mst"))
    cloud = chess_plans["mst", "chain"].positions
    assert sighted["dark"] == plain["dark"] == 0
    assert sighted["unseen_links"] == trees.unseen_lower_bound(cloud, SIGHT) < plain["unseen_links"]
    assert plan_statistics(chess_plans["sighted", "sighted"])["dark"] == sighted["unseen_links"]


def test_raw_skateboard_default_plan_sees_every_link_with_few_dark_flss():
    """Measured: the paper's trees leave 189 links unseen; sighted swarms and trees 38 (the bound is 32), which the
    detours turn into 37 more dark FLSs (40 in all, 3 of them for long links)."""
    cloud = str(DATA / "pointclouds" / "skateboard_1372.xyz")
    default, trees_only, paper = (plan_statistics(plan_from_input(PlanRequest(cloud, axes="zxy", scale=3.4, **kw)).plan)
                                  for kw in ({}, {"dark": "chain"}, {"dark": "chain", "trees": "mst"}))
    assert default["unseen_links"] == 0 and default["links_over_tmax"] == default["links_under_tmin"] == 0
    assert paper["unseen_links"] > 150 and trees_only["unseen_links"] <= 45
    assert trees_only["dark"] == paper["dark"] and default["dark"] <= trees_only["dark"] + trees_only["unseen_links"]
    assert default["dark"] <= 45 and default["fls_tree_link_m"]["max"] <= TMAX


def test_hub_plan_records_the_tree_and_dark_rules(tmp_path):
    out = tmp_path / "grid.plan"
    assert main(["plan", "builtin:grid", "--size", "0.3", "--trees", "mst", "--dark", "chain", "-o", str(out)]) == 0
    options = load_plan(out).options
    assert (options["trees"], options["dark"]) == ("mst", "chain")
    with pytest.raises(UserError, match="--trees must be one of sighted, mst"):
        check_request(PlanRequest("builtin:grid", trees="nope"))
