"""The messages FLSs, the hub and the recorder exchange, and their msgpack codec.

The bytes are msgpack as `msgpack.packb(body, use_bin_type=True)` writes them; msgspec's msgpack codec makes and reads
them (same bytes, a test checks every kind; 2–6× faster to encode, docs/BENCHMARKS.md "Wire codec").

Every message is a msgpack map with the schema version `v`, its kind `k`, the sender `src` (an FLS id, or -1 for the
hub) and a per-sender sequence number `seq`. `decode` rejects anything malformed with a `ProtocolError` naming the
reason; receivers count such payloads and drop them, they never crash on them. Vectors are metres, in the show frame
(Z up), as plain 3-tuples of floats so that messages stay hashable, comparable and cheap to encode.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import Any, ClassVar

import msgspec

SCHEMA_VERSION = 5  # 2: Pose says whether its sender is astray and carries sightings of astray mates; 3: Pose `at`;
# 4: Pose `resent`; 5: Pose `nth`, World `flown`. A new kind (Takeover, Role: issue 11) needs none: an older receiver
# counts it unknown and drops it; nor does a field only sent when set (`OMITTED_WHEN_NONE`: Pose `own_moves`), which
# an older receiver ignores
HUB_ID = -1

Vec3 = tuple[float, float, float]


# Every integer field fits a signed 64-bit integer: the cores keep them in int64 arrays and compiled loops
# (msgpack itself carries up to 2**64 - 1).
INT64_MIN, INT64_MAX = -(2**63), 2**63 - 1


class ProtocolError(ValueError):
    """A payload that is not a valid message of this schema (the reason says what is wrong)."""


@dataclass(frozen=True)
class Message:
    """Fields shared by every message."""

    KIND: ClassVar[str] = ""
    src: int
    seq: int


@dataclass(frozen=True)
class Pose(Message):
    """An FLS's measured pose relative to its FLS-tree parent (vector from the sender to its parent), to its swarm.

    `rel` is None when the sender has no parent (the FLS-tree root) or cannot see it; the message then still tells
    swarm-mates the sender is alive. `epoch` counts the swarm's inter-swarm moves, so stale poses can be dropped.
    `correction_m` is the length of the sender's last intra-swarm correction (-1 when it had nothing to localize
    against), so a primary can tell when its whole swarm is below the threshold (the paper's inter-swarm trigger).
    `motion` is the move the sender starts right after measuring `rel` (None: it stays): receivers dead-reckon the
    tree with it (the sender's edge shortens by it, its children's lengthen) instead of using stale edges.
    `derived`: `rel` was not measured but derived through other swarm-mates the sender measured (it cannot see its
    parent), so the tree stays whole for everybody; no edge is derived from a derived one. `astray`: the sender relates
    itself to nobody outside its own FLS-subtree (it sees neither its parent nor any other swarm-mate), so it and its
    subtree cannot tell where the rest of the swarm is. `sighted_fids` / `sighted_vectors`: astray swarm-mates (or the
    anchor its primary looks for) the sender's camera saw in the same frame, with the measured vector from the sender
    to each (rule "seen by others"). `looking_for`: a primary that cannot see its anchor names it here (-1: none), so
    its swarm-mates look for it. `at`: when the sender measured `rel` and began `motion`, seconds on the show's clock
    (unix time on the wire, synchronised hosts assumed; a runtime converts it to its cores' clock): with it a receiver
    tells whether an edge already includes a move it hears of only later (None: take the time of receipt). `resent`:
    how many times this same pose went out before (rule "retries": a copy is the pose unchanged but for this count),
    so that a receiver measuring how late poses arrive does not take a copy's back-off for latency. `nth`: how many
    poses the sender has sent, this one included (its copies too carry it; 0: not counted), so that a receiver tells
    from the gaps how many of a swarm-mate's poses it missed (rule "heard loss", agent.rules.heard_loss). `own_moves`:
    the sum of the sender's own moves since it landed, the one it announces included (rule "recentre",
    agent.rules.recentre; None, and then not on the wire at all, where the rule is off).
    """

    KIND: ClassVar[str] = "pose"
    sid: int
    parent: int
    rel: Vec3 | None
    epoch: int
    correction_m: float = 0.0
    motion: Vec3 | None = None
    derived: bool = False
    astray: bool = False
    looking_for: int = -1
    sighted_fids: tuple[int, ...] = ()
    sighted_vectors: tuple[Vec3, ...] = ()
    at: float | None = None
    resent: int = 0
    nth: int = 0
    own_moves: Vec3 | None = None


@dataclass(frozen=True)
class Notify(Message):
    """"Localize against me now": anchor to child-swarm primary (`inter`), or FLS-tree parent to child (`internal`)."""

    KIND: ClassVar[str] = "notify"
    dest: int
    scope: str  # "inter" or "internal"


@dataclass(frozen=True)
class RoundNotify(Notify):
    """RSF with rule `rsf_placed`: an FLS-tree parent's round passes to its child (scope internal), naming the FLSs
    on the way down from the primary (the sender included) that did not place themselves in this round: the child
    localizes relative to an ancestor that did, never one left where deployment put it."""

    KIND: ClassVar[str] = "round"
    unplaced: tuple[int, ...]


@dataclass(frozen=True)
class Follow(Message):
    """The vector a whole swarm moves by, sent by the swarm's primary after it localized against its anchor."""

    KIND: ClassVar[str] = "follow"
    sid: int
    vector: Vec3
    stop: bool
    epoch: int


@dataclass(frozen=True)
class Status(Message):
    """An FLS's state for the hub's live view and the metrics: what it is doing and what it has flown."""

    KIND: ClassVar[str] = "status"
    state: str
    correction_m: float
    moves: int
    distance_m: float


@dataclass(frozen=True)
class World(Message):
    """The true position of an FLS body: emulation only, stands in for physics (cameras measure from it). `flown`: the
    body has flown since it was launched, so at rest it rests where a flight left it, not at its dispatcher (a
    recording begun mid-show, a restarted hub's, takes such an FLS as landed: orchestrator.metrics)."""

    KIND: ClassVar[str] = "world"
    position: Vec3
    moving: bool
    flown: bool = False


@dataclass(frozen=True)
class Flight(Message):
    """A body's flight as it starts (emulation only): from `start` to `destination` along the trapezoidal profile of
    agent.body, from the wall-clock instant `started_unix_ns`. A remote emulated camera finds the FLS along it at any
    instant, as a camera sees it, instead of at the last sampled truth (on one host, or hosts with synchronised
    clocks). Published on `world/<fid>` in place of the flight's first `World` (readers take it as a moving `World` at
    `start`); the flight's last `World` ends it."""

    KIND: ClassVar[str] = "flight"
    start: Vec3
    destination: Vec3
    started_unix_ns: int


@dataclass(frozen=True)
class Control(Message):
    """A hub command to every FLS of the show: `deploy`, `start` or `stop`.

    `technique` names the localization technique (hc, isr, rsf); `rate_hz` is the dispatch rate per dispatcher, so an
    FLS launches `dispatch_index / rate_hz` seconds after it receives `deploy`.
    """

    KIND: ClassVar[str] = "control"
    cmd: str
    technique: str
    rate_hz: float


@dataclass(frozen=True)
class Fault(Message):
    """The hub's word on FLS `fid`: it failed (`failed`, `reason` "left": its liveliness token went away during the
    show, a lease running out included; "injected": a simulated failure), or it came back (`failed` false, "rejoined").
    A failed FLS lights nothing until it comes back (orchestrator.failures, orchestrator.metrics). Published by the hub
    (src -1) on `fault/<fid>`, so that recordings keep it."""

    KIND: ClassVar[str] = "fault"
    fid: int
    failed: bool
    reason: str


@dataclass(frozen=True)
class Takeover(Message):
    """The hub's word that reserve standby `standby` of swarm `sid` takes the role of the failed FLS `failed` (issue
    11): its target and its place in the swarm's FLS-tree (which every member's assignment holds already), and what
    only the role's own assignment says: its anchor (`anchor`, -1 if none, at `anchor_target`), the primaries anchored
    on it (`anchored`), its camera type and its landmarks. Every FLS whose assignment names `failed` adopts the change
    (agent.standby_takeover). Published by the hub (src -1) on `takeover/<failed>`.

    When swarm `sid` has no reserve left, a reserve of another swarm crosses over: then `members`, `member_targets`,
    `member_parents` and `swarm_anchor` give swarm `sid`'s FLS-tree as it stands with the standby in the failed FLS's
    slot (what the standby's old assignment cannot tell it); they are empty (-1) when the standby is of `sid`.

    `standby` -1 (a vacancy notice): `failed` held a reserve's slot, a leaf nobody needs to take; its swarm stops
    waiting for it (its slot no longer counts), and nothing else changes."""

    KIND: ClassVar[str] = "takeover"
    failed: int
    standby: int
    sid: int
    anchor: int
    anchor_target: Vec3 | None
    anchored: tuple[int, ...]
    camera: str
    members: tuple[int, ...] = ()
    member_targets: tuple[Vec3, ...] = ()
    member_parents: tuple[int, ...] = ()
    swarm_anchor: int = -1
    landmarks: tuple[int, ...] = ()  # the role's (rule "landmarks"), as planned
    landmark_targets: tuple[Vec3, ...] = ()


@dataclass(frozen=True)
class Assignment(Message):
    """One FLS's slice of the plan, the hub's answer to the query `plan/fls/<fid>`.

    Holds what the FLS needs and nothing more: its own target, its swarm's FLS-tree (members, their targets and
    parents, so tree-path sums and ground-truth relative poses need no further messages), its swarm-tree links, its
    camera type and where and when it is dispatched from.
    """

    KIND: ClassVar[str] = "assignment"
    fid: int
    sid: int
    target: Vec3
    dark: bool
    parent: int
    children: tuple[int, ...]
    anchor: int
    anchor_target: Vec3 | None
    anchored: tuple[int, ...]
    camera: str
    members: tuple[int, ...]
    member_targets: tuple[Vec3, ...]
    member_parents: tuple[int, ...]
    dispatcher: Vec3
    dispatch_index: int
    swarm_anchor: int = -1  # the anchor of this swarm's primary (whom a member may be asked to look for), -1: none
    landmarks: tuple[int, ...] = ()  # primary: FLSs of its ancestor swarms near its target, nearest first (rule
    landmark_targets: tuple[Vec3, ...] = ()  # "landmarks": it localizes against them when it cannot see its anchor)


@dataclass(frozen=True)
class Role(Assignment):
    """FLS `fid`'s assignment as it stands after takeovers (issue 11), with `vacant`: the members of its swarm whose
    slots no longer count (a failed FLS whose role a standby took sits in the standby's old slot; a reserve that
    crossed over left its slot), which its primary does not wait for. Two uses, one record: the hub puts it on
    `role/<fid>` when FLS `fid` joins or comes back after takeovers (it stands down to the slot its id holds now, a
    reserve's, and its mates learn the slot is held again), and an agent answers the queryable `held/<fid>` with it,
    so a restarted hub learns who holds which role (orchestrator.standby `StandbyPool.learn`)."""

    KIND: ClassVar[str] = "role"
    vacant: tuple[int, ...] = ()

    @classmethod
    def of(cls, a: Assignment, vacant: tuple[int, ...]) -> Role:
        """Assignment `a` with the vacant members of its swarm."""
        return cls(**_assignment_fields(a), vacant=vacant)

    def assignment(self) -> Assignment:
        """The plain assignment (what a core adopts)."""
        return Assignment(**_assignment_fields(self))


def _assignment_fields(a: Assignment) -> dict[str, Any]:
    return {f.name: getattr(a, f.name) for f in fields(Assignment)}


@dataclass(frozen=True)
class PlanMeta(Message):
    """The plan summary the hub serves on `plan/meta`."""

    KIND: ClassVar[str] = "plan_meta"
    show: str
    fls: int
    swarms: int
    digest: str
    technique: str
    # the show's sensing and behaviour, set once at the hub (agent.show_config validates them; flags may override)
    sensor: str = "none"  # sensor model of the emulated cameras: none, reference or model
    reference_mode: bool = False  # behave as the public reference implementation
    lens: str = "wide"  # the camera the sensor models (default at the hub: the plan's)
    seed: int = 0  # the show's seed; each FLS derives its own streams from it and its fid
    core_options: str = ""  # `--core NAME=VALUE` options of the FLS core, comma-separated (agent.config.with_options)
    sight_m: float = 0.0  # `--sight`: see nothing farther (0: the mode's default)
    anchor_sight_m: float = 0.0  # `--anchor-sight`: a primary sees its anchor within this (0: the mode's default)
    dr_rng: str = ""  # `--dr-rng`: dead-reckoning draws ("": the mode's default)


@dataclass(frozen=True)
class SwarmerMessage(Message):
    """SwarMer's one message (agent.swarmer, issue 9): `what` is one of `SWARMER_KINDS`, from an FLS of swarm `sid`
    to FLS `dest` (-1: not to one FLS) or swarm `dest_sid` (-1: any). `challenge` names the challenge (the thaw round
    for `thaw`), `range_m` is the challenger's range, `target` the sender's planned position, `vector` the move of a
    `merge`. Swarical's techniques never send it."""

    KIND: ClassVar[str] = "swarmer"
    what: str
    sid: int
    dest: int
    dest_sid: int
    challenge: int
    range_m: float
    target: Vec3
    vector: Vec3


@dataclass(frozen=True)
class SwarmerSids(Message):
    """The swarm ids of the FLSs one agent process hosts, `sids[i]` of `fids[i]` (`src`: the smallest of them), so
    that the hub can apply SwarMer's central thaw rule over the network (the simulator's hub reads the cores)."""

    KIND: ClassVar[str] = "swarmer_sids"
    fids: tuple[int, ...]
    sids: tuple[int, ...]


SWARMER_KINDS = ("init", "accept", "ack", "grant", "renew", "cancel", "fin", "waiting", "merge", "available", "thaw")

MESSAGE_TYPES: dict[str, type[Message]] = {
    cls.KIND: cls for cls in (Pose, Notify, RoundNotify, Follow, Status, World, Flight, Control, Fault, Takeover,
                               Assignment, Role, PlanMeta)
}
MESSAGE_TYPES.update({cls.KIND: cls for cls in (SwarmerMessage, SwarmerSids)})  # issue 9 (agent.swarmer)
NOTIFY_SCOPES = ("inter", "internal")
FAULT_REASONS = ("left", "injected", "rejoined")
CONTROL_COMMANDS = ("deploy", "start", "stop")


def _float_subclass(value: Any) -> float:
    """msgspec's hook for types it does not encode: float subclasses (numpy.float64) go as doubles, as msgpack does."""
    if isinstance(value, float):
        return float(value)
    raise TypeError(f"can not serialize {type(value).__name__!r} object")


# Fields added after schema version 5 that a message carries only when set: the payloads without them are those of
# before, byte for byte (the pinned streams), and a receiver of before ignores them.
OMITTED_WHEN_NONE: dict[type[Message], frozenset[str]] = {Pose: frozenset({"own_moves"})}

_ENCODER = msgspec.msgpack.Encoder(enc_hook=_float_subclass)
_DECODER = msgspec.msgpack.Decoder()
_FIELD_NAMES: dict[type[Message], tuple[str, ...]] = {cls: tuple(f.name for f in fields(cls))
                                                     for cls in MESSAGE_TYPES.values()}


def encode(message: Message, at_shift_s: float = 0.0) -> bytes:
    """Serialise a message to msgpack bytes; a Pose's `at` goes out `at_shift_s` later (a node's clock to the wall
    clock, without copying the message)."""
    body: dict[str, Any] = {"v": SCHEMA_VERSION, "k": message.KIND}
    omitted = OMITTED_WHEN_NONE.get(type(message), ())
    for name in _FIELD_NAMES[type(message)]:
        value = getattr(message, name)
        if value is not None or name not in omitted:
            body[name] = value
    if at_shift_s and body.get("at") is not None:
        body["at"] += at_shift_s
    return _ENCODER.encode(body)


def decode(payload: bytes | bytearray | memoryview) -> Message:
    """Parse and validate msgpack bytes into a message, or raise `ProtocolError` saying why not."""
    try:
        body = _DECODER.decode(bytes(payload))  # bytes(): a zenoh.ZBytes payload has no buffer interface
    except Exception as exc:  # bad bytes: msgspec.DecodeError
        raise ProtocolError(f"not msgpack: {exc.__class__.__name__}") from None
    if not isinstance(body, dict):
        raise ProtocolError("not a map")
    if not all(isinstance(key, str) for key in body):  # msgpack's strict_map_key refused these before
        raise ProtocolError("map keys must be strings")
    if body.get("v") != SCHEMA_VERSION:
        raise ProtocolError(f"schema version {body.get('v')!r}, expected {SCHEMA_VERSION}")
    cls = MESSAGE_TYPES.get(body.get("k"))  # type: ignore[arg-type]
    if cls is None:
        raise ProtocolError(f"unknown kind {body.get('k')!r}")
    values = {}
    for name, check in _FIELD_CHECKS[cls]:
        if name not in body:
            if name in OMITTED_WHEN_NONE.get(cls, ()):
                continue
            raise ProtocolError(f"{cls.KIND}: missing field {name!r}")
        values[name] = check(body[name])
    message = cls(**values)
    _check_semantics(message)
    return message


def _checker(kind: str, name: str, annotation: Any) -> Callable[[Any], Any]:
    """The validator of one field, from its annotation (a string, from `from __future__ import annotations`): made
    once per message kind, not worked out again for every message received."""
    spec = str(annotation)
    if spec.endswith(" | None"):
        check = _checker(kind, name, spec.removesuffix(" | None"))
        return lambda value: None if value is None else check(value)
    where = f"{kind}.{name}"
    if spec == "int":
        def check_int(value: Any) -> int:
            if not isinstance(value, int) or isinstance(value, bool) or not INT64_MIN <= value <= INT64_MAX:
                raise ProtocolError(f"{where}: expected a 64-bit integer")
            return value
        return check_int
    if spec == "float":
        def check_float(value: Any) -> float:
            if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
                raise ProtocolError(f"{where}: expected a finite number")
            return float(value)
        return check_float
    if spec in ("bool", "str"):
        expected, article = (bool, "a boolean") if spec == "bool" else (str, "a string")

        def check_type(value: Any) -> Any:
            if not isinstance(value, expected):
                raise ProtocolError(f"{where}: expected {article}")
            return value
        return check_type
    if spec == "Vec3":
        return lambda value: _vec3(where, value)
    if spec in ("tuple[int, ...]", "tuple[Vec3, ...]"):
        item = _checker(kind, name, "int") if spec == "tuple[int, ...]" else (lambda value: _vec3(where, value))
        what = "a list of integers" if spec == "tuple[int, ...]" else "a list of 3-vectors"

        def check_tuple(value: Any) -> tuple:
            if not isinstance(value, (list, tuple)):
                raise ProtocolError(f"{where}: expected {what}")
            return tuple(item(v) for v in value)
        return check_tuple
    raise TypeError(f"no validator for {where}: {annotation}")  # a programming error in this module


def _vec3(where: str, value: Any) -> Vec3:
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise ProtocolError(f"{where}: expected 3 numbers")
    out = []
    for v in value:
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
            raise ProtocolError(f"{where}: expected 3 finite numbers")
        out.append(float(v))
    return (out[0], out[1], out[2])


def _check_semantics(message: Message) -> None:
    """Rules a well-typed message must still obey."""
    if isinstance(message, Notify) and message.scope not in NOTIFY_SCOPES:
        raise ProtocolError(f"notify.scope: {message.scope!r}, expected one of {NOTIFY_SCOPES}")
    if isinstance(message, Fault) and message.reason not in FAULT_REASONS:
        raise ProtocolError(f"fault.reason: {message.reason!r}, expected one of {FAULT_REASONS}")
    if isinstance(message, Control) and message.cmd not in CONTROL_COMMANDS:
        raise ProtocolError(f"control.cmd: {message.cmd!r}, expected one of {CONTROL_COMMANDS}")
    if isinstance(message, Takeover) and message.failed == message.standby:
        raise ProtocolError("takeover: an FLS cannot take its own role")
    if isinstance(message, Takeover) and message.standby < 0 and message.members:
        raise ProtocolError("takeover: a vacancy notice (standby -1) carries no tree")
    if isinstance(message, SwarmerMessage) and message.what not in SWARMER_KINDS:
        raise ProtocolError(f"swarmer.what: {message.what!r}, expected one of {SWARMER_KINDS}")
    if isinstance(message, SwarmerSids) and (len(message.fids) != len(message.sids) or not message.fids
                                             or message.src != min(message.fids)):
        raise ProtocolError("swarmer_sids: fids and sids differ in length, are empty, or src is not the smallest fid")
    if isinstance(message, Pose) and len(message.sighted_fids) != len(message.sighted_vectors):
        raise ProtocolError("pose: sighted_fids and sighted_vectors differ in length")
    if isinstance(message, (Assignment, Takeover)):  # a takeover carries the same tree and landmarks (or none)
        n = len(message.members)
        if len(message.member_targets) != n or len(message.member_parents) != n:
            raise ProtocolError(f"{message.KIND}: members, member_targets and member_parents differ in length")
        if len(message.landmarks) != len(message.landmark_targets):
            raise ProtocolError(f"{message.KIND}: landmarks and landmark_targets differ in length")
    if isinstance(message, Assignment) and message.fid not in message.members:
        raise ProtocolError("assignment: fid is not among its swarm's members")
    if isinstance(message, Role) and not set(message.vacant) <= set(message.members) - {message.fid}:
        raise ProtocolError("role: a vacant member is not among its swarm's other members")


_FIELD_CHECKS: dict[type[Message], tuple[tuple[str, Callable[[Any], Any]], ...]] = {
    cls: tuple((f.name, _checker(cls.KIND, f.name, f.type)) for f in fields(cls)) for cls in MESSAGE_TYPES.values()}
