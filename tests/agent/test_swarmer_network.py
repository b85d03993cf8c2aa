"""SwarMer's parts for the network, without a network: which hosted FLSs hear each message (agent.swarmer.network),
the swarm-id reports, and the hub's thaw from them (orchestrator.swarmer_thaw)."""

import time

import numpy as np
from tiny_plans import chain_plan

from agent.protocol import HUB_ID, SwarmerMessage, SwarmerSids, encode
from agent.swarmer import SwarmerConfig, SwarmerCore
from agent.swarmer.network import REPORT_PERIOD_S, SwarmerPlug
from orchestrator.assignments import assignment_for
from orchestrator.swarmer_thaw import ThawService
from orchestrator.tap import TapSample

PLAN = chain_plan(1, per_swarm=8)  # FLSs 0..7 along X, 7 cm apart
HOSTED = (2, 3, 4, 6)


def _plug() -> SwarmerPlug:
    plug = SwarmerPlug([assignment_for(PLAN, f) for f in HOSTED], reach_m=0.29)
    for fid in HOSTED:
        SwarmerCore(assignment_for(PLAN, fid), SwarmerConfig(), np.random.default_rng(0), plug.members)
    return plug


def _msg(what: str, src: int, dest: int = -1, dest_sid: int = -1, range_m: float = 0.3) -> SwarmerMessage:
    target = tuple(float(x) for x in PLAN.positions[src]) if src >= 0 else (0.0, 0.0, 0.0)
    return SwarmerMessage(src, 1, what, src, dest, dest_sid, 1, range_m, target, (0.0, 0.0, 0.0))


def test_receivers_are_picked_by_content_as_the_simulators_router_does():
    plug = _plug()
    assert plug.receivers(_msg("init", 5, range_m=0.15)) == [4, 6, 3]  # within 15 cm of FLS 5, nearest first
    assert plug.receivers(_msg("init", 3, range_m=0.5)) == [2, 4, 6]  # never farther than the camera's 29 cm
    plug.members.move(6, 6, 3)  # FLS 6 merged into swarm 3
    assert plug.receivers(_msg("merge", 3, dest_sid=3)) == [6]
    assert plug.receivers(_msg("waiting", 1, dest_sid=3)) == [3, 6]
    assert plug.receivers(_msg("ack", 0, dest=4)) == [4] and plug.receivers(_msg("ack", 0, dest=5)) == []
    assert plug.receivers(_msg("thaw", HUB_ID)) == list(HOSTED) and plug.receivers(_msg("thaw", 3)) == []


def test_the_swarm_ids_are_reported_when_they_changed_and_not_more_often_than_the_period():
    plug = _plug()
    first = plug.report(0.0)
    assert first is not None and first.src == 2 and first.fids == HOSTED and first.sids == HOSTED
    assert plug.report(1.0) is None  # nothing changed
    plug.members.move(4, 4, 3)
    assert plug.report(1.0 + REPORT_PERIOD_S / 2).sids == (2, 3, 3, 6)
    plug.members.move(6, 6, 3)
    assert plug.report(1.0 + REPORT_PERIOD_S * 0.9) is None  # too soon after the last
    assert plug.report(1.0 + REPORT_PERIOD_S * 1.6).sids == (2, 3, 3, 3)


def _sample(report: SwarmerSids) -> TapSample:
    return TapSample(f"swarical/s/swarmer/sids/{report.src}", encode(report), 0, 0)


def test_the_hub_thaws_once_the_reports_say_one_swarm_after_having_said_more():
    sent: list = []
    service = ThawService("s", 4, SwarmerConfig(thaw_poll_s=0.02, thaw_period_s=100.0), sent.append)
    service.on_sample(_sample(SwarmerSids(0, 1, (0, 1), (0, 0))))
    forged = SwarmerSids(2, 1, (2, 3), (0, 0))
    service.on_sample(TapSample("swarical/s/swarmer/sids/3", encode(forged), 0, 0))  # not its key: ignored
    service.start()
    try:
        time.sleep(0.1)
        assert sent == []  # FLSs 2 and 3 are still swarms of one: the latch is set, nobody thaws
        service.on_sample(_sample(SwarmerSids(2, 1, (2, 3), (0, 0))))
        deadline = time.monotonic() + 2.0
        while not sent and time.monotonic() < deadline:
            time.sleep(0.01)
    finally:
        service.stop()
    assert [(m.what, m.src, m.challenge) for m in sent] == [("thaw", HUB_ID, 1)] and service.rule.rounds == 1
