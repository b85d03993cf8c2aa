"""The rules that let paper mode settle with a noisy camera whose field of view cuts FLS-tree edges (issue 3):
descendants are fallbacks too, blind members do not block, average before moving, settle within the noise, quiet
poses."""

from dataclasses import replace

import numpy as np
from tiny_plans import two_swarm_plan

from agent.config import ASTRAY_EXCUSED_S, LEASH_REACH, CoreConfig
from agent.core import UNKNOWN_CORRECTION, FlsCore
from agent.events import (
    MeasureBatch,
    MeasuredBatch,
    MessageReceived,
    Move,
    MoveFinished,
    Publish,
    Started,
    StartTimer,
    TimerFired,
)
from agent.protocol import Notify, Pose
from agent.rules import RULES
from agent.show_config import ShowConfig
from orchestrator.assignments import assignment_for


def _landed(fid: int, config: CoreConfig) -> FlsCore:
    core = FlsCore(assignment_for(two_swarm_plan(4), fid), config)
    core.handle(Started(0.0))
    core.handle(MoveFinished(1.0))
    return core


def test_a_primary_looks_for_its_own_descendants_when_none_of_them_sees_it():
    assert _landed(0, CoreConfig()).fallbacks == ()  # its subtree is its whole swarm: nobody else to look for
    assert _landed(0, CoreConfig(descendant_fallbacks=True)).fallbacks == (1, 2, 3)


def test_a_member_that_sees_nobody_does_not_block_its_primarys_inter_swarm_round():
    def round_after_reports(config: CoreConfig) -> bool:
        primary = _landed(4, config)  # swarm 1's primary, anchored to FLS 3
        primary.handle(MessageReceived(1.1, Notify(3, 1, 4, "inter")))
        for fid, correction in ((5, 1e-5), (6, UNKNOWN_CORRECTION), (7, 1e-5)):
            primary.handle(MessageReceived(1.1, Pose(fid, 1, 1, fid - 1, (-0.07, 0.0, 0.0), 0, correction)))
        out = primary.handle(TimerFired(1.2, "debounce"))
        vectors = np.array([[0.07, 0.0, 0.0] if t == 5 else [np.nan] * 3 for t in out[-1].targets])
        out = primary.handle(MeasuredBatch(1.2, out[-1].targets, vectors))
        return any(getattr(a, "targets", None) == (3,) for a in out)  # it measures its anchor

    assert round_after_reports(CoreConfig(descendant_fallbacks=True))
    # The paper's check waits for FLS 6 forever.
    assert not round_after_reports(CoreConfig(descendant_fallbacks=True, blind_members_block=True))


def _member_with_frames(config: CoreConfig):
    """FLS 2 of swarm 0, its swarm-mates heard, and a function that takes one frame seeing its parent at x."""
    core = _landed(2, config)
    core.handle(MessageReceived(1.1, Pose(1, 1, 0, 0, (-0.07, 0.0, 0.0), 0, 0.0)))
    core.handle(MessageReceived(1.1, Pose(0, 1, 0, -1, None, 0, 0.0)))
    core.handle(MessageReceived(1.1, Pose(3, 1, 0, 2, (-0.07, 0.0, 0.0), 0, 0.0)))

    def frame(now: float, parent_x: float) -> list:
        out = core.handle(TimerFired(now, "debounce"))
        vectors = np.full((len(out[-1].targets), 3), np.nan)
        vectors[0] = (parent_x, 0.0, 0.0)
        return core.handle(MeasuredBatch(now, out[-1].targets, vectors))

    return core, frame


def test_a_member_averages_its_frames_before_moving():
    core, frame = _member_with_frames(CoreConfig(average_frames=3, settle_sigmas=3.0))
    # Three frames 1 cm too far, ±0.1 mm: the first two only ask for another look, the third moves by their mean.
    assert frame(1.2, -0.0801) == [StartTimer("debounce", core.config.debounce_s)]
    assert frame(1.3, -0.0799) == [StartTimer("debounce", core.config.debounce_s)]
    move = next(a for a in frame(1.4, -0.08) if isinstance(a, Move))
    np.testing.assert_allclose(move.vector, [-0.005, 0, 0], atol=1e-6)


def test_switched_off_averaging_moves_on_the_first_frame():
    _core, frame = _member_with_frames(replace(CoreConfig(average_frames=3, settle_sigmas=3.0),
                                               **RULES["average before moving"][1]))
    (move,) = [a for a in frame(1.2, -0.0801) if isinstance(a, Move)]  # no second look: the paper's one frame
    np.testing.assert_allclose(move.vector, [-0.00505, 0, 0], atol=1e-9)  # half of the 1.01 cm the parent is too far


def test_a_member_does_not_move_by_a_mean_correction_within_its_frames_noise():
    def last_frame(settle_sigmas: float) -> list:
        _core, frame = _member_with_frames(CoreConfig(average_frames=3, settle_sigmas=settle_sigmas))
        frame(1.2, -0.0702)
        frame(1.3, -0.0708)
        return frame(1.4, -0.0702)  # corrections 0.1, 0.4, 0.1 mm: mean 0.2 mm, standard error 0.1 mm

    assert any(isinstance(a, Move) for a in last_frame(0.0))  # 0.2 mm is more than the 0.1 mm minimum move
    out = last_frame(3.0)
    assert not any(isinstance(a, Move) for a in out)
    pose = next(a.message for a in out if isinstance(a, Publish) and isinstance(a.message, Pose))
    assert pose.correction_m == 0.0  # settled: nothing beyond the noise to report


def _poses_of_a_wobbling_edge(config: CoreConfig) -> list[tuple[float, float, float]]:
    """FLS 2 measures its parent 7 cm off, then 0.3 mm farther, then 7 cm again, ... (a noisy camera's frames of a
    settled swarm): the poses it broadcasts."""
    core = FlsCore(assignment_for(two_swarm_plan(4), 2), config)
    core.handle(Started(0.0))
    core.handle(MoveFinished(1.0))
    sent = []
    for k, x in enumerate((-0.07, -0.0703) * 4):
        t = 1.1 + 0.6 * k
        for fid, parent, rel in ((1, 0, (-0.07, 0.0, 0.0)), (0, -1, None), (3, 2, (-0.07, 0.0, 0.0))):
            core.handle(MessageReceived(t, Pose(fid, k + 1, 0, parent, rel, 0, 0.0)))
        batch = core.handle(TimerFired(t + 0.1, "debounce"))[-1]
        assert isinstance(batch, MeasureBatch) and batch.targets[0] == 1
        vectors = np.full((len(batch.targets), 3), np.nan)
        vectors[0] = (x, 0.0, 0.0)
        out = core.handle(MeasuredBatch(t + 0.1, batch.targets, vectors))
        assert not any(isinstance(a, Move) for a in out)  # within the dead band, never confirmed
        sent += [a.message.rel for a in out if isinstance(a, Publish) and isinstance(a.message, Pose)]
    return sent


def test_with_a_noisy_camera_a_pose_that_wobbles_within_the_dead_band_is_not_news():
    assert len(_poses_of_a_wobbling_edge(CoreConfig())) == 8  # exact camera's rule: every 0.1 mm is news
    assert len(_poses_of_a_wobbling_edge(CoreConfig.for_sensor("model"))) == 1
    assert ShowConfig(sensor="model").core_config() == CoreConfig.for_sensor("model")
    assert ShowConfig(sensor="model").core_config().pose_change_m == CoreConfig().settled_deadband_m
    assert ShowConfig(sensor="none").core_config() == ShowConfig(sensor="reference").core_config() == CoreConfig()
    # --core wins (and rule "debounce by lateness" stays off for the noisy camera)
    assert ShowConfig(sensor="model", core=("pose_change_m=1e-4",)).core_config() == replace(
        CoreConfig(), debounce_per_lateness=0.0, recentre_swarm=True, astray_excused_s=ASTRAY_EXCUSED_S,
        leash_reach=LEASH_REACH)
    assert ShowConfig(sensor="model", reference_mode=True).core_config().pose_change_m == 0.0  # the reference's
