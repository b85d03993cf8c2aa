"""SwarMer's small parts: the thaw rule, the swarm registry, its message on the wire and on its keys."""

import pytest

from agent import keys
from agent.protocol import HUB_ID, ProtocolError, SwarmerMessage, decode, encode
from agent.swarmer.members import SwarmMembers
from agent.swarmer.thaw import ThawRule


def test_thaw_when_one_swarm_remains_or_the_period_passed_and_only_once_per_latch():
    rule = ThawRule(4, period_s=2.0)
    assert not rule.due(0.2, [0, 1, 2, 3])  # singletons, period not over
    assert rule.due(0.4, [0, 0, 0, 0])  # one swarm
    assert not rule.due(0.6, [0, 0, 0, 0])  # still one swarm (nobody thawed yet): the latch holds
    assert not rule.due(0.8, [0, 1, 2, 3])  # re-armed, but the period restarted at 0.4
    assert rule.due(2.4, [0, 0, 2, 3])  # the period passed
    assert rule.rounds == 2 and rule.times == [0.4, 2.4] and rule.message().challenge == 2


def test_the_registry_follows_every_change_of_swarm():
    members = SwarmMembers()
    for fid in range(3):
        members.join(fid, fid)
    members.move(2, 2, 0)
    members.move(1, 1, 0)
    assert members.of(0) == {0, 1, 2} and members.of(1) == set()
    members.move(1, 0, 1)
    assert members.of(0) == {0, 2} and members.of(1) == {1}


def test_the_message_round_trips_and_an_unknown_kind_is_refused():
    m = SwarmerMessage(5, 9, "merge", 5, -1, 5, 2, 0.0, (0.1, 0.0, 1.0), (0.01, -0.02, 0.0))
    assert decode(encode(m)) == m
    with pytest.raises(ProtocolError, match=r"swarmer\.what"):
        decode(encode(SwarmerMessage(5, 9, "hello", 5, -1, -1, 0, 0.0, (0.0,) * 3, (0.0,) * 3)))


@pytest.mark.parametrize(("what", "dest", "dest_sid", "key"), [
    ("init", -1, -1, "swarical/s/swarmer/challenge/5"),
    ("ack", 3, 3, "swarical/s/swarmer/fls/3/ack"),
    ("merge", -1, 5, "swarical/s/swarmer/swarm/5/merge"),
])
def test_keys(what, dest, dest_sid, key):
    m = SwarmerMessage(5, 1, what, 5, dest, dest_sid, 0, 0.0, (0.0,) * 3, (0.0,) * 3)
    assert keys.key_for("s", m) == key and keys.is_published_on("s", key, m)


def test_only_the_hub_thaws():
    hub = SwarmerMessage(HUB_ID, 1, "thaw", -1, -1, -1, 1, 0.0, (0.0,) * 3, (0.0,) * 3)
    forged = SwarmerMessage(4, 1, "thaw", 4, -1, -1, 1, 0.0, (0.0,) * 3, (0.0,) * 3)
    assert keys.is_published_on("s", "swarical/s/swarmer/thaw", hub)
    assert not keys.is_published_on("s", "swarical/s/swarmer/thaw", forged)
