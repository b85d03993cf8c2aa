"""SwarMer's core alone, driven by scripted events: a merge (both sides and a follower), a challenge lost, an anchor
out of sight, a thaw (agent.swarmer.core)."""

import numpy as np
from tiny_plans import chain_plan, published

from agent.events import Measure, Measured, MessageReceived, Move, MoveFinished, Started, TimerFired
from agent.protocol import HUB_ID, SwarmerMessage
from agent.swarmer import State, SwarmerConfig, SwarmerCore
from agent.swarmer.core import GRANT, LEASE
from orchestrator.assignments import assignment_for

PLAN = chain_plan(1, per_swarm=8)  # FLSs 0..7 along X, 7 cm apart, 1 m up
CONFIG = SwarmerConfig()


def landed(fid: int) -> tuple[SwarmerCore, list]:
    core = SwarmerCore(assignment_for(PLAN, fid), CONFIG, np.random.default_rng(0))
    core.handle(Started(0.0))
    return core, core.handle(MoveFinished(1.0))


def target(fid: int) -> tuple[float, float, float]:
    return tuple(float(x) for x in PLAN.positions[fid])


def msg(what: str, src: int, sid: int, dest: int = -1, dest_sid: int = -1, challenge: int = 0, range_m: float = 0.3,
        vector=(0.0, 0.0, 0.0)) -> SwarmerMessage:
    return SwarmerMessage(src, 1, what, sid, dest, dest_sid, challenge, range_m, target(src), vector)


def sent(actions: list, what: str) -> list[SwarmerMessage]:
    return [m for m in published(actions, SwarmerMessage) if m.what == what]


def test_landing_challenges_and_the_localizing_side_merges_into_the_smaller_id():
    core, out = landed(5)
    (init,) = sent(out, "init")
    assert core.state is State.AVAILABLE and init.sid == 5 and init.range_m > CONFIG.initial_range_m
    # FLS 2 (swarm 2) challenged; 5 answers, 2 acks (2 is committed as the anchor): 5 measures 2 at once.
    out = core.handle(MessageReceived(1.1, msg("init", 2, 2, challenge=7, range_m=0.25)))
    (accept,) = sent(out, "accept")
    assert accept.dest == 2 and accept.challenge == 7
    out = core.handle(MessageReceived(1.2, msg("ack", 2, 2, dest=5, dest_sid=5, challenge=7)))
    assert core.state is State.LOCALIZING and sent(out, "waiting")[0].dest_sid == 5
    assert [a.target for a in out if isinstance(a, Measure)] == [2]
    # Truth: 5 sits 1 cm too far along X, so the camera sees 2 at -0.22 m instead of the planned -0.21 m.
    out = core.handle(Measured(1.2, 2, np.array([-0.22, 0.0, 0.0])))
    (merge,) = sent(out, "merge")
    (move,) = [a for a in out if isinstance(a, Move)]
    assert np.allclose(move.vector, [-0.01, 0.0, 0.0]) and np.allclose(merge.vector, move.vector)
    assert merge.dest_sid == 5 and merge.challenge == 2 and core.sid == 2 and core.merges == 1
    out = core.handle(MoveFinished(1.4))
    assert sent(out, "fin")[0].dest == 2 and core.state is State.AVAILABLE and sent(out, "init")


def test_crossed_challenges_merge_the_anchors_ack_standing_for_its_grant():
    core, out = landed(5)
    mine = sent(out, "init")[0].challenge
    # 2 and I challenged at once: I answer its challenge, it answers mine, I commit (to localize: 5 > 2) ...
    assert sent(core.handle(MessageReceived(1.1, msg("init", 2, 2, challenge=7))), "accept")
    out = core.handle(MessageReceived(1.2, msg("accept", 2, 2, dest=5, dest_sid=5, challenge=mine)))
    assert core.state is State.LOCALIZING and not any(isinstance(a, Measure) for a in out)
    # ... and 2, having taken my answer, acks it: committed as my anchor, as a grant would say.
    out = core.handle(MessageReceived(1.2, msg("ack", 2, 2, dest=5, dest_sid=5, challenge=7)))
    assert [a.target for a in out if isinstance(a, Measure)] == [2] and sent(out, "renew")[0].dest == 2


def test_the_anchor_side_grants_waits_and_is_released_by_fin_or_an_expired_lease():
    anchor, out = landed(2)
    challenge = sent(out, "init")[0].challenge
    out = anchor.handle(MessageReceived(1.1, msg("accept", 6, 6, dest=2, dest_sid=2, challenge=challenge)))
    assert sent(out, "ack")[0].dest == 6 and anchor.state is State.ANCHOR and sent(out, "waiting")
    out = anchor.handle(MessageReceived(1.3, msg("fin", 6, 2, dest=2)))
    assert anchor.state is State.AVAILABLE and sent(out, "available")[0].dest_sid == 2
    # Responder side: 4 acks my accept; 4 > 2, so I am its anchor and grant; nobody renews: the lease runs out.
    out = anchor.handle(MessageReceived(2.0, msg("init", 4, 4, challenge=3)))
    assert sent(out, "accept")
    out = anchor.handle(MessageReceived(2.1, msg("ack", 4, 4, dest=2, dest_sid=2, challenge=3)))
    assert sent(out, "grant")[0].dest == 4 and anchor.state is State.ANCHOR
    anchor.handle(TimerFired(2.3, LEASE))
    assert anchor.state is State.ANCHOR  # the lease runs until 2.45 s
    out = anchor.handle(TimerFired(2.5, LEASE))
    assert anchor.state is State.AVAILABLE and sent(out, "available")


def test_a_challenge_lost_calls_the_merge_off_without_moving():
    core, out = landed(5)
    challenge = sent(out, "init")[0].challenge
    # 3 (smaller id) accepted my challenge: I must localize, but only after its grant.
    out = core.handle(MessageReceived(1.1, msg("accept", 3, 3, dest=5, dest_sid=5, challenge=challenge)))
    assert core.state is State.LOCALIZING and not any(isinstance(a, Measure) for a in out)
    # It had committed to another challenger meanwhile: it refuses.
    out = core.handle(MessageReceived(1.2, msg("cancel", 3, 3, dest=5)))
    assert core.lost == 1 and core.state is State.AVAILABLE and core.sid == 5
    assert sent(out, "available")[0].dest_sid == 5 and not any(isinstance(a, Move) for a in out)
    assert not sent(out, "cancel")  # nothing to cancel back to who refused
    # Same again, but no grant ever comes: the grant timer gives up and tells the anchor.
    challenge = sent(out, "init")[0].challenge
    core.handle(MessageReceived(1.3, msg("accept", 1, 1, dest=5, dest_sid=5, challenge=challenge)))
    out = core.handle(TimerFired(1.65, GRANT))
    assert core.lost == 2 and sent(out, "cancel")[0].dest == 1 and core.state is State.AVAILABLE


def test_an_anchor_out_of_sight_is_not_merged_with_and_not_paired_with_again():
    core, _ = landed(5)
    core.handle(MessageReceived(1.1, msg("init", 2, 2, challenge=7)))
    core.handle(MessageReceived(1.2, msg("ack", 2, 2, dest=5, dest_sid=5, challenge=7)))
    out = core.handle(Measured(1.2, 2, None))  # outside my camera's field of view or range
    assert core.blind == 1 and core.sid == 5 and core.state is State.AVAILABLE
    assert sent(out, "cancel")[0].dest == 2 and sent(out, "available") and not any(isinstance(a, Move) for a in out)
    assert core.handle(MessageReceived(2.0, msg("init", 2, 2, challenge=8))) == []  # not answered again
    assert sent(core.handle(MessageReceived(2.0, msg("init", 3, 3, challenge=9))), "accept")  # others still are


def test_a_challenge_from_farther_than_its_range_or_the_cameras_reach_is_ignored():
    core, _ = landed(5)
    assert core.handle(MessageReceived(1.1, msg("init", 0, 0, challenge=1, range_m=0.5))) == []  # 35 cm > 29 cm
    assert core.handle(MessageReceived(1.1, msg("init", 3, 3, challenge=1, range_m=0.1))) == []  # 14 cm > 10 cm
    assert sent(core.handle(MessageReceived(1.1, msg("init", 3, 3, challenge=1, range_m=0.15))), "accept")


def test_a_follower_flies_its_swarms_merge_and_takes_the_new_id():
    core, _ = landed(6)
    core.sid = 5  # merged into swarm 5 earlier
    core.handle(MessageReceived(1.1, msg("waiting", 5, 5, dest_sid=5)))
    assert core.state is State.WAITING
    out = core.handle(MessageReceived(1.2, msg("merge", 5, 5, dest_sid=5, challenge=2, vector=(0.0, 0.01, 0.0))))
    (move,) = [a for a in out if isinstance(a, Move)]
    assert np.allclose(move.vector, [0.0, 0.01, 0.0]) and core.sid == 2 and core.prob < 1.0
    assert core.handle(MessageReceived(1.2, msg("merge", 4, 4, dest_sid=4, vector=(1.0, 0.0, 0.0)))) == []
    out = core.handle(MoveFinished(1.4))
    assert core.state is State.AVAILABLE and sent(out, "init")[0].sid == 2


def test_a_thaw_makes_every_fls_a_swarm_of_one_again_once_per_round():
    core, _ = landed(5)
    core.handle(MessageReceived(1.1, msg("init", 2, 2, challenge=7)))
    core.handle(MessageReceived(1.2, msg("ack", 2, 2, dest=5, dest_sid=5, challenge=7)))
    out = core.handle(Measured(1.2, 2, np.array(target(2)) - np.array(target(5))))  # exactly right
    assert core.sid == 2 and core.prob < 1.0 and not any(isinstance(a, Move) for a in out)
    thaw = SwarmerMessage(HUB_ID, 1, "thaw", -1, -1, -1, 1, 0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    out = core.handle(MessageReceived(5.2, thaw))
    assert core.sid == 5 and core.prob == 1.0 and core.thaw_round == 1
    assert sent(out, "init")[0].range_m == CONFIG.initial_range_m + CONFIG.range_step_m
    assert core.handle(MessageReceived(5.3, thaw)) == []  # the same round again changes nothing
    forged = SwarmerMessage(3, 1, "thaw", 3, -1, -1, 2, 0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    core.sid = 2
    assert core.handle(MessageReceived(5.4, forged)) == [] and core.sid == 2  # only the hub thaws
