"""The wire codec: every message survives a round trip, and every malformed payload is rejected with a reason."""

import contextlib
import random
from dataclasses import fields

import msgpack
import numpy as np
import pytest

from agent.protocol import (
    OMITTED_WHEN_NONE,
    SCHEMA_VERSION,
    Assignment,
    Control,
    Fault,
    Follow,
    Notify,
    PlanMeta,
    Pose,
    ProtocolError,
    Role,
    RoundNotify,
    Status,
    Takeover,
    World,
    decode,
    encode,
)

SAMPLES = [
    Pose(src=3, seq=1, sid=0, parent=2, rel=(0.01, -0.02, 0.07), epoch=4),
    Pose(src=0, seq=9, sid=0, parent=-1, rel=None, epoch=0),
    Notify(src=5, seq=2, dest=7, scope="inter"),
    RoundNotify(src=5, seq=3, dest=6, scope="internal", unplaced=(2, 5)),
    Follow(src=5, seq=3, sid=2, vector=(0.001, 0.0, -0.002), stop=True, epoch=1),
    Status(src=8, seq=4, state="localizing", correction_m=0.0012, moves=3, distance_m=3.2),
    World(src=8, seq=5, position=(1.0, 2.0, 0.5), moving=False),
    Control(src=-1, seq=1, cmd="deploy", technique="isr", rate_hz=10.0),
    Fault(src=-1, seq=2, fid=8, failed=True, reason="left"),
    PlanMeta(src=-1, seq=0, show="demo", fls=10, swarms=2, digest="ab" * 32, technique="isr"),
    Assignment(src=-1, seq=0, fid=4, sid=1, target=(0.1, 0.2, 0.3), dark=False, parent=3, children=(5, 6), anchor=-1,
               anchor_target=None, anchored=(9,), camera="side", members=(3, 4, 5, 6),
               member_targets=((0, 0, 0), (0.1, 0.2, 0.3), (0.2, 0.2, 0.3), (0.1, 0.3, 0.3)),
               member_parents=(-1, 3, 4, 4), dispatcher=(0.0, 0.0, 0.0), dispatch_index=4, landmarks=(1, 2),
               landmark_targets=((0.0, 0.1, 0.3), (0.0, 0.2, 0.3))),
    Role(src=-1, seq=7, fid=4, sid=1, target=(0.1, 0.2, 0.3), dark=False, parent=3, children=(), anchor=-1,
         anchor_target=None, anchored=(), camera="side", members=(3, 4, 5), member_targets=((0, 0, 0), (0.1, 0.2, 0.3),
         (0.2, 0.2, 0.3)), member_parents=(-1, 3, 4), dispatcher=(0.0, 0.0, 0.0), dispatch_index=4, vacant=(5,)),
]


@pytest.mark.parametrize("message", SAMPLES, ids=lambda m: m.KIND)
def test_every_message_kind_round_trips_through_msgpack(message):
    assert decode(encode(message)) == message


def _body(message) -> dict:
    omitted = OMITTED_WHEN_NONE.get(type(message), ())
    values = {f.name: getattr(message, f.name) for f in fields(message)}
    return {"v": SCHEMA_VERSION, "k": message.KIND,
            **{name: value for name, value in values.items() if value is not None or name not in omitted}}


_TAKEOVER = Takeover(src=-1, seq=3, failed=4, standby=6, sid=1, anchor=2, anchor_target=(0.0, 0.1, 0.3), anchored=(),
                     camera="side", landmarks=(1, 2), landmark_targets=((0.0, 0.1, 0.3), (0.0, 0.2, 0.3)))


@pytest.mark.parametrize(
    ("body", "reason"),
    [
        ({"v": SCHEMA_VERSION + 1, "k": "pose"}, "schema version"),
        ({"v": SCHEMA_VERSION, "k": "teleport"}, "unknown kind"),
        ({"v": SCHEMA_VERSION, "k": "notify", "src": 1, "seq": 1, "dest": 2}, "missing field 'scope'"),
        ({"v": SCHEMA_VERSION, "k": "notify", "src": 1, "seq": 1, "dest": 2, "scope": "everyone"}, "notify.scope"),
        ({"v": SCHEMA_VERSION, "k": "round", "src": 1, "seq": 1, "dest": 2, "scope": "internal", "unplaced": 3},
         "round.unplaced"),
        ({"v": SCHEMA_VERSION, "k": "fault", "src": -1, "seq": 1, "fid": 2, "failed": True, "reason": "bored"},
         "fault.reason"),
        ({"v": SCHEMA_VERSION, "k": "world", "src": 1, "seq": 1, "position": [0, 0], "moving": False}, "3 numbers"),
        ({"v": SCHEMA_VERSION, "k": "world", "src": 1, "seq": 1, "position": [0, float("nan"), 0], "moving": False},
         "finite"),
        ({"v": SCHEMA_VERSION, "k": "status", "src": True, "seq": 1, "state": "x", "correction_m": 0.0, "moves": 0,
          "distance_m": 0.0}, "status.src"),
        ([1, 2, 3], "not a map"),
        ({**_body(SAMPLES[-1]), "vacant": [4]}, "role: a vacant member"),  # itself, or not of its swarm
        ({**_body(SAMPLES[-1]), "vacant": [9]}, "role: a vacant member"),
        ({**_body(SAMPLES[-2]), "landmarks": [1]}, "assignment: landmarks and landmark_targets differ"),
        ({**_body(_TAKEOVER), "landmarks": [1]}, "takeover: landmarks and landmark_targets differ"),
        ({**_body(_TAKEOVER), "members": [5, 6]}, "takeover: members, member_targets and member_parents differ"),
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


def _fuzzed_messages(count: int) -> list:
    """Random messages of every kind: extreme integers, signed zeros, subnormal and huge floats, long strings."""
    rng = random.Random(11)
    ints = [0, 1, -1, 31, 32, 127, 128, 255, 256, -32, -33, -128, -129, 65535, 65536, -(2**31), 2**32, 2**63 - 1,
            -(2**63)]
    floats = [0.0, -0.0, 5e-324, 1e308, -2.5, 0.1, 1.0]

    def i():
        return rng.choice(ints) if rng.random() < 0.5 else rng.randint(-(2**40), 2**40)

    def f():
        return rng.choice(floats) if rng.random() < 0.5 else rng.uniform(-10, 10)

    def v():
        return (f(), f(), f())

    def s():
        return "x" * rng.choice([0, 1, 31, 32, 255, 256, 70000])

    makers = [
        lambda: Pose(src=i(), seq=i(), sid=i(), parent=i(), rel=rng.choice([None, v()]), epoch=i(), correction_m=f(),
                     motion=rng.choice([None, v()]), derived=rng.random() < 0.5, astray=rng.random() < 0.5,
                     looking_for=i(), sighted_fids=(i(), i()), sighted_vectors=(v(), v()),
                     own_moves=rng.choice([None, v()])),
        lambda: Notify(src=i(), seq=i(), dest=i(), scope=rng.choice(["inter", "internal"])),
        lambda: RoundNotify(src=i(), seq=i(), dest=i(), scope="internal", unplaced=(i(), i())),
        lambda: Follow(src=i(), seq=i(), sid=i(), vector=v(), stop=rng.random() < 0.5, epoch=i()),
        lambda: Status(src=i(), seq=i(), state=s(), correction_m=f(), moves=i(), distance_m=f()),
        lambda: World(src=i(), seq=i(), position=v(), moving=rng.random() < 0.5),
        lambda: Control(src=i(), seq=i(), cmd="stop", technique=s(), rate_hz=f()),
        lambda: PlanMeta(src=i(), seq=i(), show=s(), fls=i(), swarms=i(), digest=s(), technique=s(), sensor=s(),
                         reference_mode=rng.random() < 0.5, lens=s(), seed=i()),
        lambda: Assignment(src=i(), seq=i(), fid=7, sid=i(), target=v(), dark=False, parent=i(), children=(i(),) * 20,
                           anchor=i(), anchor_target=rng.choice([None, v()]), anchored=(), camera=s(),
                           members=(7,) * 17, member_targets=(v(),) * 17, member_parents=(i(),) * 17,
                           dispatcher=v(), dispatch_index=i()),
    ]
    return [maker() for _ in range(count) for maker in makers]


@pytest.mark.parametrize("message", SAMPLES + _fuzzed_messages(25), ids=lambda m: m.KIND)
def test_the_bytes_on_the_wire_are_what_msgpack_packs(message):
    """msgspec writes the wire format; it must stay byte for byte what msgpack-python packs, for every kind."""
    body = _body(message)
    assert encode(message) == msgpack.packb(body, use_bin_type=True)
    assert decode(msgpack.packb(body, use_bin_type=True)) == decode(encode(message)) == message


def test_a_numpy_float_field_encodes_as_the_double_msgpack_writes():
    message = World(src=1, seq=2, position=(np.float64(0.1), 2.0, 3.0), moving=False)
    assert encode(message) == msgpack.packb({"v": SCHEMA_VERSION, "k": "world", "src": 1, "seq": 2,
                                            "position": (0.1, 2.0, 3.0), "moving": False, "flown": False},
                                           use_bin_type=True)
    with pytest.raises(TypeError, match="int64"):
        encode(World(src=np.int64(1), seq=2, position=(0.1, 2.0, 3.0), moving=False))


def test_maps_with_keys_that_are_not_strings_are_rejected():
    with pytest.raises(ProtocolError, match="map keys must be strings"):
        decode(msgpack.packb({"v": SCHEMA_VERSION, 1: 2}))
