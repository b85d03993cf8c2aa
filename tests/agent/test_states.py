"""The core's phases (agent/core/states.py): each transition of `TRANSITIONS`, driven through a real `FlsCore` with
scripted events, and the events a phase does not handle. Chains along X, 7 cm apart: swarm 0 is FLS 0-1-2-3, swarm 1
is 4-5-6-7 anchored to FLS 3."""

from dataclasses import replace

import numpy as np
import pytest
from tiny_plans import answer, batches, published, reference_converge, two_swarm_plan

from agent.config import CoreConfig
from agent.core import FlsCore, Phase
from agent.core.states import TRANSITIONS, transition
from agent.events import MeasuredBatch, MessageReceived, Move, MoveFinished, Started, StartTimer, TimerFired
from agent.protocol import Follow, Notify, Pose, Status
from orchestrator.assignments import assignment_for

PLAN = two_swarm_plan(4)
REFERENCE = CoreConfig.reference("isr", sensor_error=True)
TOO_FAR = (0.071, 0.0, 0.0)  # the next FLS along X, seen 1 mm farther than planned: a correction to fly


def _core(fid: int, config: CoreConfig) -> FlsCore:
    return FlsCore(assignment_for(PLAN, fid), config)


def _states(actions: list) -> list[str]:
    return [s.state for s in published(actions, Status)]


def _waiting(fid: int, mate: int, config: CoreConfig = REFERENCE) -> tuple[FlsCore, float]:
    """FLS `fid` in reference mode, landed, having heard swarm-mate `mate` (the next one along X) and converged."""
    core = _core(fid, config)
    core.handle(Started(0.0))
    core.handle(MoveFinished(1.0))
    core.handle(MessageReceived(1.1, Pose(mate, 1, core.sid, -1, None, 0, 0.0)))
    now, _ = reference_converge(core, 1.5, {mate: TOO_FAR})
    assert core.phase is Phase.WAITING
    return core, now


def test_idle_started_deploying_flies_from_the_dispatcher_to_the_target():
    core = _core(2, CoreConfig())
    assert core.phase is Phase.IDLE
    out = core.handle(Started(0.0))
    assert core.phase is Phase.DEPLOYING and _states(out) == ["deploying"]
    (move,) = [a for a in out if isinstance(a, Move)]
    np.testing.assert_allclose(move.vector, PLAN.positions[2])  # the dispatcher is at the origin
    assert core.moving
    assert core.handle(Started(0.5)) == [] and core.phase is Phase.DEPLOYING  # a second start changes nothing


def test_deploying_move_finished_localizing_arms_the_tick_and_localizes():
    core = _core(0, CoreConfig())
    core.handle(Started(0.0))
    out = core.handle(MoveFinished(1.0))
    assert core.phase is Phase.LOCALIZING and _states(out) == ["localizing"] and not core.moving
    assert StartTimer("tick", CoreConfig().tick_s) in out
    assert published(out, Pose)  # it localized at once: a primary with nobody heard reports itself


def test_localizing_converged_waiting_after_the_reference_five_move_count():
    core = _core(2, REFERENCE)
    core.handle(Started(0.0))
    core.handle(MoveFinished(1.0))
    core.handle(MessageReceived(1.1, Pose(3, 1, 0, 2, None, 0, 0.0)))
    phases, moves, out = [], 0, []
    for k in range(REFERENCE.converge_moves + 1):
        now = 1.5 + k
        out = answer(core, now, core.handle(TimerFired(now, "tick")), {3: TOO_FAR})
        phases.append(core.phase)
        if any(isinstance(a, Move) for a in out):
            moves += 1
            core.handle(MoveFinished(now + 0.1))
    # Still localizing during the five moves (whatever their length: the count, not a length test), then waiting.
    assert moves == 5 and phases == [Phase.LOCALIZING] * 5 + [Phase.WAITING]
    assert _states(out) == ["waiting"] and not any(isinstance(a, Move) for a in out)
    # Waiting: a tick takes no frame (a member's waiting round is empty: it waits for its primary's FOLLOW).
    assert batches(core.handle(TimerFired(8.0, "tick"))) == []


def test_waiting_follow_with_stop_localizing_and_without_stop_stays_waiting():
    member, now = _waiting(2, 3)
    out = member.handle(MessageReceived(now, Follow(0, 9, 0, (0.01, 0.0, 0.0), False, 1)))
    assert member.phase is Phase.WAITING and [type(a) for a in out] == [Move]  # moved with its swarm, still waiting
    member.handle(MoveFinished(now + 0.1))
    out = member.handle(MessageReceived(now + 0.2, Follow(0, 10, 0, (0.01, 0.0, 0.0), True, 2)))
    assert member.phase is Phase.LOCALIZING and any(isinstance(a, Move) for a in out)
    assert member.intra_moves == 0  # the 5-move count starts afresh
    member.handle(MoveFinished(now + 0.3))
    member.handle(MessageReceived(now + 0.35, Pose(3, 2, 0, 2, None, 2, 0.0)))
    assert batches(member.handle(TimerFired(now + 0.5, "tick"))) == [(3,)]  # localizing again


def test_waiting_own_inter_swarm_step_localizing():
    primary, now = _waiting(4, 5)  # swarm 1's primary, anchored to FLS 3
    assert batches(primary.handle(TimerFired(now, "tick"))) == []  # ISR: not notified, nothing to do
    out = primary.handle(MessageReceived(now, Notify(3, 1, 4, "inter")))
    assert batches(out) == [(3,)] and primary.phase is Phase.WAITING  # it measures its anchor
    out = primary.handle(MeasuredBatch(now, (3,), np.array([[-0.072, 0.0, 0.0]])))
    assert primary.phase is Phase.LOCALIZING
    (follow,) = published(out, Follow)
    assert follow.stop and np.allclose(follow.vector, (-0.002, 0.0, 0.0))


def test_waiting_converged_again_stays_waiting_when_waiting_mode_does_not_stop_localizing():
    config = replace(REFERENCE, stop_intra_when_converged=False)
    core, now = _waiting(2, 3, config)
    out = answer(core, now, core.handle(TimerFired(now, "tick")), {3: TOO_FAR})
    assert any(isinstance(a, Move) for a in out)  # it keeps localizing while waiting
    core.handle(MoveFinished(now + 0.1))
    statuses = []
    for k in range(config.converge_moves + 1):  # moves 2-5 of the count, the frame that converges, one more move
        t = now + 0.5 * (k + 1)
        step = answer(core, t, core.handle(TimerFired(t, "tick")), {3: TOO_FAR})
        statuses += _states(step)
        if any(isinstance(a, Move) for a in step):
            core.handle(MoveFinished(t + 0.1))
    assert core.phase is Phase.WAITING and statuses == ["waiting"]  # converged again after the next 5 moves


@pytest.mark.parametrize("event", [TimerFired(0.5, "tick"), TimerFired(0.5, "debounce"), MoveFinished(0.5),
                                   MeasuredBatch(0.5, (1,), np.zeros((1, 3)))])
def test_idle_ignores_timers_frames_and_move_ends(event):
    stray, fresh = _core(2, CoreConfig()), _core(2, CoreConfig())
    assert stray.handle(event) == [] and stray.phase is Phase.IDLE
    # Nothing of it shows later either: deployed alike, both do the same.
    for core in (stray, fresh):
        core.handle(Started(1.0))
    assert _states(stray.handle(MoveFinished(2.0))) == _states(fresh.handle(MoveFinished(2.0))) == ["localizing"]
    assert stray.handle(TimerFired(2.5, "tick")) == fresh.handle(TimerFired(2.5, "tick"))


@pytest.mark.parametrize("event", [TimerFired(0.5, "tick"), TimerFired(0.5, "debounce"),
                                   MeasuredBatch(0.5, (1,), np.zeros((1, 3)))])
def test_deploying_ignores_timers_and_frames(event):
    core = _core(2, CoreConfig())
    core.handle(Started(0.0))
    assert core.handle(event) == [] and core.phase is Phase.DEPLOYING and core.moving


def test_deploying_keeps_a_follow_for_after_landing():
    core = _core(2, CoreConfig())
    core.handle(Started(0.0))
    assert core.handle(MessageReceived(0.5, Follow(0, 3, 0, (0.0, 0.02, 0.0), False, 1))) == []
    out = core.handle(MoveFinished(1.0))
    assert core.phase is Phase.LOCALIZING and core.epoch == 1
    (move,) = [a for a in out if isinstance(a, Move)]
    np.testing.assert_allclose(move.vector, (0.0, 0.02, 0.0))


def test_a_transition_the_table_does_not_have_is_a_value_error():
    for (phase, trigger), after in TRANSITIONS.items():
        assert transition(phase, trigger) is after
    for phase, trigger in ((Phase.IDLE, "landed"), (Phase.DEPLOYING, "converged"), (Phase.LOCALIZING, "started"),
                           (Phase.LOCALIZING, "released"), (Phase.IDLE, "nonsense")):
        with pytest.raises(ValueError, match=f"no transition from {phase.value} on '{trigger}'"):
            transition(phase, trigger)
