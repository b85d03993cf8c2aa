"""The Zenoh host of one or many FLS cores in one process, over one shared session.

One wildcard subscriber on `swarical/<show>/**` hands every sample to an unbounded queue (Zenoh's thread does nothing
else); one loop thread drains it, decodes, routes by key to the local cores, fires timers and carries out the cores'
actions: publishing, measuring a neighbour with the emulated camera, flying the real-time body. The hub's commands
jump the queue, so a node that has fallen behind still stops at once (the reference also gave STOP the highest
priority). What the node publishes goes to remote processes only (`Locality.REMOTE`) and reaches its own FLSs
directly, as a message object: loopback through its own subscriber cost a decode per message and, with the callback
thread fighting the loop for the GIL, ~100 µs per `put`. (Not a bounded Zenoh FIFO channel either: the node's own
puts would fill it, and a full channel that only the loop drains blocks the loop's `put` forever.) Every message goes
out with congestion control BLOCK (loss here would be silent) and its publish time as an 8-byte attachment, so the
recorder can log when it was sent. Everything that cannot be decoded, or whose key disagrees with its content, is
counted by reason and dropped.
"""

from __future__ import annotations

import contextlib
import heapq
import itertools
import queue
import threading
import time
from collections import Counter, deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from agent import keys
from agent.body import DrawSource
from agent.camera_emulation import EmulatedCamera
from agent.events import (
    Action,
    Event,
    Measure,
    MeasureBatch,
    Measured,
    MeasuredBatch,
    MessageReceived,
    Move,
    MoveFinished,
    Publish,
    Started,
    StartTimer,
    TimerFired,
)
from agent.protocol import (
    Assignment,
    Control,
    Follow,
    Message,
    Notify,
    Pose,
    ProtocolError,
    World,
    decode,
    encode,
)
from agent.realtime_body import WORLD_PERIOD_S, RealtimeBody
from agent.wire import publish_time_attachment

IDLE_POLL_S = 0.05
_WAKE = ("", b"")  # put by `stop()` to wake a loop blocked on the inbox
DRAIN_BATCH = 1000  # samples (or due timers) handled before the hub's commands get their turn again
LATENESS_SAMPLES = 100_000  # the most recent timer firings kept for the lateness figures


class Core(Protocol):
    """What the node needs of an FLS core (agent.core.FlsCore)."""

    def handle(self, event: Event) -> list[Action]: ...


CoreFactory = Callable[[Assignment, str], Core]  # (assignment, technique) -> core


@dataclass
class NodeCounts:
    """What a node did, reported at exit so tests can compare it with the recording and benchmarks can tell whether
    it kept real time (how late its timers fired: a node that cannot keep up falls ever further behind)."""

    sent: Counter[str] = field(default_factory=Counter)      # by message kind
    received: Counter[str] = field(default_factory=Counter)  # by kind: valid samples from other processes
    dropped: Counter[str] = field(default_factory=Counter)   # by reason
    lateness_s: deque[float] = field(default_factory=lambda: deque(maxlen=LATENESS_SAMPLES))

    def as_dict(self) -> dict[str, object]:
        late = np.array(self.lateness_s) if self.lateness_s else np.zeros(1)
        return {"sent": sum(self.sent.values()), "sent_by_kind": dict(self.sent),
                "received": sum(self.received.values()), "dropped": sum(self.dropped.values()),
                "dropped_by_reason": dict(self.dropped),
                "timer_lateness_ms": {"p50": round(float(np.percentile(late, 50)) * 1e3, 2),
                                      "p99": round(float(np.percentile(late, 99)) * 1e3, 2),
                                      "max": round(float(late.max()) * 1e3, 2)}}


@dataclass
class _Fls:
    assignment: Assignment
    body: RealtimeBody
    core: Core | None = None
    world_seq: int = 0
    timer_generation: dict[str, int] = field(default_factory=dict)


class FlsNode:
    """Runs the FLSs whose assignments it was given until the hub publishes `control/stop` (or `stop()` is called).

    `session` is an open Zenoh session the node does not own. The camera's per-FLS generators and `draws` (dead
    reckoning, agent.body) are the only sources of randomness, seeded by the caller.
    """

    def __init__(self, session, show: str, assignments: Iterable[Assignment], core_factory: CoreFactory,
                 camera: EmulatedCamera, draws: DrawSource,
                 clock: Callable[[], float] = time.monotonic) -> None:
        import zenoh

        self._zenoh = zenoh
        self._session = session
        self._show = show
        self._clock = clock
        self._t0 = clock()
        self._camera = camera
        self._core_factory = core_factory
        self._fls: dict[int, _Fls] = {}
        for a in assignments:
            self._fls[a.fid] = _Fls(a, RealtimeBody(a.fid, np.array(a.dispatcher, dtype=float), draws))
        self._swarm_members: dict[int, list[int]] = {}
        for fid, f in self._fls.items():
            self._swarm_members.setdefault(f.assignment.sid, []).append(fid)
        self.counts = NodeCounts()
        self._timers: list[tuple[float, int, int, str, int]] = []  # (due, tiebreak, fid, name, generation)
        self._tiebreak = itertools.count()
        self._deployed = False
        self._stop = threading.Event()
        self._subscriber = None
        self._inbox: queue.SimpleQueue[tuple[str, bytes]] = queue.SimpleQueue()
        self._commands: queue.SimpleQueue[tuple[str, bytes]] = queue.SimpleQueue()
        self._local: deque[Message] = deque()  # published here, for the FLSs of this node
        self._control_prefix = keys.control(show, "")
        self._tokens: list = []

    # ---- lifecycle --------------------------------------------------------------------------------------------
    def start(self) -> None:
        """Subscribe, announce every hosted FLS (liveliness) and publish where each body stands."""
        self._subscriber = self._session.declare_subscriber(keys.everything(self._show), self._on_sample)
        liveliness = self._session.liveliness()
        self._tokens = [liveliness.declare_token(keys.alive(self._show, fid)) for fid in self._fls]
        for fid in self._fls:
            self._publish_world(fid)

    def run(self, duration_s: float | None = None) -> None:
        """Loop until stopped (by the hub, `stop()`, or after `duration_s` seconds if given)."""
        end = None if duration_s is None else self.now() + duration_s
        while not self._stop.is_set():
            now = self.now()
            if end is not None and now >= end:
                break
            while not self._commands.empty():
                self._on_payload(*self._commands.get_nowait())
            wait = IDLE_POLL_S if not self._timers else min(IDLE_POLL_S, max(0.0, self._timers[0][0] - now))
            if self._local:
                wait = 0.0
            with contextlib.suppress(queue.Empty):
                item = self._inbox.get(timeout=wait)
                if item is not _WAKE:
                    self._on_payload(*item)
            for _ in range(DRAIN_BATCH):
                if not self._local:
                    break
                self._route(self._local.popleft())
            for _ in range(DRAIN_BATCH):  # what is already there, then the timers, then the commands again
                try:
                    item = self._inbox.get_nowait()
                except queue.Empty:
                    break
                if item is not _WAKE:
                    self._on_payload(*item)
            self._fire_due_timers()

    def stop(self) -> None:
        """End `run` at its next turn; safe from a signal handler. The wake-up item matters: CPython 3.11's
        `SimpleQueue.get(timeout)`, interrupted by a signal near the end of its timeout, goes on with a negative
        timeout, which means "wait for ever", so without a `put` an idle node would never see the stop (seen in CI)."""
        self._stop.set()
        self._inbox.put(_WAKE)  # SimpleQueue.put is reentrant: fine inside a signal handler

    def close(self) -> None:
        """Undeclare the subscriber and tokens (the hub sees every FLS leave); the session stays the caller's."""
        for token in self._tokens:
            token.undeclare()
        self._tokens = []
        if self._subscriber is not None:
            self._subscriber.undeclare()
            self._subscriber = None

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

    def _on_payload(self, key: str, payload: bytes) -> None:
        try:
            message = decode(payload)
        except ProtocolError:
            self.counts.dropped["undecodable"] += 1
            return
        if not keys.is_published_on(self._show, key, message):
            self.counts.dropped["key mismatch"] += 1
            return
        self.counts.received[message.KIND] += 1
        self._route(message)

    def _route(self, message: Message) -> None:
        """Hand a valid message to whom it concerns here (remote, or published by an FLS of this node)."""
        if isinstance(message, World):
            if message.src not in self._fls:
                self._camera.observe(message.src, np.array(message.position))
        elif isinstance(message, Control):
            self._on_control(message)
        elif isinstance(message, Pose | Follow):
            for fid in self._swarm_members.get(message.sid, ()):
                if fid != message.src:
                    self._deliver(fid, MessageReceived(self.now(), message))
        elif isinstance(message, Notify) and message.dest in self._fls:
            self._deliver(message.dest, MessageReceived(self.now(), message))

    def _on_control(self, message: Control) -> None:
        if message.cmd == "stop":
            self._stop.set()
            return
        if message.cmd != "deploy" or self._deployed:
            return  # a repeated deploy (e.g. from a restarted hub) changes nothing
        self._deployed = True
        rate = message.rate_hz if message.rate_hz > 0 else float("inf")
        now = self.now()
        for fid, f in self._fls.items():
            f.core = self._core_factory(f.assignment, message.technique)
            self._arm(fid, "\0started", now + f.assignment.dispatch_index / rate)

    # ---- acting -----------------------------------------------------------------------------------------------
    def _deliver(self, fid: int, event: Event) -> None:
        """Feed one event to one core and carry out its actions (measurements answer at once, in order)."""
        f = self._fls[fid]
        if f.core is None:
            return  # not deployed yet: messages before deploy mean nothing to it
        pending = [event]
        while pending:
            actions = f.core.handle(pending.pop(0))
            for action in actions:
                follow_up = self._act(fid, f, action)
                if follow_up is not None:
                    pending.append(follow_up)

    def _act(self, fid: int, f: _Fls, action: Action) -> Event | None:
        if isinstance(action, Publish):
            self._publish(action.message)
        elif isinstance(action, MeasureBatch):
            return MeasuredBatch(self.now(), action.targets, self._measure(fid, action.targets))
        elif isinstance(action, Measure):
            vector = self._measure(fid, (action.target,))[0]
            return Measured(self.now(), action.target, None if np.isnan(vector).any() else vector)
        elif isinstance(action, Move):
            flight_s = f.body.start_move(np.asarray(action.vector, dtype=float), self._clock())
            self._publish_world(fid)
            self._arm(fid, "\0moved", self.now() + flight_s)
            self._arm(fid, "\0world", self.now() + min(WORLD_PERIOD_S, flight_s))
        elif isinstance(action, StartTimer):
            self._arm(fid, action.name, self.now() + action.delay)
        return None

    def _measure(self, fid: int, targets: tuple[int, ...]) -> np.ndarray:
        """One camera frame of FLS `fid`: (n, 3) measured vectors to `targets`, NaN rows for those not seen."""
        now = self._clock()
        truth = np.full((len(targets), 3), np.nan)
        for k, target in enumerate(targets):
            local = self._fls.get(target)
            position = local.body.position(now) if local is not None else self._camera.known(target)
            if position is not None:
                truth[k] = position
        own = self._fls[fid]
        return self._camera.measure(fid, own.body.position(now), truth, own.assignment.camera)

    def _publish(self, message: Message) -> None:
        """To the other processes through Zenoh, and to this node's own FLSs directly (after the current event)."""
        self._session.put(keys.key_for(self._show, message), encode(message),
                          congestion_control=self._zenoh.CongestionControl.BLOCK,
                          attachment=publish_time_attachment(), allowed_destination=self._zenoh.Locality.REMOTE)
        self.counts.sent[message.KIND] += 1
        if not isinstance(message, World):
            self._local.append(message)

    def _publish_world(self, fid: int) -> None:
        f = self._fls[fid]
        f.world_seq += 1
        now = self._clock()
        position = f.body.position(now)
        self._publish(World(src=fid, seq=f.world_seq, position=(float(position[0]), float(position[1]),
                                                                 float(position[2])), moving=f.body.moving()))

    # ---- timers -----------------------------------------------------------------------------------------------
    def _arm(self, fid: int, name: str, due: float) -> None:
        """Arm (or re-arm: a timer of the same name is replaced) a timer at node time `due`."""
        f = self._fls[fid]
        generation = f.timer_generation.get(name, 0) + 1
        f.timer_generation[name] = generation
        heapq.heappush(self._timers, (due, next(self._tiebreak), fid, name, generation))

    def _cancel(self, fid: int, name: str) -> None:
        generations = self._fls[fid].timer_generation
        generations[name] = generations.get(name, 0) + 1

    def _fire_due_timers(self) -> None:
        now = self.now()
        for _ in range(DRAIN_BATCH):
            if not self._timers or self._timers[0][0] > now or self._stop.is_set():
                break
            due, _tb, fid, name, generation = heapq.heappop(self._timers)
            f = self._fls[fid]
            if f.timer_generation.get(name) != generation:
                continue  # replaced by a later StartTimer of the same name
            self.counts.lateness_s.append(self.now() - due)
            if name == "\0started":
                self._deliver(fid, Started(self.now()))
            elif name == "\0moved":
                f.body.finish_move()
                self._publish_world(fid)
                self._cancel(fid, "\0world")
                self._deliver(fid, MoveFinished(self.now()))
            elif name == "\0world":
                self._publish_world(fid)
                self._arm(fid, "\0world", self.now() + WORLD_PERIOD_S)
            else:
                self._deliver(fid, TimerFired(self.now(), name))
