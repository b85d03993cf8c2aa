"""Hot standbys (issue 11): `hub plan --standbys K` adds reserves, and in `hub simulate --fail-ids` they take the
failed FLSs' roles, so the lit shape closes its holes.

On a 121-FLS grid (3 swarms, 10 virtual seconds, exact sensor) FLSs 13 (the anchor of swarms 1 and 2), 39 (the primary
of swarm 1) and 100 (a member of swarm 2) fail at 4 s. Claims: the plan with 2 standbys per swarm is the plain plan
plus 6 dark leaves, each within [Tmin, Tmax] of its parent; with them every failed role is taken by the nearest
reserve of its swarm (`Takeover` records, `hub metrics` counts 3 failed, 3 replaced) and the final HD is within
max(2 × the failure-free run, failure-free + 1 mm); without them the same failures leave holes (HD over 10 mm). A
takeover swaps two ids and nothing else; the router's access list lets a reserve send what its swarm's roles send.
"""

from __future__ import annotations

import json
import subprocess
import sys
import zipfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from agent.config import CoreConfig
from agent.core import FlsCore
from agent.events import MessageReceived, Move, MoveFinished, Started
from agent.protocol import Role, Takeover, decode
from agent.standby_takeover import reassigned
from orchestrator.assignments import assignment_for
from orchestrator.cli import main as hub_main
from orchestrator.standby import StandbyPool
from planner.plan_file import load_plan, plan_from_bytes, plan_to_bytes
from swarical.mcap_log import read_messages

REPO = Path(__file__).resolve().parents[2]
HUB = [sys.executable, "-m", "orchestrator.cli"]
FAILED = (13, 39, 100)
AT_S = 4.0


def _hub(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([*HUB, *args], cwd=REPO, capture_output=True, text=True, timeout=120)


@pytest.fixture(scope="module")
def plans(tmp_path_factory) -> dict[int, Path]:
    folder = tmp_path_factory.mktemp("plans")
    out = {}
    for k in (0, 2):
        out[k] = folder / f"grid121_sb{k}.npz"
        made = _hub("plan", "builtin:grid", "--size", "0.7", "--standbys", str(k), "-o", str(out[k]))
        assert made.returncode == 0, made.stderr
    return out


def _simulate(plan: Path, out: Path, *extra: str) -> dict:
    done = _hub("simulate", str(plan), "-o", str(out), "--duration", "10", "--quiet", *extra)
    assert done.returncode == 0, done.stderr
    return json.loads(_hub("metrics", str(out), "--json").stdout)


def test_standbys_are_dark_leaves_appended_to_the_plain_plan(plans):
    plain, spare = load_plan(plans[0]), load_plan(plans[2])
    n = plain.fls_count
    assert spare.fls_count == n + 2 * plain.swarm_count and not plain.standby.any()
    assert np.flatnonzero(spare.standby).tolist() == list(range(n, spare.fls_count))
    for name in ("positions", "dark", "swarm", "parent", "anchor", "camera"):
        assert np.array_equal(getattr(spare, name)[:n], getattr(plain, name)), name
    assert spare.dark[n:].all() and not np.isin(np.arange(n, spare.fls_count), spare.parent).any()
    assert np.bincount(spare.swarm[n:]).tolist() == [2] * plain.swarm_count
    link = np.linalg.norm(spare.positions[n:] - spare.positions[spare.parent[n:]], axis=1)
    assert ((link >= spare.sensor.tmin_m) & (link <= spare.sensor.tmax_m)).all(), link
    versions = [json.loads(zipfile.ZipFile(plans[k]).read("meta.json"))["version"] for k in (0, 2)]
    assert versions == [1, 2]  # a plan without standbys keeps the old format, byte for byte
    assert np.array_equal(plan_from_bytes(plan_to_bytes(spare), "again").standby, spare.standby)


def test_standbys_take_the_failed_roles_and_close_the_holes(plans, tmp_path):
    fail = ["--fail-ids", f"{','.join(map(str, FAILED))}@{AT_S:g}"]
    clean = _simulate(plans[2], tmp_path / "clean.mcap")
    kept = _simulate(plans[2], tmp_path / "kept.mcap", *fail)
    holes = _simulate(plans[0], tmp_path / "holes.mcap", *fail)
    bound = max(2 * clean["final"]["hd_mm"], clean["final"]["hd_mm"] + 1.0)
    assert kept["failed"] == holes["failed"] == len(FAILED) and clean["failed"] == 0
    assert kept["replaced"] == len(FAILED) and holes["replaced"] == 0
    assert kept["final"]["hd_mm"] <= bound, (kept["final"], clean["final"])
    assert holes["final"]["hd_mm"] > 10.0, holes["final"]
    plan = load_plan(plans[2])
    takeovers = [decode(m.payload) for m in read_messages(tmp_path / "kept.mcap") if "/takeover/" in m.key]
    assert sorted(t.failed for t in takeovers) == list(FAILED)
    for t in takeovers:
        reserves = np.flatnonzero(plan.standby & (plan.swarm == plan.swarm[t.failed]))
        nearest = reserves[np.argmin(np.linalg.norm(plan.positions[reserves] - plan.positions[t.failed], axis=1))]
        assert isinstance(t, Takeover) and t.standby == nearest and t.sid == plan.swarm[t.failed]


def test_a_failed_reserve_is_announced_so_its_swarm_does_not_wait_for_it(plans, tmp_path):
    """A reserve of swarm 1 fails at 1 s, while its swarm still localizes. It held nothing, so nobody takes its place;
    the hub's vacancy notice (a `Takeover` without a standby) tells its swarm not to wait for it. Before the notice
    the primary, which never heard the reserve again after its next FOLLOW, placed its swarm against its anchor never
    again (no FOLLOW of it after 3 s, final HD 2.08 mm against 0.11 mm failure-free)."""
    plan = load_plan(plans[2])
    members = plan.members(1)
    reserve = int(next(f for f in members if plan.standby[f]))
    primary = int(next(f for f in members if plan.parent[f] < 0))
    lost = _simulate(plans[2], tmp_path / "lost.mcap", "--fail-ids", f"{reserve}@1")
    logged = [(m.log_ns / 1e9, decode(m.payload)) for m in read_messages(tmp_path / "lost.mcap")
              if "/takeover/" in m.key or "/follow" in m.key]
    notices = [t for _, t in logged if isinstance(t, Takeover)]
    assert [(t.failed, t.standby, t.sid) for t in notices] == [(reserve, -1, 1)]
    assert lost["failed"] == 1 and lost["replaced"] == 0
    assert any(t > 3.0 and f.src == primary for t, f in logged if not isinstance(f, Takeover))
    assert lost["final"]["hd_mm"] <= 0.5, lost["final"]


def test_a_takeover_swaps_two_ids_and_leaves_the_tree_shape_alone(plans):
    plan = load_plan(plans[2])
    pool = StandbyPool(plan)
    seq = iter(range(1, 100))
    (primary,) = pool.fail([39], lambda: next(seq))  # swarm 1's primary, anchored on 13
    s = primary.standby
    assert primary.anchor == 13 and primary.anchor_target == tuple(plan.positions[13])
    mine = reassigned(assignment_for(plan, s), primary)
    old = assignment_for(plan, 39)
    assert (mine.parent, mine.target, mine.anchor, mine.children) == (-1, old.target, 13, old.children)
    assert mine.members == tuple(s if m == 39 else 39 if m == s else m for m in old.members)
    assert mine.member_targets == old.member_targets  # the same slots, the same targets
    assert 39 not in reassigned(assignment_for(plan, 13), primary).anchored
    assert reassigned(assignment_for(plan, 39), primary) is None  # the failed FLS's own
    assert reassigned(assignment_for(plan, 0), primary) is None  # names neither
    others = {int(p) for p in np.flatnonzero(plan.anchor == 13) if p != 39}  # primaries anchored on 13 too
    assert others  # (the grid's swarm-tree is a star: 13 anchors swarm 2 as well)
    (anchor,) = pool.fail([13], lambda: next(seq))  # the anchor of swarm 1 (now held by s) and of swarm 2
    assert set(anchor.anchored) == {s} | others
    rest = [f for f in plan.members(0) if not plan.standby[f] and f != 13][:3]
    own, crossing, _ = pool.fail(rest, lambda: next(seq))  # swarm 0 had 2 reserves: the third comes from swarm 1 or 2
    assert not own.members and crossing.members and crossing.sid == 0 and plan.swarm[crossing.standby] != 0
    assert not pool.vacant


def test_bad_standby_count_is_a_one_line_user_error(tmp_path, capsys):
    code = hub_main(["plan", "builtin:grid", "--standbys", "-1", "-o", str(tmp_path / "x.npz")])
    err = capsys.readouterr().err
    assert code == 2 and "--standbys" in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "x.npz").exists()


def test_the_routers_access_list_lets_a_reserve_speak_for_the_roles_it_may_take(plans):
    from orchestrator.security.acl import host_publish_keys

    plan, prefix = load_plan(plans[2]), "swarical/s"
    reserve = int(np.flatnonzero(plan.standby & (plan.swarm == 1))[0])
    allowed = set(host_publish_keys(plan, prefix, [reserve]))
    assert f"{prefix}/swarm/1/follow" in allowed  # it may become swarm 1's primary
    assert f"{prefix}/fls/{plan.anchor[plan.primaries[1]]}/notify" in allowed  # ... and ask its anchor
    assert {f"{prefix}/swarm/{s}/pose/{reserve}" for s in range(3)} <= allowed  # it may cross over to swarm 0 or 2
    assert not any(k.startswith(f"{prefix}/swarm/0/pose/") and not k.endswith(f"/{reserve}") for k in allowed)
    anchor_host = set(host_publish_keys(plan, prefix, [13]))  # 13 anchors swarms 1 and 2: it notifies any reserve
    assert {f"{prefix}/fls/{r}/notify" for r in np.flatnonzero(plan.standby)} <= anchor_host
    assert not any(k.startswith(f"{prefix}/swarm/1/pose/") for k in anchor_host)  # a role speaks for itself only


def test_an_fls_back_after_a_takeover_stands_down_to_a_reserve_and_its_process_is_deployed(plans):
    """Gap 1 of REPRODUCTION.md section 6: FLS 39 (swarm 1's primary) fails, reserve s takes its role, 39 comes back
    (a restarted agent process, or a repaired link). The hub tells it (a `Role`) to hold s's old slot, a reserve's, and
    deploys; its core flies there from the role's target; it is the next failed role's standby; a late joiner of an
    untouched swarm is deployed with no `Role`."""
    from orchestrator.serve import deploy_joiners
    from orchestrator.standby_roles import role_of

    plan = load_plan(plans[2])
    pool = StandbyPool(plan)
    seq = iter(range(1, 1000))
    (t,) = pool.fail([39], lambda: next(seq))
    s = t.standby
    sent, told, said = [], [], []
    everyone = frozenset(range(plan.fls_count))
    after = deploy_joiners(everyone, everyone - {39}, pool, sent.append, told.append, lambda: next(seq), said.append)
    assert after == everyone and sent == ["deploy"] and said == [
        f"stood down: 1 FLS(s) back after standbys took their roles hold these slots now: 39->{s}"]
    mine = next(r for r in told if r.fid == 39)
    assert (mine.target, mine.children, mine.anchor, mine.anchored, mine.vacant) == (
        plan_target(plan, s), (), -1, (), ())
    assert mine.parent == plan.parent[s] and mine.members[list(plan.members(1)).index(s)] == 39
    assert {r.fid for r in told} == {int(f) for f in plan.members(1)}  # its mates: its slot counts again
    assert all(r.vacant == () for r in told) and 39 in pool.reserves
    core = FlsCore(assignment_for(plan, 39), CoreConfig())  # the repaired link: still flying the primary's role
    core.handle(Started(0.0))
    core.handle(MoveFinished(5.0))
    moves = [a for a in core.handle(MessageReceived(6.0, mine)) if isinstance(a, Move)]
    assert len(moves) == 1 and np.allclose(moves[0].vector, plan.positions[s] - plan.positions[39])
    assert not core.is_primary and core.role() == replace(mine, seq=0)
    rest = [int(f) for f in np.flatnonzero(plan.standby & (plan.swarm == 1)) if f != s]
    member = min((int(f) for f in plan.members(1) if not plan.standby[f] and f not in (39, s)),
                 key=lambda f: np.linalg.norm(plan.positions[f] - plan.positions[s]))
    # swarm 1's other reserve fails: it held nothing, so its swarm only hears it need not wait for it
    assert [(t.failed, t.standby, t.sid) for t in pool.fail(rest, lambda: next(seq))] == [(rest[0], -1, 1)]
    assert rest[0] in role_of(pool, 39).vacant
    (again,) = pool.fail([member], lambda: next(seq))
    assert again.standby == 39 and role_of(pool, 39).target == plan_target(plan, member)
    late = int(plan.members(0)[3])
    sent.clear(), told.clear()
    deploy_joiners(everyone, everyone - {late}, pool, sent.append, told.append, lambda: next(seq), said.append)
    assert sent == ["deploy"] and told == []


def test_in_the_simulator_an_fls_back_after_a_takeover_flies_to_a_reserve_spot_and_the_shape_stays_whole(plans,
                                                                                                      tmp_path):
    """`hub simulate --fail-ids 39@4 --back-ids 39@6`: 39 comes back as in a restarted agent process, from the
    dispatcher, told by the hub's `Role` to hold the slot of the reserve that took its role."""
    back = _simulate(plans[2], tmp_path / "back.mcap", "--duration", "14", "--fail-ids", "39@4", "--back-ids", "39@6")
    print(f"final HD {back['final']['hd_mm']:.3f} mm")  # (0.111 mm failure-free)
    # 1 mm: below the bound, max(2 x failure-free, failure-free + 1 mm), whatever the failure-free run gives
    assert back["failed"] == 0 and back["replaced"] == 1 and back["final"]["hd_mm"] <= 1.0, back["final"]
    plan = load_plan(plans[2])
    logged = [decode(m.payload) for m in read_messages(tmp_path / "back.mcap")
              if "/takeover/" in m.key or "/role/" in m.key or m.key.endswith("/world/39")]
    (t,) = [m for m in logged if isinstance(m, Takeover)]
    roles = [m for m in logged if isinstance(m, Role)]
    assert roles[0].fid == 39 and roles[0].target == plan_target(plan, t.standby)
    assert {r.fid for r in roles} == {int(f) for f in plan.members(1)}
    assert np.linalg.norm(np.array(logged[-1].position) - plan.positions[t.standby]) < 0.01


def test_a_reserve_of_another_swarm_crosses_over_when_the_swarm_has_none_left(plans):
    plan = load_plan(plans[2])
    pool = StandbyPool(plan)
    seq = iter(range(1, 100))
    first, second, third = pool.fail([2, 5, 8], lambda: next(seq))  # plain members of swarm 0, which has 2 reserves
    assert {first.standby, second.standby} == {121, 122} and not first.members and not second.members
    s, old_sid = third.standby, int(plan.swarm[third.standby])
    assert old_sid != 0 and plan.standby[s] and third.sid == 0
    held = [assignment_for(plan, m) for m in plan.members(0)]
    for t in (first, second):  # the cores of swarm 0 as they stand after the first two (same-swarm swaps)
        held = [reassigned(a, t) or a for a in held if a.fid != t.failed]
    member = next(a for a in held if a.fid == 1)
    assert third.members == tuple(s if m == 8 else m for m in member.members)  # the hub's tree is the cores' tree
    assert reassigned(member, third).members == third.members
    mine = reassigned(assignment_for(plan, s), third)
    k = third.members.index(s)
    assert (mine.sid, mine.target, mine.parent) == (0, plan_target(plan, 8), third.member_parents[k])
    assert s in pool.receivers(third) and all(int(f) in pool.receivers(third) for f in plan.members(old_sid))
    left_behind = FlsCore(assignment_for(plan, int(plan.members(old_sid)[1])), CoreConfig())
    assert left_behind._on_takeover(0.0, third) == [] and left_behind.tree.index[s] in left_behind.vacated
    crossing = FlsCore(assignment_for(plan, s), CoreConfig())
    crossing._on_takeover(0.0, third)
    assert crossing.sid == 0 and crossing.tree.members == third.members and crossing.view.size == len(third.members)


def plan_target(plan, fid: int) -> tuple[float, float, float]:
    return tuple(float(x) for x in plan.positions[fid])


def test_crossing_reserves_close_the_holes_of_a_swarm_that_lost_more_than_its_reserves(plans, tmp_path):
    failed = (2, 5, 8, 30)  # four plain members of swarm 0, which has 2 reserves
    clean = _simulate(plans[2], tmp_path / "clean.mcap")
    kept = _simulate(plans[2], tmp_path / "kept.mcap", "--fail-ids", f"{','.join(map(str, failed))}@{AT_S:g}")
    bound = max(2 * clean["final"]["hd_mm"], clean["final"]["hd_mm"] + 1.0)
    print(f"final HD {kept['final']['hd_mm']:.3f} mm, failure-free {clean['final']['hd_mm']:.3f} mm")
    assert kept["failed"] == len(failed) and kept["replaced"] == len(failed)
    assert kept["final"]["hd_mm"] <= bound, (kept["final"], clean["final"])
    takeovers = [decode(m.payload) for m in read_messages(tmp_path / "kept.mcap") if "/takeover/" in m.key]
    assert sum(bool(t.members) for t in takeovers) == 2


@pytest.fixture(scope="module")
def chess408_sb2(tmp_path_factory) -> Path:
    """The chess_408 reference plan with 2 standbys per swarm (9 swarms, 18 reserves, 11 dark relays)."""
    out = tmp_path_factory.mktemp("chess") / "c2.npz"
    chess = REPO / ".." / "shared" / "data" / "reference-plans" / "chess_408_50_spanning_2.txt"
    made = _hub("plan", str(chess), "--group", "50", "--dark", "reference", "--cameras", "reference", "--range",
                "0.0612", "0.0782", "--standbys", "2", "-o", str(out))
    assert made.returncode == 0, made.stderr
    return out


def test_with_no_reserve_left_anywhere_a_dark_relay_stands_in_for_a_lit_role(chess408_sb2):
    plan = load_plan(chess408_sb2)
    pool = StandbyPool(plan)
    seq = iter(range(1, 1000))
    lit = [int(f) for f in np.flatnonzero(~plan.dark)]
    reserves = int(plan.standby.sum())
    takeovers = pool.fail(lit[: reserves + 2], lambda: next(seq))  # two more lit roles fail than there are reserves
    by_relay = [t for t in takeovers if not plan.standby[t.standby]]
    assert len(takeovers) == reserves + 2 and len(by_relay) == 2
    for t in by_relay:
        assert plan.dark[t.standby] and plan.parent[t.standby] >= 0 and not len(plan.anchored(t.standby))
        assert t.standby in pool.vacant  # the relay's own detour spot is left empty
    assert set(pool.vacant) == {t.standby for t in by_relay}


@pytest.mark.parametrize("seed", range(5))
def test_after_every_takeover_every_core_holds_a_tree_and_the_hub_knows_it(chess408_sb2, seed):
    """`hub simulate --fail 0.05@20` draws (seeds 0-4: more failed roles than reserves, so reserves cross over and
    relays, which have children, stand in): every surviving FLS's adopted tree is a tree, and a crossing standby's
    tree is its new swarm-mates' tree."""
    from agent.tree_poses import SwarmTree
    from orchestrator.fault_injection import fraction_failure
    from orchestrator.standby_roles import learn, role_of

    plan = load_plan(chess408_sb2)
    pool = StandbyPool(plan)
    seq = iter(range(1, 1000))
    _, failed = fraction_failure("0.05@20", plan.fls_count, seed)
    held = {f: assignment_for(plan, f) for f in range(plan.fls_count)}
    for t in pool.fail(failed, lambda: next(seq)):
        held = {f: reassigned(a, t) or a for f, a in held.items()}
        if t.members:
            mate = next(a for f, a in held.items() if a.sid == t.sid and f != t.standby and f not in failed)
            assert (mate.members, mate.member_parents) == (t.members, t.member_parents)
    alive = [f for f in held if f not in failed]
    for f in alive:
        a = held[f]
        SwarmTree(a.members, a.member_parents, np.array(a.member_targets))  # raises on a cycle
        assert role_of(pool, f).assignment() == a, f  # the hub's record of it is the core's assignment
    # Gap 2: a restarted hub learns the same from the agents' answers, and hands the next failures over alike
    learned = StandbyPool(plan)
    records = [role_of(pool, f) for f in alive]
    elsewhere = replace(records[0], member_targets=tuple((0.0, 0.0, 0.0) for _ in records[0].members))
    assert learn(learned, [*records, elsewhere], alive) == 1  # (a record of another plan's swarm is dropped)
    assert all(role_of(learned, f) == role_of(pool, f) for f in alive)
    assert learned.reserves == pool.reserves
    survivors = [f for f in alive if plan.standby[f] or not plan.dark[f]][:6]
    seq_a, seq_b = iter(range(1000, 2000)), iter(range(1000, 2000))
    assert learned.fail(survivors, lambda: next(seq_b)) == pool.fail(survivors, lambda: next(seq_a))
