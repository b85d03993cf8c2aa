"""Rule "landmarks": a primary that sees neither its anchor nor a swarm-mate that does localizes against the nearest
FLS it sees of the swarms above its own (placed before its anchor notified it). Chains along X, 7 cm apart, 4 FLSs a
swarm: swarm s's primary 4s hangs off FLS 4s - 1 of swarm s - 1."""

from dataclasses import replace

import numpy as np
from tiny_plans import chain_plan, primary_with_anchor_unseen, published

from agent.config import CoreConfig
from agent.events import MeasureBatch, MeasuredBatch
from agent.protocol import HUB_ID, Follow, Pose, Takeover
from agent.standby_takeover import reassigned
from orchestrator.assignments import assignment_for
from orchestrator.landmarks import plan_landmarks


def test_a_primarys_landmarks_are_the_fls_of_the_swarms_above_it_within_reach_nearest_first_its_anchor_left_out():
    plan = chain_plan(4)
    marks = plan_landmarks(plan, 0.29)
    assert marks[0].size == 0  # the root swarm has no anchor
    # Swarm 2's primary (FLS 8, x = 0.56): swarm 1's FLSs 6, 5, 4 at 14, 21, 28 cm (7, its anchor, left out); swarm 0's
    # FLS 3 is 35 cm off; swarm 3, below it in the swarm-tree, is never a landmark.
    assert marks[2].tolist() == [6, 5, 4]
    assert marks[3].tolist() == [10, 9, 8]
    assert plan_landmarks(plan, 0.64)[3].tolist() == [10, 9, 8, 7, 6, 5, 4, 3]  # up to swarm 0's FLS 3, 63 cm off
    assert plan_landmarks(plan, 0.64, count=2)[3].tolist() == [10, 9]
    standby = np.zeros(plan.fls_count, dtype=bool)
    standby[9] = True  # a reserve: a takeover would move it
    assert plan_landmarks(replace(plan, standby=standby), 0.29)[3].tolist() == [10, 8]


def test_only_a_primary_is_assigned_landmarks_with_their_targets():
    plan = chain_plan(3)
    primary, member = assignment_for(plan, 8), assignment_for(plan, 9)
    assert primary.landmarks == (6, 5, 4) and member.landmarks == ()
    assert primary.landmark_targets == tuple(tuple(plan.positions[f]) for f in (6, 5, 4))


def test_a_primary_blind_to_its_anchor_localizes_its_swarm_against_the_nearest_landmark_it_sees():
    primary, out = primary_with_anchor_unseen(CoreConfig())
    (frame,) = [a.targets for a in out if isinstance(a, MeasureBatch)]
    assert frame == (2, 1, 0) and not published(out, Follow)
    # FLS 2 (planned 14 cm behind) is seen 25 cm behind, FLS 1 (21 cm) 22 cm, FLS 0 not at all: the shorter sight
    # line, to FLS 1, says my swarm is 1 cm too far out.
    seen = np.array([(-0.25, 0.0, 0.0), (-0.22, 0.0, 0.0), (np.nan,) * 3])
    (follow,) = published(primary.handle(MeasuredBatch(1.2, frame, seen)), Follow)
    assert np.allclose(follow.vector, (-0.01, 0.0, 0.0)) and primary.inter_settled and primary.looking_for == -1


def test_a_primary_that_sees_no_landmark_either_asks_its_swarm_to_look_for_its_anchor():
    primary, out = primary_with_anchor_unseen(CoreConfig())
    (frame,) = [a.targets for a in out if isinstance(a, MeasureBatch)]
    out = primary.handle(MeasuredBatch(1.2, frame, np.full((3, 3), np.nan)))
    assert published(out, Pose)[-1].looking_for == 3 and not published(out, Follow)
    assert not [a for a in out if isinstance(a, MeasureBatch)]  # one look around per attempt


def test_without_the_rule_a_primary_blind_to_its_anchor_looks_at_no_landmark():
    _, out = primary_with_anchor_unseen(CoreConfig(landmarks=False))
    assert not [a for a in out if isinstance(a, MeasureBatch)]
    assert published(out, Pose)[-1].looking_for == 3


def test_a_standby_that_takes_a_primarys_role_takes_its_landmarks_and_the_others_keep_theirs():
    plan = chain_plan(3)
    role = assignment_for(plan, 8)
    takeover = Takeover(HUB_ID, 1, 8, 11, 2, anchor=role.anchor, anchor_target=role.anchor_target, anchored=(),
                        camera=role.camera, landmarks=role.landmarks, landmark_targets=role.landmark_targets)
    standby = reassigned(assignment_for(plan, 11), takeover)
    assert standby.landmarks == (6, 5, 4) and standby.landmark_targets == role.landmark_targets
    assert reassigned(assignment_for(plan, 4), takeover) is None  # a primary above: its landmarks are as planned
