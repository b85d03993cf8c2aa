"""The FLS core driven by scripted events (sans-IO): what it asks the runtime to do, step by step."""

import numpy as np
import pytest
from tiny_plans import two_swarm_plan

from agent.config import CoreConfig
from agent.core import FlsCore, Phase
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
from agent.protocol import Follow, Notify, Pose, Status, decode, encode
from orchestrator.assignments import assignment_for


def _kinds(actions):
    return [type(a).__name__ if not isinstance(a, Publish) else type(a.message).__name__ for a in actions]


def _deployed(fid, config):
    plan = two_swarm_plan(4)
    core = FlsCore(assignment_for(plan, fid), config)
    out = core.handle(Started(0.0))
    assert _kinds(out) == ["Status", "Move"]
    np.testing.assert_allclose(out[1].vector, plan.positions[fid])  # from the dispatcher at the origin
    return plan, core, core.handle(MoveFinished(1.0))


def test_a_landed_fls_waits_for_its_parent_then_measures_it_and_corrects_by_the_tree_path_mean():
    _plan, core, out = _deployed(2, CoreConfig())
    assert "MeasureBatch" not in _kinds(out)  # its parent has not been heard from yet
    assert any(isinstance(a, StartTimer) for a in out)
    # parent 1 reports its edge to 0; 0 and 3 report themselves
    core.handle(MessageReceived(1.1, Pose(1, 1, 0, 0, (-0.07, 0.0, 0.0), 0, 0.0)))
    core.handle(MessageReceived(1.1, Pose(0, 1, 0, -1, None, 0, 0.0)))
    core.handle(MessageReceived(1.1, Pose(3, 1, 0, 2, (-0.07, 0.0, 0.0), 0, 0.0)))
    out = core.handle(TimerFired(1.2, "debounce"))
    assert _kinds(out)[-1] == "MeasureBatch" and out[-1].targets[0] == 1
    # it sees its parent 1 cm too far: 0 and 1 say "1 cm closer", 3 (whose edge is to me) and itself say nothing
    vectors = np.full((len(out[-1].targets), 3), np.nan)
    vectors[0] = (-0.08, 0.0, 0.0)
    out = core.handle(MeasuredBatch(1.2, out[-1].targets, vectors))
    pose = next(a.message for a in out if isinstance(a, Publish))
    move = next(a for a in out if isinstance(a, Move))
    assert isinstance(pose, Pose) and pose.rel == (-0.08, 0.0, 0.0) and pose.motion is not None
    np.testing.assert_allclose(move.vector, [-0.005, 0, 0], atol=1e-12)
    assert decode(encode(pose)) == pose


def test_reference_mode_makes_five_moves_then_waits():
    _plan, core, out = _deployed(2, CoreConfig.reference("isr", sensor_error=True))
    core.handle(MessageReceived(1.1, Pose(1, 1, 0, 0, None, 0, 0.0)))
    moves, seen = 0, []
    for k in range(7):
        out = core.handle(TimerFired(1.5 + k, "tick"))
        seen += out
        batch = next((a for a in out if isinstance(a, MeasureBatch)), None)
        if batch is None:
            break
        out = core.handle(MeasuredBatch(1.5 + k, batch.targets, np.array([[-0.071, 0.0, 0.0]])))
        seen += out
        if any(isinstance(a, Move) for a in out):
            moves += 1
            core.handle(MoveFinished(1.6 + k))
    assert moves == 5 and core.phase is Phase.WAITING
    assert any(isinstance(a, Publish) and isinstance(a.message, Status) and a.message.state == "waiting" for a in seen)


def test_a_follow_moves_the_member_and_clears_its_tree():
    _plan, core, _out = _deployed(2, CoreConfig())
    core.handle(MessageReceived(1.1, Pose(1, 1, 0, 0, (-0.07, 0.0, 0.0), 0, 0.0)))
    out = core.handle(MessageReceived(1.2, Follow(0, 5, 0, (0.01, 0.0, 0.0), True, 1)))
    assert _kinds(out) == ["Move"] and core.epoch == 1 and not any(core.view.known)
    assert core.handle(MessageReceived(1.3, Follow(0, 4, 0, (0.02, 0.0, 0.0), True, 1))) == []  # stale epoch


def test_rsf_child_localizes_against_its_parent_when_notified_and_passes_the_round_on():
    _plan, core, _out = _deployed(1, CoreConfig(technique="rsf", rsf_placed=False))  # the paper's rounds
    out = core.handle(MessageReceived(1.1, Notify(0, 1, 1, "internal")))
    assert _kinds(out) == ["MeasureBatch"] and out[0].targets == (0,)
    out = core.handle(MeasuredBatch(1.1, (0,), np.array([[-0.075, 0.0, 0.0]])))
    assert _kinds(out) == ["Move"]
    np.testing.assert_allclose(out[0].vector, [-0.005, 0, 0], atol=1e-12)
    out = core.handle(MoveFinished(1.3))
    notes = [a.message for a in out if isinstance(a, Publish) and isinstance(a.message, Notify)]
    assert [(n.dest, n.scope) for n in notes] == [(2, "internal")]


def test_unknown_events_are_a_programming_error():
    _plan, core, _out = _deployed(1, CoreConfig())
    with pytest.raises(TypeError):
        core.handle("not an event")


def test_an_edge_measured_while_its_parent_starts_a_move_is_counted_relative_to_where_the_parent_goes():
    # FLS 3 keeps the tree of chain 0-1-2-3. Parent 1 announces a 1 cm move along +x; at the same instant its child 2
    # reports the edge it measured before that move (rule "edge before the parent's flight" of FlsCore).
    _plan, core, _out = _deployed(3, CoreConfig())
    k = core.tree.index[2]
    core.handle(MessageReceived(1.1, Pose(1, 1, 0, 0, (-0.07, 0.0, 0.0), 0, 0.0, (0.01, 0.0, 0.0))))
    core.handle(MessageReceived(1.1, Pose(2, 1, 0, 1, (-0.07, 0.0, 0.0), 0, 0.0)))
    np.testing.assert_allclose(core.view.rel[k], [-0.06, 0.0, 0.0], atol=1e-12)
    # measured after the parent landed, the edge is taken as it is
    core.handle(MessageReceived(1.5, Pose(2, 2, 0, 1, (-0.06, 0.0, 0.0), 0, 0.0)))
    np.testing.assert_allclose(core.view.rel[k], [-0.06, 0.0, 0.0], atol=1e-12)


def test_core_options_from_the_command_line_are_typed_and_checked():
    from agent.config import with_options

    config = with_options(CoreConfig(), ["quiet_tick_max_s=0.5", "derive_edges=false", "fallback_mates=3"])
    assert (config.quiet_tick_max_s, config.derive_edges, config.fallback_mates) == (0.5, False, 3)
    for bad, says in (("nope=1", "NAME one of"), ("tick_s=fast", "takes a float"), ("derive_edges=maybe", "bool"),
                      ("tick_s", "NAME=VALUE"), ("quiet_tick_max_s=0.1", "≥ tick_s")):
        with pytest.raises(ValueError, match=says):
            with_options(CoreConfig(), [bad])
