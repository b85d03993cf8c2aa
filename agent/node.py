"""The Zenoh host of one or many FLS cores in one process, over one shared session: the runtime kernel
(agent.runtime.kernel) on the wall clock with Zenoh as its transport.

Subscribers on only the keys its FLSs need (`subscription_keys`: the swarms it hosts, the notifies that can come from
other processes, the truth of FLSs its cameras may frame, control) hand every sample to an unbounded queue (Zenoh's
thread does nothing else); one loop thread drains it, decodes, routes by key to the local cores and lets the kernel fire
what is due and carry out the cores' actions: publishing, measuring a neighbour with the emulated camera, flying the
bodies (found along their flights at any instant; a `Flight` at each flight's start, which lets other processes' cameras
find the body along it, and a `World` where it rests). The hub's commands jump the queue, so a node that has fallen
behind still stops at once (the reference also gave STOP the highest priority). What the node publishes goes to remote
processes only (`Locality.REMOTE`) and reaches its own FLSs directly, as a message object, before anything else happens:
loopback through its own subscriber cost a decode per message and, with the callback thread fighting the loop for the
GIL, ~100 µs per `put`. (Not a bounded Zenoh FIFO channel either: the node's own puts would fill it, and a full channel
that only the loop drains blocks the loop's `put` forever.) Every message goes out with congestion control BLOCK (loss
here would be silent) and its publish time as an 8-byte attachment, so the recorder can log when it was sent. Everything
that cannot be decoded, or whose key disagrees with its content, is counted by reason and dropped.
"""

from __future__ import annotations

import contextlib
import math
import queue
import threading
import time
from collections import Counter, deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace
from typing import Protocol

import numpy as np

from agent import keys
from agent.body import Body, DrawSource
from agent.camera_emulation import EmulatedCamera
from agent.core import FlsCore
from agent.core.pose_delivery import warm_up
from agent.envelope import MOVE_REFUSED, Envelope, envelope_for
from agent.events import Action, Event
from agent.protocol import (
    Assignment,
    Control,
    Flight,
    Follow,
    Message,
    Notify,
    Pose,
    ProtocolError,
    Role,
    SwarmerMessage,
    Takeover,
    World,
    decode,
    encode,
)
from agent.receive_loss import DROPPED as LOSS_DROPPED
from agent.receive_loss import ReceiveLoss
from agent.runtime.kernel import FlightLogWriter, Kernel, lateness_ms
from agent.swarmer.network import SwarmerPlug
from agent.tree_poses import SwarmTree, SwarmTrees
from agent.wire import publish_time_attachment

IDLE_POLL_S = 0.05
REANNOUNCE_S = 1.0  # a node re-announces its resting bodies at most this often when FLSs elsewhere (re-)join
_WAKE = ("", b"")  # put by `stop()` to wake a loop blocked on the inbox
DRAIN_BATCH = 1000  # samples (or due timers) handled before the hub's commands get their turn again
INVALID_ROLE = "invalid role"  # a `Role` whose tree is no tree
LATENESS_SAMPLES = 100_000  # the most recent timer firings kept for the lateness figures


class Core(Protocol):
    """What the node needs of an FLS core (agent.core.FlsCore)."""

    config: object

    def handle(self, event: Event) -> list[Action]: ...


CoreFactory = Callable[[Assignment, str, SwarmTrees], Core]  # (assignment, technique, the node's trees) -> core


@dataclass
class NodeCounts:
    """What a node did, reported at exit so tests can compare it with the recording and benchmarks can tell whether
    it kept real time (how late its timers fired: a node that cannot keep up falls ever further behind)."""

    sent: Counter[str] = field(default_factory=Counter)      # by message kind
    received: Counter[str] = field(default_factory=Counter)  # by kind: valid samples from other processes
    dropped: Counter[str] = field(default_factory=Counter)   # by reason
    lateness_s: deque[float] = field(default_factory=lambda: deque(maxlen=LATENESS_SAMPLES))
    received_bytes: int = 0  # payload bytes of every sample from other processes, valid or not

    def as_dict(self) -> dict[str, object]:
        return {"sent": sum(self.sent.values()), "sent_by_kind": dict(self.sent),
                "received": sum(self.received.values()), "received_bytes": self.received_bytes,
                "dropped": sum(self.dropped.values()),
                "dropped_by_reason": dict(self.dropped),
                "timer_lateness_ms": lateness_ms(self.lateness_s)}


def subscription_keys(show: str, assignments: list[Assignment]) -> list[str]:
    """What a process hosting `assignments` must hear, and nothing more, so the traffic into it grows with what it
    hosts, not with the show: control; everything of each swarm it hosts (poses, FOLLOWs); the notifies that can come
    from another process (to a primary from its anchor, to an anchor from a primary it anchors, to a child whose parent
    is elsewhere); and the truth of every FLS its cameras may frame that it does not host (swarm-mates, a primary's
    anchor and landmarks, the anchor a member may be asked to look for)."""
    hosted = {a.fid for a in assignments}
    out = [f"{keys.show_prefix(show)}/control/*"]
    out += [keys.swarm_everything(show, sid) for sid in sorted({a.sid for a in assignments})]
    out += [keys.notify(show, a.fid) for a in sorted(assignments, key=lambda a: a.fid)
            if a.parent < 0 or a.anchored or a.parent not in hosted]
    framed: set[int] = set()
    for a in assignments:
        framed.update(a.members)
        framed.update(f for f in (a.anchor, a.swarm_anchor) if f >= 0)
        framed.update(a.landmarks)
    out += [keys.world(show, fid) for fid in sorted(framed - hosted)]
    # the hub's word that a standby takes a role, and on an FLS's role as it stands after takeovers (issue 11)
    return [*out, f"{keys.show_prefix(show)}/takeover/*", keys.role(show, "*")]


def hosted_by_swarm(assignments: dict[int, Assignment]) -> dict[int, list[int]]:
    """The hosted FLSs of each swarm (who hears a swarm's broadcasts here)."""
    out: dict[int, list[int]] = {}
    for fid, a in assignments.items():
        out.setdefault(a.sid, []).append(fid)
    return out


class FlsNode:
    """Runs the FLSs whose assignments it was given until the hub publishes `control/stop` (or `stop()` is called).

    `session` is an open Zenoh session the node does not own. The camera's per-FLS generators and `draws` (dead
    reckoning, agent.body) are the only sources of randomness, seeded by the caller. `fls_count`: the show's size
    (default: enough for every FLS the assignments name); `flight_log`: where to log every core input
    (agent.runtime.flight_log).
    """

    def __init__(self, session, show: str, assignments: Iterable[Assignment], core_factory: CoreFactory,
                 camera: EmulatedCamera, draws: DrawSource, clock: Callable[[], float] = time.monotonic,
                 fls_count: int | None = None, flight_log: FlightLogWriter | None = None,
                 envelope: Envelope | None = None, loss: ReceiveLoss | None = None,
                 swarmer: SwarmerPlug | None = None) -> None:
        import zenoh

        self._zenoh = zenoh
        self._session = session
        self._show = show
        self._clock = clock
        self._t0 = clock()
        self._unix_minus_now = time.time()  # a Pose's `at` is unix time on the wire, the cores' clock here
        self._core_factory = core_factory
        self._assignments = {a.fid: a for a in assignments}
        n = fls_count if fls_count is not None else 1 + max(
            (max((a.fid, a.anchor, *a.members, *a.anchored)) for a in self._assignments.values()), default=-1)
        self.counts = NodeCounts()
        self._flight_log = flight_log
        self.kernel = Kernel(n, self.now, camera, flight_log=flight_log, lateness=self.counts.lateness_s)
        self.kernel.transport = self
        for a in self._assignments.values():
            self.kernel.host(a.fid, Body(a.fid, a.dispatcher, draws, interpolate=True), a.camera)
        self._trees = SwarmTrees()
        self._swarm_members = hosted_by_swarm(self._assignments)
        # [envelope hook, issue 10] the safety envelope of the FLSs hosted here (agent/envelope.py)
        self._envelope = envelope or envelope_for(self._assignments.values())
        self.kernel.move_guard = self._guard_move
        self._loss = loss  # [loss hook, issue 11] `agent --loss P` (agent/receive_loss.py)
        self._swarmer = swarmer  # [swarmer hook, issue 9] its subscriptions, receivers and swarm-id reports
        self._deployed = False
        self._stop = threading.Event()
        self._subscribers: list = []
        self._subscribed: list[str] = []
        self._peers = None  # the liveliness subscriber that tells when an FLS elsewhere (re-)joins
        self._held = None  # the queryable that tells a restarted hub what each hosted FLS holds (issue 11)
        self._hosted = {str(fid) for fid in self._assignments}
        self._reannounce = False
        self._reannounced_at = -math.inf
        self._inbox: queue.SimpleQueue[tuple[str, bytes]] = queue.SimpleQueue()
        self._commands: queue.SimpleQueue[tuple[str, bytes]] = queue.SimpleQueue()
        self._control_prefix = keys.control(show, "")
        # Published here for FLSs of this node: handed over before anything else happens (before the next sample or
        # due timer), as the simulator's 1 ms bus delivers before later timers. (A heap entry at the send time let
        # timers due just before it go first under load: members then localized against a primary that had already
        # sent its FOLLOW and moved, and split swarms diverged.)
        self._local: deque[tuple[list[int], Message]] = deque()
        self._flight_seq: dict[int, int] = {}  # per FLS: its Flight messages' sequence
        self._tokens: list = []
        self._publishers: dict[str, object] = {}  # one declared publisher per key put on (half a put's cost)

    # ---- lifecycle --------------------------------------------------------------------------------------------
    def start(self) -> None:
        """Subscribe, announce every hosted FLS (liveliness) and publish where each body stands; first the compiled
        loops are loaded, so that the show's first poses do not wait for them."""
        warm_up()
        self._subscribed = (self._swarmer.subscriptions(self._show) if self._swarmer is not None
                            else subscription_keys(self._show, list(self._assignments.values())))
        self._subscribers = [self._session.declare_subscriber(key, self._on_sample) for key in self._subscribed]
        # (before the tokens: a hub that sees them may ask at once what the FLSs hold, and send them their Role)
        self._held = self._session.declare_queryable(keys.held(self._show, "*"), self._on_held_query)
        liveliness = self._session.liveliness()
        self._tokens = [liveliness.declare_token(keys.alive(self._show, fid)) for fid in self._assignments]
        self._peers = liveliness.declare_subscriber(keys.alive(self._show, "*"), self._on_peer)
        for fid in self._assignments:
            self.kernel.announce(fid, self.now())

    def _on_peer(self, sample) -> None:
        """Zenoh's thread: an FLS elsewhere (re-)joined, e.g. across a repaired link. What it (and a recorder beside
        it) heard of my bodies may be stale: the truth of a resting body goes out only when it moves, and whatever
        went out while the link was cut was lost. So my resting bodies announce themselves again (`run`)."""
        if sample.kind == self._zenoh.SampleKind.PUT and str(sample.key_expr).rpartition("/")[2] not in self._hosted:
            self._reannounce = True
            self._inbox.put(_WAKE)

    def run(self, duration_s: float | None = None) -> None:
        """Loop until stopped (by the hub, `stop()`, or after `duration_s` seconds if given)."""
        end = None if duration_s is None else self.now() + duration_s
        while not self._stop.is_set():
            now = self.now()
            if end is not None and now >= end:
                break
            while not self._commands.empty():
                self._on_payload(*self._commands.get_nowait())
            if self._reannounce and now >= self._reannounced_at + REANNOUNCE_S:  # [fault hook, issue 11]
                self._reannounce, self._reannounced_at = False, now  # a peer came (back): my resting bodies' truth
                for fid in self._assignments:
                    if not self.kernel.bodies[fid].moving:
                        self.kernel.announce(fid, now)
            due = self.kernel.next_due()
            wait = IDLE_POLL_S if due is None else min(IDLE_POLL_S, max(0.0, due - now))
            if self._local:
                wait = 0.0
            with contextlib.suppress(queue.Empty):
                item = self._inbox.get(timeout=wait)
                if item is not _WAKE:
                    self._on_payload(*item)
            self._deliver_local()
            for _ in range(DRAIN_BATCH):  # what is already there, then the timers, then the commands again
                try:
                    item = self._inbox.get_nowait()
                except queue.Empty:
                    break
                if item is not _WAKE:
                    self._on_payload(*item)
                    self._deliver_local()
            for _ in range(DRAIN_BATCH):
                if not self.kernel.run_due(1):
                    break
                self._deliver_local()
            if self._swarmer is not None and (report := self._swarmer.report(self.now())) is not None:
                self._put(report)  # [swarmer hook, issue 9] for the hub's thaw rule
        self._count_the_rest()

    def _count_the_rest(self) -> None:
        """The stop jumps the queue, so samples that arrived before it may still wait in the inbox: count them
        (received, or dropped by reason) without acting on them, so the report tells what reached the process."""
        for _ in range(100 * DRAIN_BATCH):
            try:
                item = self._inbox.get_nowait()
            except queue.Empty:
                return
            if item is not _WAKE:
                self._on_payload(*item, act=False)

    def stop(self) -> None:
        """End `run` at its next turn; safe from a signal handler. The wake-up item matters: CPython 3.11's
        `SimpleQueue.get(timeout)`, interrupted by a signal near the end of its timeout, goes on with a negative
        timeout, which means "wait for ever", so without a `put` an idle node would never see the stop (seen in CI)."""
        self._stop.set()
        self._inbox.put(_WAKE)  # SimpleQueue.put is reentrant: fine inside a signal handler

    def close(self) -> None:
        """Undeclare the subscriber and tokens (the hub sees every FLS leave) and close the flight log; the session
        stays the caller's."""
        if self._flight_log is not None:
            self._flight_log.close()
            self._flight_log = None
        for token in self._tokens:
            token.undeclare()
        self._tokens = []
        for subscriber in self._subscribers:
            subscriber.undeclare()
        self._subscribers = []
        if self._peers is not None:
            self._peers.undeclare()
            self._peers = None
        if self._held is not None:
            self._held.undeclare()
            self._held = None
        for publisher in self._publishers.values():
            publisher.undeclare()
        self._publishers = {}

    @property
    def stopped(self) -> bool:
        return self._stop.is_set()

    def now(self) -> float:
        """Seconds since the node started (the cores' `now`)."""
        return self._clock() - self._t0

    # ---- receiving --------------------------------------------------------------------------------------------
    def _on_sample(self, sample) -> None:
        """Zenoh's thread: hand the sample over and return at once (hub commands jump the queue)."""
        key = str(sample.key_expr)
        (self._commands if key.startswith(self._control_prefix) else self._inbox).put((key, sample.payload.to_bytes()))

    def _on_payload(self, key: str, payload: bytes, act: bool = True) -> None:
        """Decode, check and count one sample, then (if `act`) hand it to whom it concerns."""
        self.counts.received_bytes += len(payload)
        try:
            message = decode(payload)
        except ProtocolError:
            self.counts.dropped["undecodable"] += 1
            return
        if not keys.is_published_on(self._show, key, message):
            self.counts.dropped["key mismatch"] += 1
            return
        # [envelope hook, issue 10] a message that would fling an FLS away is counted by reason and dropped
        movers = self._swarm_members.get(message.sid, ()) if isinstance(message, Follow) else ()
        reason = self._envelope.judge(message, (self.kernel.bodies[f].position_at(self.now()) for f in movers
                                                if f != message.src))
        if reason is not None:
            self.counts.dropped[reason] += 1
            return
        self.counts.received[message.KIND] += 1
        if act:
            if isinstance(message, Pose) and message.at is not None:
                message = replace(message, at=message.at - self._unix_minus_now)
            self._route(message)

    def _route(self, message: Message) -> None:
        """Hand a valid message from another process to whom it concerns here."""
        if isinstance(message, World):
            if self.kernel.bodies[message.src] is None:
                self.kernel.camera.observe(message.src, np.array(message.position))
        elif isinstance(message, Flight):
            if self.kernel.bodies[message.src] is None:
                self.kernel.camera.observe_flight(message.src, np.array(message.start), np.array(message.destination),
                                                  message.started_unix_ns * 1e-9)
        elif isinstance(message, Control):
            self._on_control(message)
        elif isinstance(message, Takeover):
            self._on_takeover(message)
        elif isinstance(message, Role):
            self._on_role(message)
        else:
            fids = self._lossy(message, self._receivers(message))
            if fids:
                self.kernel.deliver(fids, message)

    def _receivers(self, message: Message) -> list[int]:
        if isinstance(message, Pose | Follow):
            return [f for f in self._swarm_members.get(message.sid, ()) if f != message.src]
        if isinstance(message, Notify) and message.dest in self._assignments:
            return [message.dest]
        if isinstance(message, SwarmerMessage) and self._swarmer is not None:
            return self._swarmer.receivers(message)
        return []

    def _lossy(self, message: Message, fids: list[int]) -> list[int]:
        """[loss hook, issue 11] The receivers an injected loss spares (`agent --loss P`, agent/receive_loss.py)."""
        if self._loss is None or not fids:
            return fids
        kept = self._loss.keep(message, fids)
        if len(kept) < len(fids):
            self.counts.dropped[LOSS_DROPPED] += len(fids) - len(kept)
        return kept

    def _deliver_local(self) -> None:
        """Hand what this node's FLSs published to its other FLSs (and what that makes them publish, in turn)."""
        local = self._local
        for _ in range(10 * DRAIN_BATCH):
            if not local:
                return
            fids, message = local.popleft()
            self.kernel.deliver(fids, message)

    def _on_control(self, message: Control) -> None:
        if message.cmd == "stop":
            self._stop.set()
            return
        if message.cmd != "deploy":
            return
        if self._deployed:  # a repeated deploy (a restarted hub) changes nothing, but its recorder has heard nothing of
            self._reannounce = True  # my resting bodies: they announce themselves again (`run`)
            return
        self._deployed = True
        rate = message.rate_hz if message.rate_hz > 0 else float("inf")
        now = self.now()
        for fid, a in self._assignments.items():
            core = self._core_factory(a, message.technique, self._trees)
            if self._flight_log is not None:
                self._flight_log.header(a, core.config)
            self.kernel.add_core(fid, core, now + a.dispatch_index / rate)

    def _on_takeover(self, message: Takeover) -> None:
        """[standby hook, issue 11] A standby takes a failed FLS's role (agent.standby_takeover): the hosted FLSs whose
        assignment names it adopt the change, a hosted standby points its camera as the role needs, and what the new
        assignments must hear (a primary's notifies, its anchor's truth) is subscribed to."""
        hosted = [f for f in self._assignments if self.kernel.cores[f] is not None]
        self.kernel.deliver(hosted, message)
        for fid in hosted:
            self._assignments[fid] = self.kernel.cores[fid].assignment
        if message.standby in self._assignments:
            self.kernel.camera_types[message.standby] = message.camera
        self._regroup()

    def _on_role(self, message: Role) -> None:
        """[standby hook, issue 11] The hub's word on a hosted FLS's role as it stands after takeovers
        (orchestrator.standby_roles): its core adopts it (one not deployed yet is made with it), and what it must hear
        now is subscribed to."""
        fid = message.fid
        if fid not in self._assignments:
            return
        try:  # well-formed, but a tree no core can fly by (a cycle, no primary): counted and dropped
            SwarmTree(message.members, message.member_parents, np.array(message.member_targets))
        except (ValueError, IndexError):
            self.counts.dropped[INVALID_ROLE] += 1
            return
        self._assignments[fid] = message
        if self.kernel.cores[fid] is not None:
            self.kernel.deliver([fid], message)
        self.kernel.camera_types[fid] = message.camera
        self._regroup()

    def _on_held_query(self, query) -> None:
        """Zenoh's thread: a restarted hub asks what every FLS holds (`held/*`): one `Role` per hosted FLS, as its
        core has it (or as it will be deployed). A snapshot: a takeover landing meanwhile is the hub's own news."""
        for fid, a in list(self._assignments.items()):
            core = self.kernel.cores[fid]
            role = core.role() if isinstance(core, FlsCore) else a if isinstance(a, Role) else Role.of(a, ())
            query.reply(keys.held(self._show, fid), encode(role))

    def _regroup(self) -> None:
        """Who hears what here after a hosted FLS's assignment changed (a reserve of another swarm may have crossed
        over): the swarms' hosted members, and the keys the new assignments need."""
        self._swarm_members = hosted_by_swarm(self._assignments)
        heard = set(self._subscribed)
        for key in subscription_keys(self._show, list(self._assignments.values())):
            if key not in heard:
                self._subscribed.append(key)
                self._subscribers.append(self._session.declare_subscriber(key, self._on_sample))

    def _guard_move(self, fid: int, vector: np.ndarray, now: float) -> np.ndarray:
        """[envelope hook, issue 10] No move ends outside the show's box plus margin, whatever led the core to it: such
        a move is counted and not flown (the FLS stays where it is)."""
        if self._envelope.judge_destination(np.asarray(self.kernel.bodies[fid].position_at(now)), vector) is None:
            return vector
        self.counts.dropped[MOVE_REFUSED] += 1
        return np.zeros(3)

    # ---- the kernel's transport -----------------------------------------------------------------------------------
    def send(self, fid: int, message: Message, now: float) -> None:
        """To the other processes through Zenoh, and to this node's own FLSs directly (a kernel entry due now)."""
        self._put(message)
        fids = self._lossy(message, self._receivers(message))
        if fids:
            self._local.append((fids, message))

    def truth(self, message: World, now: float) -> None:
        self._put(message)

    def flight(self, truth: World, start: tuple[float, float, float], destination: tuple[float, float, float],
               now: float) -> None:
        """Other processes' cameras find the FLS along its flight from this (their `EmulatedCamera.known`), and every
        reader where it rests once the flight's time (agent.body's profile) is over. It stands for the `World`s at
        the flight's start and at its end, which are not sent (`landed`): two puts fewer per move, two thirds of the
        `world/` traffic there was (docs/BENCHMARKS.md)."""
        fid = truth.src
        seq = self._flight_seq[fid] = self._flight_seq.get(fid, 0) + 1
        self._put(Flight(fid, seq, start, destination, time.time_ns()))

    def landed(self, truth: World, now: float) -> None:
        """Not sent: the flight's `Flight` said where and when it ends."""

    def _put(self, message: Message) -> None:
        key = keys.key_for(self._show, message)
        publisher = self._publishers.get(key)
        if publisher is None:
            publisher = self._publishers[key] = self._session.declare_publisher(
                key, congestion_control=self._zenoh.CongestionControl.BLOCK,
                allowed_destination=self._zenoh.Locality.REMOTE)
        publisher.put(encode(message, at_shift_s=self._unix_minus_now), attachment=publish_time_attachment())
        self.counts.sent[message.KIND] += 1
