"""The one runtime kernel: it hosts FLS cores and carries out what they ask, for the simulator and the Zenoh node alike.

A core is sans-IO (agent.core); the kernel gives it a world: a body per FLS (agent.body: dead reckoning, flight
time), the emulated camera (agent.camera_emulation: truth plus the sensor model, each observer drawing from its own
stream), timers, and a `Transport` for what it publishes. Everything that happens later is one entry in one heap
ordered by (due time, insertion order): timers, flight ends, starts and the in-process bus's deliveries. Runtimes
differ only in

- the clock: virtual (`run_virtual` jumps from entry to entry; the simulator) or wall (`run_due` fires what is due;
  the node), and
- the transport: the in-process bus with a network model (agent.runtime.bus) or Zenoh (agent.node).

A camera frame (`MeasureBatch`, or `Measure` for one FLS) is answered at once and its `MeasuredBatch` handled before the
remaining actions of the same list (depth first), so a run does not depend on which runtime hosts it. With a flight
log (agent.runtime.flight_log) every input of every hosted core is written with the actions it produced, so that
`hub replay --redrive` can feed the same inputs to fresh cores.
"""

from __future__ import annotations

import heapq
from collections import deque
from collections.abc import Callable, Iterable, Sequence
from typing import Protocol

import numpy as np

from agent.body import Body
from agent.camera_emulation import EmulatedCamera
from agent.core import FlsCore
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
from agent.protocol import Message, Pose, World

# Heap entry kinds. DELIVER: an event to FLSs `who`; POSE: one Pose to all its receivers at once.
DELIVER, POSE, TIMER, MOVE_DONE, START = range(5)


def lateness_ms(samples_s: Iterable[float]) -> dict[str, float]:
    """p50, p99 and max of how late entries were handled (`samples_s`, seconds), in milliseconds (0 without any)."""
    late = np.fromiter(samples_s, dtype=float)
    if late.size == 0:
        late = np.zeros(1)
    return {"p50": round(float(np.percentile(late, 50)) * 1e3, 2),
            "p99": round(float(np.percentile(late, 99)) * 1e3, 2),
            "max": round(float(late.max()) * 1e3, 2)}


class Transport(Protocol):
    """Where a hosted FLS's messages go."""

    def send(self, fid: int, message: Message, now: float) -> None:
        """FLS `fid` published `message` at `now` (to other FLSs, here or elsewhere, and to recorders)."""

    def truth(self, message: World, now: float) -> None:
        """A body's true position where it rests (emulation only: it stands in for physics): before the show, and
        again when asked."""

    def landed(self, truth: World, now: float) -> None:
        """FLS `truth.src`'s body ended its flight at `now`, where `truth` says (emulation only); a transport that sent
        the flight's start with its profile (a `Flight`) need not send it again."""

    def flight(self, truth: World, start: tuple[float, float, float], destination: tuple[float, float, float],
               now: float) -> None:
        """FLS `truth.src`'s body starts flying from `start` to `destination` at `now` (emulation only); `truth` is
        its true position as it leaves, moving, for a transport that records it as such."""


class FlightLogWriter(Protocol):
    def record(self, fid: int, event: Event, actions: list[Action]) -> None: ...


class VirtualClock:
    """The simulator's clock: the time of the entry being handled."""

    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


class Kernel:
    """Hosts the cores of FLS ids below `fls_count` that it is given (`host`), with their bodies and cameras."""

    def __init__(self, fls_count: int, clock: Callable[[], float], camera: EmulatedCamera, *,
                 flight_log: FlightLogWriter | None = None, lateness: deque[float] | None = None) -> None:
        """`lateness`: where `run_due` records how late each entry fired (seconds)."""
        self.clock = clock
        self.camera = camera
        self.transport: Transport | None = None  # set by the runtime before anything runs
        self.cores: list[FlsCore | None] = [None] * fls_count
        self.bodies: list[Body | None] = [None] * fls_count
        self.camera_types: list[object] = [None] * fls_count
        self.positions = np.full((fls_count, 3), np.nan)  # resting positions of hosted bodies
        self.unhosted = fls_count  # FLSs with no body here (their rows of `positions` are NaN)
        self.truth_seq = [0] * fls_count
        self.flight_log = flight_log
        self.lateness = lateness
        self.interpolating = False  # some body is found along its flight (wall-clock runtimes)
        self.batch_poses = True  # every core is an FlsCore, so a broadcast pose may go through FlsCore.deliver_pose
        self.heap: list[tuple] = []
        self.counter = 0
        self.tokens: dict[tuple[int, str], int] = {}
        self.events = 0
        self.moves = 0
        # [envelope hook, issue 10] (fid, vector, now) -> the vector to fly; the networked node's safety envelope
        self.move_guard: Callable[[int, np.ndarray, float], np.ndarray] | None = None
        # [fault hook, issue 11] FLSs that failed (`fail`): they act no more and no camera sees them
        self.failed: set[int] = set()

    # ---- hosting ------------------------------------------------------------------------------------------------
    def host(self, fid: int, body: Body, camera_type: object) -> None:
        """Give FLS `fid` a body (and a camera of `camera_type`); its core comes later (`add_core`)."""
        if self.bodies[fid] is None:
            self.unhosted -= 1
        self.bodies[fid] = body
        self.camera_types[fid] = camera_type
        self.positions[fid] = body.position
        self.interpolating = self.interpolating or body.interpolate

    def add_core(self, fid: int, core: FlsCore, start_at: float) -> None:
        """Install FLS `fid`'s core; it is started (deployed from its dispatcher) at `start_at`."""
        self.cores[fid] = core
        self.batch_poses = self.batch_poses and type(core) is FlsCore  # (tests host cores of their own)
        self.schedule(start_at, START, fid, None)

    def announce(self, fid: int, now: float) -> None:
        """Publish where FLS `fid`'s body is (before the show, and again when asked); a flight's start goes with the
        flight (`_start_move`), its end to `Transport.landed`."""
        self.transport.truth(self._truth(fid, now, self.bodies[fid].moving), now)

    def _truth(self, fid: int, now: float, moving: bool) -> World:
        """The next record of FLS `fid`'s true position, as it is at `now`."""
        self.truth_seq[fid] += 1
        body = self.bodies[fid]
        x, y, z = body.position_at(now)
        return World(fid, self.truth_seq[fid], (float(x), float(y), float(z)), moving, body.moves > 0)

    def fail(self, fid: int) -> None:
        """FLS `fid` fails now: whatever its core asks from now on is not carried out, and it goes dark (no camera
        sees it). Its body stays where it is."""
        self.failed.add(fid)

    def rehost(self, fid: int, body: Body, camera_type: object) -> None:
        """[fault hook, issue 11] Failed FLS `fid` is back, as in a restarted agent process: a new body, no core until
        `add_core`, and nothing its old core had pending (its timers, a flight's end, its start) happens."""
        self.failed.discard(fid)
        self.cores[fid] = None
        self.heap[:] = [e for e in self.heap if not (e[2] in (TIMER, MOVE_DONE, START) and e[3] == fid)]
        heapq.heapify(self.heap)
        self.host(fid, body, camera_type)

    # ---- the heap -----------------------------------------------------------------------------------------------
    def schedule(self, t: float, kind: int, who, what) -> None:
        self.counter += 1
        heapq.heappush(self.heap, (t, self.counter, kind, who, what))

    def next_due(self) -> float | None:
        return self.heap[0][0] if self.heap else None

    def run_virtual(self, end: float, progress: Callable[[float], None] | None = None) -> None:
        """Virtual clock: handle every entry due by `end`, the clock jumping to each (`clock` must be a
        `VirtualClock`); `progress(t)` about once a virtual second."""
        clock = self.clock
        heap = self.heap
        pop = heapq.heappop
        dispatch = self.dispatch
        next_report = 1.0 if progress is not None else float("inf")
        while heap and heap[0][0] <= end:
            entry = pop(heap)
            t = entry[0]
            clock.t = t
            if t >= next_report:
                progress(t)
                next_report = int(t) + 1.0
            dispatch(entry)
        clock.t = end

    def run_due(self, limit: int) -> int:
        """Wall clock: handle up to `limit` entries whose time has come; returns how many were handled."""
        handled = 0
        heap = self.heap
        while handled < limit and heap and heap[0][0] <= self.clock():
            entry = heapq.heappop(heap)
            if self.lateness is not None:
                self.lateness.append(self.clock() - entry[0])
            self.dispatch(entry)
            handled += 1
        return handled

    def dispatch(self, entry: tuple) -> None:
        """Handle one heap entry at the clock's time (the runtimes' loops, and agent.runtime.host_load's)."""
        t, _, kind, who, what = entry
        if kind == POSE:
            self.events += len(who)
            message, receivers = what
            self._pose_to(who, receivers, t, message)
            return
        if kind == DELIVER:
            for fid in who:
                self.events += 1
                self.feed(fid, what)
            return
        self.events += 1
        if kind == TIMER:
            name, token = what
            if self.tokens.get((who, name)) != token:
                return  # replaced by a later StartTimer of the same name
            self.feed(who, TimerFired(self.clock(), name))
        elif kind == MOVE_DONE:
            x, y, z = self.bodies[who].finish_move()
            self.positions[who] = (x, y, z)
            now = self.clock()
            self.transport.landed(self._truth(who, now, False), now)
            self.feed(who, MoveFinished(now))
        else:
            self.feed(who, Started(self.clock()))

    # ---- feeding cores and carrying out their actions -------------------------------------------------------
    def feed(self, fid: int, event: Event) -> None:
        """Hand one event to FLS `fid`'s core (if it has one yet) and carry out what it answers."""
        core = self.cores[fid]
        if core is None:
            return  # not deployed yet: messages before deploy mean nothing to it
        actions = core.handle(event)
        if self.flight_log is not None:
            self.flight_log.record(fid, event, actions)
        if actions:
            self._carry_out(fid, actions)

    def deliver(self, fids: Sequence[int], message: Message) -> None:
        """A message for the hosted FLSs `fids`, now (from another process)."""
        now = self.clock()
        if type(message) is Pose:
            hosts = [f for f in fids if self.cores[f] is not None]
            if hosts:  # (a process that joined a running show has no cores until it is deployed)
                self._pose_to(hosts, [self.cores[f] for f in hosts], now, message)
            return
        event = MessageReceived(now, message)
        for fid in fids:
            self.feed(fid, event)

    def _pose_to(self, fids: Sequence[int], cores: list[FlsCore], now: float, message: Pose) -> None:
        """One broadcast pose to the cores of `fids`: in one `FlsCore.deliver_pose` call (each receiver's input and
        answer logged on its own when a flight log is written), unless a core is not an FlsCore."""
        if not self.batch_poses:
            event = MessageReceived(now, message)
            for fid in fids:
                self.feed(fid, event)
            return
        answers = FlsCore.deliver_pose(cores, now, message)
        if self.flight_log is None:
            for i, actions in answers:
                self._carry_out(fids[i], actions)
            return
        event, by_index = MessageReceived(now, message), dict(answers)
        for i, fid in enumerate(fids):  # as `feed` would have, receiver by receiver (a pose's answers are timers)
            actions = by_index.get(i, [])
            self.flight_log.record(fid, event, actions)
            if actions:
                self._carry_out(fid, actions)

    def _carry_out(self, fid: int, actions: list[Action]) -> None:
        if self.failed and fid in self.failed:  # [fault hook, issue 11]
            return
        now = self.clock()
        for action in actions:
            kind = type(action)
            if kind is Publish:
                self.transport.send(fid, action.message, now)
            elif kind is MeasureBatch:
                self.events += 1
                self.feed(fid, MeasuredBatch(now, action.targets, self.measure(fid, action.targets, now)))
            elif kind is Move:
                guard = self.move_guard
                self._start_move(fid, action.vector if guard is None else guard(fid, action.vector, now), now)
            elif kind is StartTimer:
                key = (fid, action.name)
                token = self.tokens.get(key, 0) + 1
                self.tokens[key] = token
                self.schedule(now + action.delay, TIMER, fid, (action.name, token))
            elif kind is Measure:
                self.events += 1
                vector = self.measure(fid, (action.target,), now)[0]
                self.feed(fid, Measured(now, action.target, None if np.isnan(vector).any() else vector))
            else:
                raise TypeError(f"FLS {fid}: not an action: {action!r}")

    def measure(self, fid: int, targets: tuple[int, ...], now: float) -> np.ndarray:
        """One camera frame of FLS `fid`: (n, 3) measured vectors to `targets`, NaN rows for those not seen."""
        truth = np.take(self.positions, targets, axis=0)
        looked_up = self.interpolating or (self.unhosted and np.isnan(truth[:, 0]).any())
        if looked_up:
            for k, target in enumerate(targets):
                body = self.bodies[target]
                if body is not None:
                    truth[k] = body.position_at(now)
                else:
                    known = self.camera.known(target)
                    truth[k] = np.nan if known is None else known
        own = self.bodies[fid].position_at(now) if self.interpolating else self.positions[fid]
        if self.failed:  # [fault hook, issue 11] a failed FLS is dark
            truth[[k for k, target in enumerate(targets) if target in self.failed]] = np.nan
        anchor = self.camera.anchor_reaches_farther and targets == (self.cores[fid].assignment.anchor,)
        all_known = not looked_up and not self.failed  # (the simulator's case: every body is its own, none failed)
        return self.camera.measure(fid, np.asarray(own, dtype=float), truth, self.camera_types[fid], anchor,
                                   all_known)

    def _start_move(self, fid: int, vector: np.ndarray, now: float) -> None:
        body = self.bodies[fid]
        leaving = self._truth(fid, now, True)  # from where it rests, about to fly
        duration = body.start_move((float(vector[0]), float(vector[1]), float(vector[2])), now)
        self.transport.flight(leaving, body.position, body.destination, now)
        self.moves += 1
        self.schedule(now + duration, MOVE_DONE, fid, None)
