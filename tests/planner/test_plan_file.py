"""The plan file round-trips exactly, is deterministic, readable with numpy alone, and a bad one is named precisely."""

from __future__ import annotations

import io
import json
import zipfile

import numpy as np
import pytest

from planner.pipeline import PlanRequest, plan_from_input
from planner.plan import NO_FLS
from planner.plan_file import is_plan_file, load_plan, plan_digest, plan_from_bytes, plan_to_bytes, save_plan
from swarical.errors import UserError


@pytest.fixture(scope="module")
def plan():
    return plan_from_input(PlanRequest("builtin:torus", group=20, size_m=0.8, seed=3)).plan


def _rewrite(data: bytes, name: str, content: bytes | None) -> bytes:
    """The plan bytes with member `name` replaced (or dropped when content is None)."""
    source = zipfile.ZipFile(io.BytesIO(data))
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w") as target:
        for member in source.namelist():
            if member != name:
                target.writestr(member, source.read(member))
        if content is not None:
            target.writestr(name, content)
    return out.getvalue()


def _array_bytes(array: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, array)
    return buffer.getvalue()


def test_plan_round_trips_through_a_file_exactly(plan, tmp_path):
    path = tmp_path / "torus.plan"
    save_plan(plan, path)
    loaded = load_plan(path)
    for name in ("positions", "dark", "swarm", "parent", "anchor", "camera", "swarm_parent"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(plan, name))
    assert (loaded.sensor, loaded.seed, loaded.source, loaded.group_size, loaded.options, loaded.planner_version) == (
        plan.sensor, plan.seed, plan.source, plan.group_size, plan.options, plan.planner_version)
    assert plan_digest(loaded) == plan_digest(plan)
    assert [p.name for p in tmp_path.iterdir()] == ["torus.plan"]  # no temporary file left behind


def test_same_seed_gives_the_same_bytes_and_another_seed_does_not(plan):
    again = plan_from_input(PlanRequest("builtin:torus", group=20, size_m=0.8, seed=3)).plan
    other = plan_from_input(PlanRequest("builtin:torus", group=20, size_m=0.8, seed=4)).plan
    assert plan_to_bytes(again) == plan_to_bytes(plan)
    assert plan_digest(other) != plan_digest(plan)


def test_plan_file_is_readable_with_numpy_alone(plan, tmp_path):
    path = tmp_path / "p.plan"
    save_plan(plan, path)
    with np.load(path) as archive:
        meta = json.loads(archive["meta.json"])
        np.testing.assert_array_equal(archive["positions"], plan.positions)
    assert meta["format"] == "swarical-plan" and meta["fls"] == plan.fls_count and meta["seed"] == 3


def test_one_fls_assignment_is_taken_from_the_plan_index(plan):
    primary = int(plan.primaries[1])
    anchor = int(plan.anchor[primary])
    assert primary in plan.anchored(anchor)
    for fid in plan.children(primary):
        assert plan.parent[fid] == primary
    assert set(plan.members(1)) == set(np.flatnonzero(plan.swarm == 1))


@pytest.mark.parametrize(("member", "content", "message"), [
    ("meta.json", None, "no 'meta.json' member"),
    ("meta.json", b"{not json", "'meta.json' is damaged"),
    ("positions.npy", None, "field 'positions' is missing"),
    ("camera.npy", b"garbage", "field 'camera' is damaged"),
])
def test_damaged_members_are_named(plan, member, content, message):
    with pytest.raises(UserError, match=message) as error:
        plan_from_bytes(_rewrite(plan_to_bytes(plan), member, content), "bad.plan")
    assert str(error.value).startswith("bad.plan: ")


def test_truncated_file_is_not_a_plan(plan, tmp_path):
    path = tmp_path / "cut.plan"
    path.write_bytes(plan_to_bytes(plan)[:200])
    with pytest.raises(UserError, match=r"cut\.plan: not a swarical plan file"):
        load_plan(path)


def test_plan_files_are_recognised_by_content_not_suffix(plan, tmp_path):
    for name in ("a.plan", "b.npz", "c.anything"):
        save_plan(plan, tmp_path / name)
        assert is_plan_file(tmp_path / name)
    (tmp_path / "shape.obj").write_text("v 0 0 0\n")
    np.savez(tmp_path / "other.npz", x=np.zeros(3))
    assert not is_plan_file(tmp_path / "shape.obj") and not is_plan_file(tmp_path / "other.npz")
    assert not is_plan_file(tmp_path / "missing.plan")


def test_missing_plan_file_is_named(tmp_path):
    with pytest.raises(UserError, match="no such plan file"):
        load_plan(tmp_path / "nothing.plan")


def _with_array(plan, name, transform):
    array = getattr(plan, name).copy()
    transform(array)
    return _rewrite(plan_to_bytes(plan), f"{name}.npy", _array_bytes(array))


def test_wrong_dtype_is_named(plan):
    data = _rewrite(plan_to_bytes(plan), "swarm.npy", _array_bytes(plan.swarm.astype(np.float32)))
    with pytest.raises(UserError, match=r"field 'swarm' is float32\(.*expected int32"):
        plan_from_bytes(data, "x.plan")


def test_nan_coordinate_is_named_with_its_index(plan):
    def poison(a):
        a[5, 1] = np.nan

    with pytest.raises(UserError, match=r"field 'positions' holds a NaN.*index 5"):
        plan_from_bytes(_with_array(plan, "positions", poison), "x.plan")


def test_parent_cycle_is_detected(plan):
    members = plan.members(0)
    a, b = int(members[1]), int(members[2])

    def cycle(parent):
        parent[a], parent[b] = b, a

    with pytest.raises(UserError, match="field 'parent'"):
        plan_from_bytes(_with_array(plan, "parent", cycle), "x.plan")


def test_anchor_outside_parent_swarm_is_rejected(plan):
    primary = int(plan.primaries[2])
    wrong = int(plan.members(2)[-1]) if plan.swarm_parent[2] != 2 else NO_FLS

    def misplace(anchor):
        anchor[primary] = wrong

    with pytest.raises(UserError, match="field 'anchor'"):
        plan_from_bytes(_with_array(plan, "anchor", misplace), "x.plan")


def test_row_count_mismatch_is_named(plan):
    with pytest.raises(UserError, match="field 'dark' has"):
        plan_from_bytes(_rewrite(plan_to_bytes(plan), "dark.npy", _array_bytes(plan.dark[:-1])), "x.plan")
