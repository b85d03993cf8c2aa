"""Reference mode reproduces the public reference's planner outputs and the paper's planner numbers (SPEC 2.3–2.8)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from planner_testdata import DATA, reference_txt
from sklearn.cluster import KMeans

from planner.pipeline import PlanRequest, plan_from_input
from planner.reference_io import read_reference_plan
from planner.stats import plan_statistics, swarm_depths


def reference_plan(group: int):
    return plan_from_input(PlanRequest(str(reference_txt(group)), group=group, scale=0.034, tmin_m=0.0612,
                                       tmax_m=0.0782, dark="reference", cameras="reference")).plan


@pytest.mark.parametrize(("group", "dark", "depth", "mix"), [
    (5, 160, 43, (211, 1113, 208)), (10, 132, 38, (176, 1130, 198)), (50, 40, 12, (142, 1137, 133)),
    (150, 23, 4, (120, 1149, 126)), (200, 18, 4, (117, 1153, 120)),
])
def test_skateboard_reference_dark_counts_depths_and_camera_mix_match_paper(group, dark, depth, mix):
    plan = reference_plan(group)
    assert int(plan.dark.sum()) == dark
    assert int(swarm_depths(plan.swarm_parent).max()) == depth
    assert tuple(np.bincount(plan.camera, minlength=3)) == mix  # top, side, bottom; root of swarm 0 as side
    stats = plan_statistics(plan)
    assert stats["links_over_tmax"] == 0


def test_skateboard_g50_reference_plan_equals_the_references_sb_file():
    plan = reference_plan(50)
    sb = read_reference_plan(reference_txt(50, standby=True), 0.034)
    assert plan.fls_count == sb.fls_count == 1412
    np.testing.assert_allclose(plan.positions, sb.positions, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(plan.parent, sb.parent)
    np.testing.assert_array_equal(plan.anchor, sb.anchor)
    np.testing.assert_array_equal(plan.swarm, sb.swarm)
    np.testing.assert_array_equal(plan.swarm_parent, sb.swarm_parent)
    assert plan.dark[1372:].all() and not plan.dark[:1372].any()


def test_skateboard_g50_camera_mix_is_142_1137_133():
    cams = plan_statistics(reference_plan(50))["cameras"]
    assert (cams["top"], cams["side"], cams["bottom"]) == (142, 1137, 133)


@pytest.mark.parametrize("group", [5, 10, 50, 150, 200])
def test_sklearn_kmeans_seed_10_reproduces_the_reference_partition(group):
    """SPEC 2.3 checked this with scikit-learn 1.3.2; it still holds with the installed version."""
    table = np.loadtxt(reference_txt(group), delimiter=",")
    raw = np.loadtxt(DATA / "pointclouds" / "skateboard_1372.xyz")
    np.testing.assert_array_equal(table[:, :3], 100 * raw[:, [2, 0, 1]])
    labels = KMeans(n_clusters=math.ceil(len(raw) / group), random_state=10, n_init=1).fit(table[:, :3]).labels_
    reference = table[:, 3].astype(int)
    # same partition = the label pairs form a bijection
    assert len(set(zip(labels, reference, strict=True))) == len(set(reference)) == len(set(labels))
