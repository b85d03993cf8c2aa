"""Dark standby FLSs: our chain makes every link ≤ Tmax and keeps clear of other FLSs; the reference apex rule."""

from __future__ import annotations

import numpy as np
import pytest

from planner.dark import arc_points, insert_dark
from planner.layout import layout_in_fid_order
from planner.plan import NO_FLS

TMIN, TMAX = 0.06, 0.08


def _two_swarm_layout(fls_gap: float, swarm_gap: float):
    """Swarm 0: FLSs 0 and 1 (1 is 0's child, `fls_gap` apart); swarm 1: FLS 2, anchored to 1 from `swarm_gap`."""
    positions = np.array([[0, 0, 0], [fls_gap, 0, 0], [fls_gap + swarm_gap, 0.001, 0]], dtype=float)
    return layout_in_fid_order(positions, swarm=np.array([0, 0, 1]), parent=np.array([NO_FLS, 0, NO_FLS]),
                               anchor=np.array([NO_FLS, NO_FLS, 1]), swarm_parent=np.array([NO_FLS, 0]))


def _links(layout):
    target = np.where(layout.anchor != NO_FLS, layout.anchor, layout.parent)
    fids = np.flatnonzero(target != NO_FLS)
    return np.linalg.norm(layout.positions[fids] - layout.positions[target[fids]], axis=1)


@pytest.mark.parametrize("gap", [0.081, 0.15, 0.33, 1.0])
def test_chain_makes_every_link_between_tmin_and_tmax(gap):
    layout, report = insert_dark(_two_swarm_layout(gap, gap * 0.9), "chain", TMIN, TMAX)
    links = _links(layout)
    assert links.max() <= TMAX + 1e-12 and links.min() >= TMIN - 1e-12
    expected = (int(np.ceil(gap / TMAX)) - 1) + (int(np.ceil(gap * 0.9 / TMAX)) - 1)
    assert report.added == layout.fls_count - 3 == expected
    assert layout.dark[3:].all() and not layout.dark[:3].any()


def test_chain_darks_join_the_link_swarm_and_the_anchor_swarm():
    layout, _ = insert_dark(_two_swarm_layout(0.2, 0.2), "chain", TMIN, TMAX)
    dark = np.flatnonzero(layout.dark)
    fls_chain = dark[layout.swarm[dark] == 0]
    assert layout.parent[1] in fls_chain and layout.anchor[2] in dark  # both links now go through dark FLSs
    assert (layout.swarm[dark] == 0).all()  # on the swarm-tree link they join the anchor's swarm 0
    assert layout.anchor[2] != 1 and layout.swarm[layout.anchor[2]] == 0


def test_chain_bows_away_from_a_crowding_fls():
    """A bystander sits where the arc would bulge on one side: the chosen arc keeps Tmin from it."""
    positions = np.array([[0, 0, 0], [0.1, 0, 0], [0.05, 0.045, 0.0]], dtype=float)
    layout = layout_in_fid_order(positions, swarm=np.zeros(3, int), parent=np.array([NO_FLS, 0, 0]),
                                 anchor=np.full(3, NO_FLS), swarm_parent=np.array([NO_FLS]))
    out, report = insert_dark(layout, "chain", TMIN, TMAX)
    darks = out.positions[out.dark]
    assert len(darks) == 1 and report.crowded == 0
    assert np.linalg.norm(darks - positions[2], axis=1).min() >= TMIN


def test_arc_points_have_equal_legs():
    start, end = np.zeros(3), np.array([0.3, 0.0, 0.0])
    points = arc_points(start, end, 5, 0.07, np.array([0.0, 1.0, 0.0]))
    chain = np.vstack([start, points, end])
    np.testing.assert_allclose(np.linalg.norm(np.diff(chain, axis=0), axis=1), 0.07, rtol=1e-9)


def _pair(vector):
    return layout_in_fid_order(np.array([[0, 0, 0], vector], dtype=float), swarm=np.zeros(2, int),
                               parent=np.array([NO_FLS, 0]), anchor=np.full(2, NO_FLS), swarm_parent=np.array([NO_FLS]))


def test_reference_rule_puts_one_apex_per_long_link_even_if_legs_stay_long():
    layout, report = insert_dark(_pair([0.0, 0.12, 0.16]), "reference", 0.0612, 0.0782, leg_slack_m=0.0034)
    assert report.added == 1
    assert _links(layout) == pytest.approx([0.1, 0.1], rel=1e-9)  # d/2 legs: the reference keeps them > Tmax
    apex = layout.positions[2]
    assert apex[0] == 0.0  # the reference's normal has no x component


def test_reference_rule_leg_is_half_of_tmin_plus_tmax_plus_slack_for_short_links():
    layout, _ = insert_dark(_pair([0.0, 0.0, 0.09]), "reference", 0.0612, 0.0782, leg_slack_m=0.0034)
    assert _links(layout) == pytest.approx([0.0714, 0.0714], rel=1e-9)


def test_reference_rule_bows_x_parallel_links_along_minus_y():
    # The reference's normal (y/z only) is zero here and it divides by it; we bow along -y, with its legs.
    layout, report = insert_dark(_pair([0.1, 0.0, 0.0]), "reference", 0.0612, 0.0782, leg_slack_m=0.0034)
    assert report.added == 1 and np.isfinite(layout.positions).all()
    leg = (0.0612 + 0.0782 + 0.0034) / 2  # 0.0714 m > half the 0.1 m link
    np.testing.assert_allclose(layout.positions[2], [0.05, -np.sqrt(leg**2 - 0.05**2), 0.0], rtol=1e-12)
    assert _links(layout) == pytest.approx([leg, leg], rel=1e-9)
    assert layout.parent[1] == 2 and layout.parent[2] == 0 and layout.dark[2]  # the link now runs through it


def test_no_dark_rule_leaves_the_layout_alone():
    layout = _two_swarm_layout(0.2, 0.2)
    out, report = insert_dark(layout, "none", TMIN, TMAX)
    assert out is layout and report.added == 0
