"""The techniques (agent/techniques) driven by scripted events on the core alone: HC's three inter-swarm rounds in
reference mode, ISR's cascade down a chain of three swarms, RSF's rounds down the FLS-tree.
Chains along X, 7 cm apart: swarm 0 is FLS 0-1-2-3, swarm 1 is 4-5-6-7 anchored to FLS 3, swarm 2 is 8-11 anchored
to FLS 7."""

import subprocess
import sys

import numpy as np
import pytest
from tiny_plans import answer, answer_each, batches, chain_plan, landed, published, reference_converge

from agent.config import CoreConfig
from agent.core import FlsCore, Phase
from agent.events import MeasuredBatch, MessageReceived, Move, MoveFinished, TimerFired
from agent.protocol import Follow, Notify, Pose, RoundNotify

PLAN = chain_plan(3)
EDGE = (-0.07, 0.0, 0.0)  # a child's vector to its parent (and a primary's to its anchor), as planned
AHEAD = (0.07, 0.0, 0.0)  # the next FLS along X, as planned


def _notes(actions: list, scope: str) -> list[tuple[int, int]]:
    return [(n.src, n.dest) for n in published(actions, Notify) if n.scope == scope]


def _moves(actions: list) -> list[np.ndarray]:
    return [a.vector for a in actions if isinstance(a, Move)]


# ---- HC -------------------------------------------------------------------------------------------------------------
def test_hc_reference_primary_localizes_against_its_anchor_three_times_and_only_the_third_follow_stops():
    config = CoreConfig.reference("hc", sensor_error=True)
    assert config.hc_inter_rounds == 3
    primary, _ = landed(PLAN, 4, config)  # swarm 1's primary, anchored to FLS 3
    primary.handle(MessageReceived(1.1, Pose(5, 1, 1, 4, None, 0, 0.0)))
    now, _ = reference_converge(primary, 1.5, {5: (0.071, 0.0, 0.0)})
    assert primary.phase is Phase.WAITING
    follows, frames = [], []
    out = primary.handle(TimerFired(now, "tick"))  # waiting: its localization is the inter-swarm step (HC: no notify)
    for k in range(3):
        frames += batches(out)
        out = primary.handle(MeasuredBatch(now, (3,), np.array([[-0.0705 - 0.001 * k, 0.0, 0.0]])))
        follows += published(out, Follow)
        (move,) = _moves(out)  # the primary moves with its swarm
        np.testing.assert_allclose(move, (-0.0005 - 0.001 * k, 0.0, 0.0), atol=1e-12)
        assert primary.phase is (Phase.WAITING if k < 2 else Phase.LOCALIZING)
        now += 0.1
        out = primary.handle(MoveFinished(now))  # landed: the next round at once
    assert frames == [(3,)] * 3 and batches(out) == []  # after the third: no anchor frame
    assert [f.stop for f in follows] == [False, False, True]
    assert [f.epoch for f in follows] == [1, 2, 3]
    np.testing.assert_allclose([f.vector[0] for f in follows], [-0.0005, -0.0015, -0.0025], atol=1e-12)
    # Localizing again: the next localization is intra-swarm (a frame of the mates heard), not the anchor.
    primary.handle(MessageReceived(now, Pose(5, 2, 1, 4, None, 3, 0.0)))
    assert batches(primary.handle(TimerFired(now, "tick"))) == [(5,)]


def test_hc_paper_primary_localizes_against_its_anchor_without_a_notify_at_most_once_a_tick():
    primary, _ = landed(PLAN, 4, CoreConfig(technique="hc"))
    for fid in (5, 6, 7):
        primary.handle(MessageReceived(1.1, Pose(fid, 1, 1, fid - 1, EDGE, 0, 1e-5)))
    assert batches(primary.handle(TimerFired(1.2, "debounce"))) == [(3,)]  # settled swarm, nobody notified it
    primary.handle(MeasuredBatch(1.2, (3,), np.array([EDGE])))  # where planned: a FOLLOW without a move
    primary.handle(MessageReceived(1.3, Pose(5, 2, 1, 4, EDGE, 0, 1e-5)))
    assert batches(primary.handle(TimerFired(1.4, "debounce"))) == []  # 0.2 s after its last: not yet
    primary.handle(MessageReceived(1.75, Pose(5, 3, 1, 4, EDGE, 0, 1e-5)))
    assert batches(primary.handle(TimerFired(1.8, "debounce"))) == [(3,)]


# ---- ISR ------------------------------------------------------------------------------------------------------------
def _settled_member(fid: int, config: CoreConfig) -> tuple[FlsCore, list]:
    """A landed FLS that has heard its whole swarm: every edge as planned, every correction below the threshold."""
    core, _ = landed(PLAN, fid, config)
    first = core.tree.members[0]
    out = []
    for mate in core.tree.members:
        if mate != fid:
            out += core.handle(MessageReceived(1.1, Pose(mate, 1, core.sid, -1 if mate == first else mate - 1,
                                                        None if mate == first else EDGE, 0, 1e-5)))
    return core, out


def test_isr_cascades_from_the_root_swarms_anchor_down_the_swarm_tree():
    config = CoreConfig()
    assert config.technique == "isr"
    # 1. FLS 3 anchors swarm 1; once settled it notifies swarm 1's primary (the root swarm's anchors, every tick).
    anchor, _ = _settled_member(3, config)
    out = answer(anchor, 1.6, anchor.handle(TimerFired(1.6, "debounce")), {2: EDGE})
    assert not _moves(out) and _notes(out, "inter") == [(3, 4)]
    out = answer(anchor, 1.8, anchor.handle(TimerFired(1.8, "debounce")), {2: EDGE})
    assert _notes(out, "inter") == []  # not again within the tick
    # Unsettled, it does not notify: its primary would measure an anchor on the move.
    unsettled, _ = _settled_member(3, config)
    out = answer(unsettled, 1.6, unsettled.handle(TimerFired(1.6, "debounce")), {2: (-0.08, 0.0, 0.0)})
    assert _moves(out) and _notes(out, "inter") == []

    # 2. The notified primary of swarm 1 (its swarm settled) measures its anchor and sends its swarm a FOLLOW.
    primary, _ = _settled_member(4, config)
    assert batches(primary.handle(TimerFired(1.7, "debounce"))) == []  # settled but not notified: ISR waits
    out = primary.handle(MessageReceived(1.7, Notify(3, 1, 4, "inter")))
    assert batches(out) == [(3,)]
    out = primary.handle(MeasuredBatch(1.7, (3,), np.array([[-0.075, 0.0, 0.0]])))
    (follow,) = published(out, Follow)
    assert follow.sid == 1 and follow.epoch == 1 and np.allclose(follow.vector, (-0.005, 0.0, 0.0))
    assert len(_moves(out)) == 1

    # 3. FLS 7, swarm 1's anchor of swarm 2, flies the FOLLOW; settled in the new round it notifies swarm 2's primary.
    anchor7, out = _settled_member(7, config)
    out = answer(anchor7, 1.6, anchor7.handle(TimerFired(1.6, "debounce")), {6: EDGE})
    assert _notes(out, "inter") == []  # settled, but no round of its own swarm yet
    out = anchor7.handle(MessageReceived(1.7, follow))
    np.testing.assert_allclose(_moves(out)[0], follow.vector)
    anchor7.handle(MessageReceived(1.75, Pose(6, 5, 1, 5, EDGE, 1, 1e-5)))  # its parent, in the new epoch
    out = anchor7.handle(MoveFinished(1.9))  # landed: the round's localization
    out = answer(anchor7, 1.9, out, {6: EDGE})
    assert _notes(out, "inter") == [(7, 8)]
    out = answer(anchor7, 2.5, anchor7.handle(TimerFired(2.5, "debounce")), {6: EDGE})
    assert _notes(out, "inter") == []  # once per round of its swarm

    # 4. ...and swarm 2's primary measures its anchor in turn.
    primary8, _ = _settled_member(8, config)
    assert batches(primary8.handle(MessageReceived(1.95, Notify(7, 9, 8, "inter")))) == [(7,)]


def test_isr_notified_primary_waits_for_the_next_round_when_the_notify_is_stale():
    primary, _ = landed(PLAN, 4, CoreConfig())
    primary.handle(MessageReceived(1.1, Notify(3, 1, 4, "inter")))  # its swarm unheard yet: no anchor frame
    for fid in (5, 6, 7):
        primary.handle(MessageReceived(1.8, Pose(fid, 1, 1, fid - 1, EDGE, 0, 1e-5)))
    # settled 0.8 s after the notify, more than notify_valid_s (0.5 s): the anchor may be moving again
    assert batches(primary.handle(TimerFired(1.9, "debounce"))) == []


# ---- RSF ------------------------------------------------------------------------------------------------------------
PAPER_RSF = CoreConfig(technique="rsf", rsf_placed=False)  # the paper's and the reference's rounds
RSF = CoreConfig(technique="rsf")  # with rule `rsf_placed` (agent.techniques.rsf_placed)


@pytest.mark.parametrize(("config", "grandchild_looks_at"), [(PAPER_RSF, (1,)), (RSF, (1, 0))], ids=["paper", "placed"])
def test_rsf_rounds_go_down_the_fls_tree_from_the_primary(config, grandchild_looks_at):
    primary, _ = landed(PLAN, 0, config)
    out = primary.handle(TimerFired(1.5, "tick"))
    assert _notes(out, "internal") == [(0, 1)] and batches(out) == []  # the root starts a round, no frame of its own
    notify_1 = published(out, Notify)[0]

    child, _ = landed(PLAN, 1, config)
    assert batches(child.handle(TimerFired(1.5, "tick"))) == []  # no round from its parent: it does not localize
    out = child.handle(MessageReceived(1.5, notify_1))
    assert batches(out) == [(0,)]  # its parent only
    out = child.handle(MeasuredBatch(1.5, (0,), np.array([[-0.075, 0.0, 0.0]])))
    np.testing.assert_allclose(_moves(out)[0], (-0.005, 0.0, 0.0), atol=1e-12)  # the whole error: its parent is still
    assert _notes(out, "internal") == []  # not before it landed
    out = child.handle(MoveFinished(1.7))
    assert _notes(out, "internal") == [(1, 2)]
    notify_2 = published(out, Notify)[0]

    grandchild, _ = landed(PLAN, 2, config)
    assert grandchild.handle(MessageReceived(1.7, Notify(0, 2, 2, "internal"))) == []  # only its parent's counts
    assert batches(grandchild.handle(MessageReceived(1.7, notify_2))) == [grandchild_looks_at]  # (placed: ancestors)


def test_rsf_child_busy_when_its_parents_round_comes_takes_part_once_it_lands():
    child, _ = landed(PLAN, 1, PAPER_RSF)
    child.handle(MessageReceived(1.1, Follow(0, 3, 0, (0.0, 0.01, 0.0), False, 1)))  # flying its swarm's FOLLOW
    assert child.moving
    assert child.handle(MessageReceived(1.2, Notify(0, 4, 1, "internal"))) == []
    assert batches(child.handle(MoveFinished(1.3))) == [(0,)]


def test_rsf_notified_primary_measures_its_anchor_then_starts_its_swarms_round_after_the_move():
    primary, _ = landed(PLAN, 4, PAPER_RSF)
    assert _notes(primary.handle(TimerFired(1.5, "tick")), "internal") == [(4, 5)]  # not notified: a round of its own
    out = primary.handle(MessageReceived(1.6, Notify(3, 1, 4, "inter")))
    assert batches(out) == [(3,)]
    out = primary.handle(MeasuredBatch(1.6, (3,), np.array([[-0.073, 0.0, 0.0]])))
    (follow,) = published(out, Follow)
    np.testing.assert_allclose(follow.vector, (-0.003, 0.0, 0.0), atol=1e-12)
    assert len(_moves(out)) == 1 and _notes(out, "internal") == []
    assert _notes(primary.handle(MoveFinished(1.8)), "internal") == [(4, 5)]
    # Where planned, it does not move: the round starts at once.
    primary.handle(MessageReceived(2.0, Notify(3, 2, 4, "inter")))
    out = primary.handle(MeasuredBatch(2.0, (3,), np.array([EDGE])))
    assert not _moves(out) and _notes(out, "internal") == [(4, 5)]


def test_rsf_primary_that_cannot_see_its_anchor_still_starts_its_swarms_round():
    # It stays notified (it has not found its anchor), so without this each of its localizations would only look for
    # the anchor again and its swarm would never localize (REPRODUCTION.md 4: swarms whose members never moved).
    nan = np.full((1, 3), np.nan)
    for config in (PAPER_RSF, CoreConfig.reference("rsf", sensor_error=True)):
        primary, _ = landed(PLAN, 4, config)
        out = primary.handle(MessageReceived(1.6, Notify(3, 1, 4, "inter")))
        assert batches(out) == [(3,)]
        out = answer_each(primary, 1.6, primary.handle(MeasuredBatch(1.6, (3,), nan)), {})  # nor a landmark
        assert _notes(out, "internal") == [(4, 5)] and not _moves(out) and not published(out, Follow)
        assert primary.notified  # the next notify-valid localization looks for the anchor again
        out = primary.handle(TimerFired(2.1, "tick"))
        assert batches(out) == [(3,)]
        assert _notes(answer_each(primary, 2.1, primary.handle(MeasuredBatch(2.1, (3,), nan)), {}),
                      "internal") == [(4, 5)]


def test_rsf_member_blind_to_its_parent_localizes_relative_to_an_ancestor_it_sees_and_passes_the_round_on():
    # FLS 3 (parent 2) cannot see its parent but sees FLS 1, its grandparent, 1 cm farther than planned.
    seen = {1: (-0.15, 0.0, 0.0)}
    for config in (PAPER_RSF, RSF):
        member, _ = landed(PLAN, 3, config)
        out = member.handle(MessageReceived(1.2, RoundNotify(2, 2, 3, "internal", ())))
        out = answer(member, 1.2, out, seen)
        if config is PAPER_RSF:  # the paper's RSF: it looks at its parent alone and does nothing
            assert batches(out) == [(2,)] and not _moves(out)
            continue
        assert batches(out) == [(2, 1, 0)]  # its ancestors, its parent first
        (move,) = _moves(out)
        np.testing.assert_allclose(move, (-0.01, 0.0, 0.0), atol=1e-12)  # onto 1's planned offset
        (pose,) = published(out, Pose)
        assert not pose.astray and pose.motion == (move[0], 0.0, 0.0)
        assert _notes(member.handle(MoveFinished(1.4)), "inter") == [(3, 4)]  # passed on: the primary it anchors


def test_rsf_a_member_leans_on_no_ancestor_the_round_names_unplaced_and_names_itself_when_it_sees_none():
    member, _ = landed(PLAN, 2, RSF)  # parent 1, child 3
    out = member.handle(MessageReceived(1.2, RoundNotify(1, 2, 2, "internal", (1,))))  # 1 did not place itself
    assert batches(out) == [(0,)]  # not 1
    out = answer(member, 1.2, out, {1: AHEAD})  # 1 is in view, 0 is not
    assert not _moves(out) and member.astray
    assert published(out, Pose)[0].astray
    (notice,) = published(out, RoundNotify)  # its round passes on at once
    assert (notice.dest, notice.unplaced) == (3, (1, 2))


def test_rsf_a_placed_mate_below_places_a_member_that_sees_nothing_above_but_it_stays_astray():
    member, _ = landed(PLAN, 1, RSF)  # parent 0; FLSs 2 and 3 are below it
    for fid in (2, 3):  # placed in an earlier round, at rest
        member.handle(MessageReceived(1.1, Pose(fid, 1, 0, fid - 1, None, 0, 1e-4)))
    out = member.handle(MessageReceived(1.2, RoundNotify(0, 1, 1, "internal", ())))
    assert batches(out) == [(0, 2, 3)]  # above it first, then below
    out = answer(member, 1.2, out, {2: (0.068, 0.0, 0.0)})  # 2 seen 2 mm nearer than planned
    (move,) = _moves(out)
    np.testing.assert_allclose(move, (-0.002, 0.0, 0.0), atol=1e-12)
    assert member.astray  # nobody leans on it: no two FLSs follow each other round and round
    (notice,) = published(member.handle(MoveFinished(1.4)), RoundNotify)
    assert (notice.dest, notice.unplaced) == (2, (1,))  # 2 and 3 will not lean on it either


def test_rsf_a_settled_member_does_not_fly_noise_and_passes_its_round_on_at_once():
    member, _ = landed(PLAN, 1, RSF)
    out = member.handle(MessageReceived(1.2, RoundNotify(0, 1, 1, "internal", ())))
    out = answer(member, 1.2, out, {0: (-0.0702, 0.0, 0.0)})  # 0.2 mm: settled (under the 0.5 mm threshold)
    (move,) = _moves(out)  # flown: it was not settled before
    np.testing.assert_allclose(move, (-0.0002, 0.0, 0.0), atol=1e-12)
    assert member.settled
    member.handle(MoveFinished(1.3))
    for k, now in enumerate((1.5, 1.7)):  # two frames that disagree: noise, not an offset
        out = member.handle(MessageReceived(now, RoundNotify(0, 2 + k, 1, "internal", ())))
        out = answer(member, now, out, {0: (-0.0702 if k else -0.0698, 0.0, 0.0)})
        assert _moves(out) == []  # rule "dead band", as ISR's members
        assert _notes(out, "internal") == [(1, 2)]  # no landing to wait for


def test_rsf_an_astray_member_stays_out_of_its_swarms_follow():
    for astray in (True, False):
        member, _ = landed(PLAN, 2, RSF)
        member.astray = astray
        out = member.handle(MessageReceived(1.2, Follow(0, 5, 0, (0.0, 0.01, 0.0), False, 1)))
        assert bool(_moves(out)) is not astray


def test_rsf_primary_moves_its_swarm_only_once_every_member_took_its_turn():
    for config, waits in ((PAPER_RSF, False), (RSF, True)):
        primary, _ = landed(PLAN, 4, config)
        out = primary.handle(MessageReceived(1.6, Notify(3, 1, 4, "inter")))
        assert (batches(out) == []) is waits  # (placed: its members have not been heard since it last moved)
        if not waits:
            continue
        assert _notes(out, "internal") == [(4, 5)]  # a round of its swarm instead
        for fid in (5, 6, 7):
            primary.handle(MessageReceived(1.7, Pose(fid, 1, 1, fid - 1, None, 0, 1e-4)))
        assert batches(primary.handle(TimerFired(2.1, "tick"))) == [(3,)]


def test_rsf_primary_that_cannot_see_its_anchor_asks_its_swarm_and_reaches_it_through_a_placed_member():
    primary, _ = landed(PLAN, 4, RSF)  # anchored to FLS 3, 7 cm before it along X; member 5 is 7 cm after it
    for fid in (5, 6, 7):
        primary.handle(MessageReceived(1.2, Pose(fid, 1, 1, fid - 1, None, 0, 1e-4)))
    out = primary.handle(MessageReceived(1.3, Notify(3, 1, 4, "inter")))
    out = answer_each(primary, 1.3, out, {})  # it cannot see its anchor (nor a landmark)
    assert not published(out, Follow) and [p.looking_for for p in published(out, Pose)] == [3]
    # member 5, placed, saw the anchor 3 mm farther than planned (planned: 14 cm back along X)
    primary.handle(MessageReceived(1.5, Pose(5, 2, 1, 4, None, 0, 1e-4, sighted_fids=(3,),
                                             sighted_vectors=((-0.143, 0.0, 0.0),))))
    out = primary.handle(MessageReceived(1.6, Notify(3, 2, 4, "inter")))
    out = answer(primary, 1.6, out, {})
    (follow,) = published(out, Follow)  # through member 5's target, not through edges (RSF members send none)
    np.testing.assert_allclose(follow.vector, (-0.003, 0.0, 0.0), atol=1e-12)


def _rsf_primary_searching_for_its_anchor() -> tuple[FlsCore, Follow]:
    """Primary 4, its members heard, notified twice by an anchor it cannot see (nor a landmark): its search starts at
    1.3 s, and at 2.0 s, 0.7 s on, its FOLLOW moves the swarm to the search's first height."""
    primary, _ = landed(PLAN, 4, RSF)
    for fid in (5, 6, 7):
        primary.handle(MessageReceived(1.2, Pose(fid, 1, 1, fid - 1, None, 0, 1e-4)))
    answer_each(primary, 1.3, primary.handle(MessageReceived(1.3, Notify(3, 1, 4, "inter"))), {})
    out = answer_each(primary, 2.0, primary.handle(MessageReceived(2.0, Notify(3, 2, 4, "inter"))), {})
    (follow,) = published(out, Follow)
    return primary, follow


def test_rsf_primary_searching_for_its_anchor_says_so_at_every_round_of_its_swarm():
    primary, follow = _rsf_primary_searching_for_its_anchor()  # 0.7 s on, still unseen: the swarm's next height
    assert follow.vector[2] != 0.0 and not primary.notified
    primary.handle(MoveFinished(2.2))
    for fid in (5, 6, 7):  # its members took their turns after the move
        primary.handle(MessageReceived(2.3, Pose(fid, 2, 1, fid - 1, None, 1, 1e-4)))
    out = primary.handle(TimerFired(2.5, "tick"))
    assert [p.looking_for for p in published(out, Pose)] == [3] and _notes(out, "internal") == [(4, 5)]


def test_rsf_primary_searching_for_its_anchor_steps_its_swarm_on_the_search_clock_not_on_rounds():
    # Waiting for a notify and for every member's turn before each step, the search advanced one height per
    # inter-swarm round (seconds apart), and a swarm landed 21 cm off its anchor's height was still searching at 60 s.
    primary, first = _rsf_primary_searching_for_its_anchor()
    primary.handle(MoveFinished(2.2))
    assert batches(primary.handle(TimerFired(2.5, "tick"))) == []  # dwelling at this height
    out = primary.handle(TimerFired(2.7, "tick"))  # no notify since, no member's turn since
    assert batches(out) == [(3,)]
    (second,) = published(answer_each(primary, 2.7, out, {}), Follow)
    assert first.vector[2] * second.vector[2] < 0  # the zigzag's next height, on the other side
    primary.handle(MoveFinished(2.9))
    out = primary.handle(TimerFired(3.6, "tick"))
    assert batches(out) == [(3,)]
    answer(primary, 3.6, out, {3: EDGE})  # found it at this height: back to rounds
    assert primary.looking_for == -1 and batches(primary.handle(TimerFired(4.4, "tick"))) == []


def test_the_techniques_package_imports_first_in_a_fresh_interpreter():
    # agent.techniques needs agent.core's states, and agent.core's FlsCore makes techniques: a cycle that only a
    # deferred lookup breaks (before, `import agent.techniques` alone raised ImportError)
    done = subprocess.run([sys.executable, "-c", "import agent.techniques as t; print(t.make_technique('rsf').name)"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["rsf"]
