"""The safety envelope (agent/envelope.py): what it drops, what it passes, and that honest shows stay inside it."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from agent.config import CAMERA_RANGE_M, CoreConfig, WorldConfig
from agent.envelope import OUTSIDE, TOO_LONG, TREE_TOO_LONG, Envelope, envelope_for
from agent.protocol import HUB_ID, Assignment, Follow, Notify, Pose, Status, decode
from orchestrator.assignments import assignment_for
from orchestrator.simulate import SimConfig, Simulation
from planner.pipeline import PlanRequest, plan_from_input
from swarical.mcap_log import McapLog, read_messages

TARGETS = ((0.0, 0.0, 1.0), (0.1, 0.0, 1.0), (0.0, 0.1, 1.2))


def _assignment(fid: int, dispatcher=(0.0, 0.0, 0.0)) -> Assignment:
    return Assignment(src=HUB_ID, seq=0, fid=fid, sid=0, target=TARGETS[fid], dark=False, parent=-1 if fid == 0 else 0,
                      children=(1, 2) if fid == 0 else (), anchor=-1, anchor_target=None, anchored=(), camera="top",
                      members=(0, 1, 2), member_targets=TARGETS, member_parents=(-1, 0, 0),
                      dispatcher=dispatcher, dispatch_index=fid)


def _follow(vector) -> Follow:
    return Follow(src=0, seq=1, sid=0, vector=vector, stop=False, epoch=1)


def test_the_bound_is_twice_the_sensors_range_and_the_box_holds_targets_and_dispatchers_plus_the_bound():
    env = envelope_for([_assignment(1)], range_m=0.29, config=CoreConfig(search_step_m=0.0))
    assert env.max_vector_m == pytest.approx(0.58)  # the planned links (0.1 m, 0.22 m) are shorter than the range
    assert env.low == pytest.approx((-0.58, -0.58, -0.58))  # the dispatcher at the origin
    assert env.high == pytest.approx((0.68, 0.68, 1.78))


def test_a_short_sight_is_widened_by_the_longest_planned_link():
    """With 8 cm of sight (reference mode) a follow is a measured vector (up to 8 cm) less the planned one (up to the
    longest link, here 0.2236 m from FLS 0 to FLS 2): the bound covers their sum."""
    env = envelope_for([_assignment(f) for f in range(3)], range_m=0.08, config=CoreConfig(search_step_m=0.0))
    assert env.max_vector_m == pytest.approx(0.08 + float(np.hypot(0.1, 0.2)))


def test_a_long_deployment_widens_the_bound_to_the_height_searchs_zigzag():
    far = Assignment(**{**_assignment(0).__dict__, "target": (0.0, 0.0, 10.0)})
    c = CoreConfig()
    env = envelope_for([far], range_m=0.29, config=c)
    assert env.max_vector_m == pytest.approx(2 * c.search_reach * 10.0 + c.search_step_m)


def test_follows_and_poses_with_long_vectors_are_dropped_short_ones_pass():
    env = envelope_for([_assignment(1)], range_m=0.29)
    assert env.judge(_follow((0.0, 0.0, 10.0))) == TOO_LONG
    assert env.judge(_follow((0.3, 0.3, 0.0))) is None
    pose = Pose(src=2, seq=1, sid=0, parent=0, rel=(0.05, 0.0, 0.0), epoch=0)
    assert env.judge(pose) is None
    assert env.judge(Pose(**{**pose.__dict__, "rel": (10.0, 0.0, 0.0)})) == TOO_LONG
    # an announced move or a derived edge is a sum along the FLS-tree: up to the box's diagonal, not the range
    assert env.max_tree_m == pytest.approx(float(np.linalg.norm(np.subtract(env.high, env.low))))
    assert env.judge(Pose(**{**pose.__dict__, "motion": (0.0, -0.9, 0.0)})) is None
    assert env.judge(Pose(**{**pose.__dict__, "motion": (0.0, -10.0, 0.0)})) == TREE_TOO_LONG
    assert env.judge(Pose(**{**pose.__dict__, "own_moves": (0.0, 0.9, -0.1)})) is None  # rule "recentre"'s sums
    assert env.judge(Pose(**{**pose.__dict__, "own_moves": (0.0, 10.0, 0.0)})) == TREE_TOO_LONG
    assert env.judge(Pose(**{**pose.__dict__, "rel": (0.0, 0.9, 0.0), "derived": True})) is None
    assert env.judge(Pose(**{**pose.__dict__, "rel": (0.0, 0.9, 0.0)})) == TOO_LONG  # measured: within the range
    assert env.judge(Pose(**{**pose.__dict__, "rel": (0.0, 10.0, 0.0), "derived": True})) == TREE_TOO_LONG
    assert env.judge(Pose(**{**pose.__dict__, "sighted_fids": (1, 0),
                             "sighted_vectors": ((0.1, 0.0, 0.0), (0.0, 0.0, 0.6))})) == TOO_LONG


def test_a_follow_that_would_take_a_member_out_of_the_box_is_dropped():
    env = Envelope(max_vector_m=0.5, low=(-1.0, -1.0, 0.0), high=(1.0, 1.0, 2.0))
    inside, near_top = np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, 1.8])
    assert env.judge(_follow((0.0, 0.0, 0.4)), [inside]) is None
    assert env.judge(_follow((0.0, 0.0, 0.4)), [inside, near_top]) == OUTSIDE
    assert env.judge_destination(near_top, (0.0, 0.0, 0.2)) is None
    assert env.judge_destination(near_top, (0.0, 0.0, 0.21)) == OUTSIDE


def test_messages_without_vectors_always_pass():
    env = envelope_for([], range_m=0.29)
    assert env.judge(Notify(src=0, seq=1, dest=1, scope="inter")) is None
    assert env.judge(Status(src=0, seq=1, state="localizing", correction_m=9.0, moves=1, distance_m=99.0)) is None
    assert env.judge(_follow((0.0, 0.0, 10.0)), [np.zeros(3)]) == TOO_LONG  # hosting nothing, vectors still count


def test_an_honest_simulated_show_sends_nothing_its_envelope_drops(tmp_path):
    """The simulator runs the very core the agents run: over 15 s of a 3-swarm show with the distance-dependent
    sensor model, every follow and pose stays inside the envelope, and every FLS's target and dispatcher inside the
    box (so the envelope costs an honest show nothing)."""
    plan = plan_from_input(PlanRequest(input="builtin:grid", size_m=0.7, seed=0)).plan
    assignments = [assignment_for(plan, fid) for fid in range(plan.fls_count)]
    env = envelope_for(assignments, CAMERA_RANGE_M)
    for a in assignments:
        assert env.judge_destination(np.array(a.target), (0.0, 0.0, 0.0)) is None
        assert env.judge_destination(np.array(a.dispatcher), (0.0, 0.0, 0.0)) is None
    run = tmp_path / "sim.mcap"
    with McapLog(run) as log:
        Simulation(plan, CoreConfig.for_sensor("model"), WorldConfig(sensor="model"),
                   SimConfig(duration_s=15.0, seed=0), log).run()
    judged = Counter()
    for record in read_messages(run):
        if "/alive/" in record.key:
            continue
        message = decode(record.payload)
        if isinstance(message, Follow | Pose):
            judged[message.KIND] += 1
            assert env.judge(message) is None, message
    assert judged["follow"] > 0 and judged["pose"] > 100, judged
