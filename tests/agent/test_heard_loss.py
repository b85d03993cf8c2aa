"""Rule "heard loss": poses missed from swarm-mates (gaps in their pose counts) turn on retries and half corrections;
a lossless stream, copies and stale poses turn on nothing; a count that goes back is a swarm-mate that started again."""

import numpy as np
from tiny_plans import two_swarm_plan

from agent.config import CoreConfig
from agent.core import FlsCore
from agent.events import MeasuredBatch, MessageReceived, Move, MoveFinished, Started, StartTimer, TimerFired
from agent.protocol import Pose
from agent.rules.heard_loss import MAX_GAP, HeardLoss, LossRows, count_heard
from orchestrator.assignments import assignment_for


def _saw(rows: LossRows, which: np.ndarray, k: int, nth: int, resent: int = 0) -> list[int]:
    """Member k's pose number `nth` reached rows `which`, `count_heard` for each as the pose delivery calls it: the
    rows to which k started again."""
    return [r for r in which.tolist() if count_heard(rows.last, rows.heard, rows.missed, r, k, nth, resent)]


def test_gaps_count_as_missed_and_copies_and_first_poses_do_not():
    rows = LossRows(2, 3)
    both = np.array([0, 1])
    _saw(rows, both, 1, 5)  # the first pose heard from member 1: nothing known to be missed before it
    _saw(rows, both, 1, 5)  # a copy (rule "retries")
    _saw(rows, np.array([0]), 1, 8)  # row 0 missed 6 and 7
    _saw(rows, both, 1, 9)  # row 1 missed 6, 7 and 8
    _saw(rows, both, 2, 0)  # not counted by its sender
    assert rows.heard.tolist() == [3.0, 2.0]
    assert rows.missed.tolist() == [2.0, 3.0]
    _saw(rows, both, 1, 10**9)  # a wild count says at most MAX_GAP
    assert rows.missed.tolist() == [2.0 + MAX_GAP, 3.0 + MAX_GAP]
    rows.forget(0, 1)  # slot 1 holds another FLS: its count starts again
    _saw(rows, np.array([0]), 1, 3)
    assert rows.missed[0] == 2.0 + MAX_GAP


def test_the_judgement_waits_for_enough_poses_holds_with_hysteresis_and_forgets_old_loss():
    rows, judge = LossRows(1, 2), HeardLoss(0.05)
    rows.heard[0], rows.missed[0] = 10.0, 5.0
    assert not judge.judge(rows, 0)  # 15 expected: too few to tell
    rows.heard[0], rows.missed[0] = 90.0, 6.0  # 6.3 % missed
    assert judge.judge(rows, 0)
    rows.heard[0], rows.missed[0] = 96.0, 4.0  # 4 %: inside the hysteresis, still lossy
    assert judge.judge(rows, 0)
    rows.heard[0], rows.missed[0] = 196.0, 4.0  # 2 %: no longer; the counts are halved past the window
    assert not judge.judge(rows, 0)
    assert (rows.heard[0], rows.missed[0]) == (98.0, 2.0)
    rows.heard[0], rows.missed[0] = 50.0, 50.0
    assert not HeardLoss(0.0).judge(rows, 0)  # off


def _after_poses(nths: range) -> tuple[FlsCore, list]:
    """FLS 2 of a 4-FLS swarm hears its parent's poses numbered `nths`, then takes one frame."""
    core = FlsCore(assignment_for(two_swarm_plan(4), 2), CoreConfig())
    core.handle(Started(0.0))
    core.handle(MoveFinished(1.0))
    for seq, nth in enumerate(nths, start=1):
        core.handle(MessageReceived(1.0 + 0.01 * seq, Pose(1, seq, 0, 0, (-0.07, 0.0, 0.0), 0, 0.0, nth=nth)))
    core.handle(MessageReceived(1.5, Pose(0, 1, 0, -1, None, 0, 0.0, nth=1)))
    frame = core.handle(TimerFired(1.6, "debounce"))[-1]
    vectors = np.full((len(frame.targets), 3), np.nan)
    vectors[0] = (-0.08, 0.0, 0.0)
    return core, core.handle(MeasuredBatch(1.6, frame.targets, vectors))


def test_a_core_that_misses_half_its_mates_poses_sends_copies_and_flies_half_its_correction():
    _, lossless = _after_poses(range(1, 31))
    core, lossy = _after_poses(range(1, 61, 2))
    assert StartTimer("retry_pose", 0.05) not in lossless
    assert StartTimer("retry_pose", 0.05) in lossy
    assert core.pose_retry.retries == core.follow_retry.retries == CoreConfig().lossy_retries
    full = next(a.vector for a in lossless if isinstance(a, Move))
    half = next(a.vector for a in lossy if isinstance(a, Move))
    np.testing.assert_allclose(half, 0.5 * full)


def test_a_count_that_goes_back_is_a_sender_that_started_again():
    rows = LossRows(2, 2)
    both = np.array([0, 1])
    _saw(rows, both, 1, 40)
    _saw(rows, np.array([0]), 1, 41)
    assert _saw(rows, both, 1, 41) == []  # a copy for row 0, the next pose for row 1: nobody started again
    assert _saw(rows, both, 1, 1) == [0, 1]  # a new core: its counts begin again, nothing counted missed
    assert rows.last[:, 1].tolist() == [1, 1] and rows.missed.tolist() == [0.0, 0.0]


def test_copies_lost_before_the_first_that_arrives_count_as_missed():
    """With rule "retries" on, a pose's first copy to arrive says how many went out before it: the counts measure
    the link's loss, not the little left of it once copies cover it."""
    rows = LossRows(1, 2)
    one = np.array([0])
    _saw(rows, one, 1, 1)
    _saw(rows, one, 1, 2, resent=2)  # the original and the first copy of pose 2 were lost
    _saw(rows, one, 1, 2, resent=3)  # a later copy of pose 2: heard already
    assert (rows.heard[0], rows.missed[0]) == (2.0, 2.0)


def test_a_pose_overtaken_by_a_later_one_is_no_restart():
    rows = LossRows(1, 2)
    one = np.array([0])
    _saw(rows, one, 1, 10)
    assert _saw(rows, one, 1, 9) == []  # late: counts nothing, and its stale content is not taken for a new life
    assert (rows.last[0, 1], rows.heard[0]) == (10, 1.0)
