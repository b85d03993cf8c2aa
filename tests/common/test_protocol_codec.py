"""The wire codec: every message survives a round trip, and every malformed payload is rejected with a reason."""

import contextlib
import random

import msgpack
import pytest

from agent.protocol import (
    SCHEMA_VERSION,
    Assignment,
    Control,
    Follow,
    Notify,
    PlanMeta,
    Pose,
    ProtocolError,
    Status,
    World,
    decode,
    encode,
)

SAMPLES = [
    Pose(src=3, seq=1, sid=0, parent=2, rel=(0.01, -0.02, 0.07), epoch=4),
    Pose(src=0, seq=9, sid=0, parent=-1, rel=None, epoch=0),
    Notify(src=5, seq=2, dest=7, scope="inter"),
    Follow(src=5, seq=3, sid=2, vector=(0.001, 0.0, -0.002), stop=True, epoch=1),
    Status(src=8, seq=4, state="localizing", correction_m=0.0012, moves=3, distance_m=3.2),
    World(src=8, seq=5, position=(1.0, 2.0, 0.5), moving=False),
    Control(src=-1, seq=1, cmd="deploy", technique="isr", rate_hz=10.0),
    PlanMeta(src=-1, seq=0, show="demo", fls=10, swarms=2, digest="ab" * 32, technique="isr"),
    Assignment(src=-1, seq=0, fid=4, sid=1, target=(0.1, 0.2, 0.3), dark=False, parent=3, children=(5, 6), anchor=-1,
               anchor_target=None, anchored=(9,), camera="side", members=(3, 4, 5, 6),
               member_targets=((0, 0, 0), (0.1, 0.2, 0.3), (0.2, 0.2, 0.3), (0.1, 0.3, 0.3)),
               member_parents=(-1, 3, 4, 4), dispatcher=(0.0, 0.0, 0.0), dispatch_index=4),
]


@pytest.mark.parametrize("message", SAMPLES, ids=lambda m: m.KIND)
def test_every_message_kind_round_trips_through_msgpack(message):
    assert decode(encode(message)) == message


@pytest.mark.parametrize(
    ("body", "reason"),
    [
        ({"v": SCHEMA_VERSION + 1, "k": "pose"}, "schema version"),
        ({"v": SCHEMA_VERSION, "k": "teleport"}, "unknown kind"),
        ({"v": SCHEMA_VERSION, "k": "notify", "src": 1, "seq": 1, "dest": 2}, "missing field 'scope'"),
        ({"v": SCHEMA_VERSION, "k": "notify", "src": 1, "seq": 1, "dest": 2, "scope": "everyone"}, "notify.scope"),
        ({"v": SCHEMA_VERSION, "k": "world", "src": 1, "seq": 1, "position": [0, 0], "moving": False}, "3 numbers"),
        ({"v": SCHEMA_VERSION, "k": "world", "src": 1, "seq": 1, "position": [0, float("nan"), 0], "moving": False},
         "finite"),
        ({"v": SCHEMA_VERSION, "k": "status", "src": True, "seq": 1, "state": "x", "correction_m": 0.0, "moves": 0,
          "distance_m": 0.0}, "status.src"),
        ([1, 2, 3], "not a map"),
    ],
)
def test_malformed_payloads_are_rejected_with_a_reason(body, reason):
    with pytest.raises(ProtocolError, match=reason):
        decode(msgpack.packb(body))


def test_random_and_truncated_bytes_never_escape_as_other_exceptions():
    rng = random.Random(7)
    payloads = [encode(m)[:cut] for m in SAMPLES for cut in range(len(encode(m)))]
    payloads += [bytes(rng.getrandbits(8) for _ in range(rng.randint(0, 64))) for _ in range(2000)]
    for payload in payloads:
        with contextlib.suppress(ProtocolError):
            decode(payload)
