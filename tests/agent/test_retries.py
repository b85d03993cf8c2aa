"""Rule "retries": the last pose and FOLLOW go out again with back-off, and copies never act twice."""

from dataclasses import replace

import numpy as np
from tiny_plans import two_swarm_plan

from agent.config import CoreConfig
from agent.core import FlsCore
from agent.events import MeasuredBatch, MessageReceived, Move, MoveFinished, Publish, Started, StartTimer, TimerFired
from agent.protocol import Follow, Pose
from agent.rules.retries import Retry
from orchestrator.assignments import assignment_for


def _landed(fid: int, config: CoreConfig) -> FlsCore:
    core = FlsCore(assignment_for(two_swarm_plan(4), fid), config)
    core.handle(Started(0.0))
    core.handle(MoveFinished(1.0))
    return core


def test_retry_sends_the_same_message_again_with_doubling_back_off_then_stops():
    retry = Retry("r", 2, 0.05)
    pose = Pose(1, 7, 0, 0, None, 0)
    assert retry.arm(pose) == [StartTimer("r", 0.05)]
    # the pose unchanged but for its count of copies (so a receiver does not take the back-off for latency)
    assert retry.fire() == [Publish(replace(pose, resent=1)), StartTimer("r", 0.1)]
    assert retry.fire() == [Publish(replace(pose, resent=2))]
    assert retry.fire() == []
    assert Retry("r", 0, 0.05).arm(pose) == []  # off
    follow = Follow(0, 9, 0, (0.01, 0.0, 0.0), False, 1)
    retry.arm(follow)
    assert retry.fire() == [Publish(follow), StartTimer("r", 0.1)]  # a FOLLOW goes out as it was


def test_a_copy_of_a_pose_is_ignored_so_its_move_is_dead_reckoned_once():
    core = _landed(2, CoreConfig(retries=2))
    pose = Pose(1, 5, 0, 0, (-0.07, 0.0, 0.0), 0, 0.01, motion=(0.01, 0.0, 0.0))
    core.handle(MessageReceived(1.1, pose))
    once = core.view.rel.copy()
    assert core.handle(MessageReceived(1.15, pose)) == []
    np.testing.assert_array_equal(core.view.rel, once)


def test_a_follow_announced_by_a_pose_is_still_flown_once_when_it_comes():
    core = _landed(2, CoreConfig(retries=2))
    core.handle(MessageReceived(1.1, Pose(1, 5, 0, 0, (-0.07, 0.0, 0.0), 1)))  # epoch 1: I missed the FOLLOW
    assert core.epoch == 1
    follow = Follow(0, 9, 0, (0.01, 0.0, 0.0), False, 1)
    out = core.handle(MessageReceived(1.2, follow))  # its retry arrives
    assert [a for a in out if isinstance(a, Move)], "the missed FOLLOW was not flown"
    core.handle(MoveFinished(1.5))
    again = core.handle(MessageReceived(1.6, follow))
    assert not [a for a in again if isinstance(a, Move)], "a copy of a FOLLOW was flown twice"


def test_the_core_arms_a_retry_for_the_pose_it_sends_and_fires_it():
    core = _landed(2, CoreConfig(retries=1))
    core.handle(MessageReceived(1.1, Pose(1, 1, 0, 0, (-0.07, 0.0, 0.0), 0, 0.0)))
    core.handle(MessageReceived(1.1, Pose(0, 1, 0, -1, None, 0, 0.0)))
    frame = core.handle(TimerFired(1.2, "debounce"))[-1]
    vectors = np.full((len(frame.targets), 3), np.nan)
    vectors[0] = (-0.08, 0.0, 0.0)
    out = core.handle(MeasuredBatch(1.2, frame.targets, vectors))
    pose = next(a.message for a in out if isinstance(a, Publish) and isinstance(a.message, Pose))
    assert StartTimer("retry_pose", 0.05) in out
    assert core.handle(TimerFired(1.25, "retry_pose")) == [Publish(replace(pose, resent=1))]
    assert core.handle(TimerFired(1.3, "retry_pose")) == []


def test_a_pose_sent_with_retries_off_cancels_the_pending_copy_of_an_older_one():
    """Rule "heard loss" turns retries on and off: a copy of an older pose must never follow a newer pose."""
    retry = Retry("r", 2, 0.05)
    retry.arm(Pose(1, 7, 0, 0, None, 0, nth=4))
    retry.retries = 0
    assert retry.arm(Pose(1, 8, 0, 0, None, 0, nth=5)) == []
    assert retry.fire() == []
