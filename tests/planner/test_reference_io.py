"""The reference's `.txt` + JSON format: import with fid/sid columns and scale, export back, errors named."""

from __future__ import annotations

import json

import numpy as np
import pytest
from planner_testdata import reference_txt

from planner.pipeline import PlanRequest, plan_from_input
from planner.reference_io import read_reference_plan, write_reference_plan
from swarical.errors import UserError


def test_import_places_rows_by_fid_and_scales_planner_units():
    table = np.loadtxt(reference_txt(50), delimiter=",")
    layout = read_reference_plan(reference_txt(50), 0.034)
    fid, sid = table[:, 4].astype(int), table[:, 3].astype(int)
    np.testing.assert_allclose(layout.positions[fid], table[:, :3] * 0.034)
    np.testing.assert_array_equal(layout.swarm[fid], sid)
    intra = json.loads(reference_txt(50).with_name("skateboard_1372_50_spanning_2_intra_localizer.json").read_text())
    assert all(layout.parent[int(c)] == p for c, p in intra.items())
    assert list(layout.fls_link_order) == [int(c) for c in intra]


def test_export_then_import_gives_the_same_plan(tmp_path):
    plan = plan_from_input(PlanRequest("builtin:sphere", size_m=0.6, group=15)).plan
    txt = tmp_path / "sphere.txt"
    write_reference_plan(plan, txt, 0.034)
    back = read_reference_plan(txt, 0.034)
    np.testing.assert_allclose(back.positions, plan.positions, rtol=1e-15, atol=1e-15)
    for name in ("swarm", "parent", "anchor", "swarm_parent"):
        np.testing.assert_array_equal(getattr(back, name), getattr(plan, name))


def test_inconsistent_localizer_is_named(tmp_path):
    for suffix in (".txt", "_intra_localizer.json"):
        source = reference_txt(50).with_name(f"skateboard_1372_50_spanning_2{suffix}")
        (tmp_path / f"bad{suffix}").write_text(source.read_text())
    (tmp_path / "bad_localizer.json").write_text(json.dumps({"3": [[558, 5]]}))
    with pytest.raises(UserError, match=r"bad_localizer\.json: entry '3' says FLS 3 is the primary of swarm 5"):
        read_reference_plan(tmp_path / "bad.txt", 0.034)
