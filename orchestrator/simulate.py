"""The discrete-event simulator: the real FLS cores on a virtual clock, with bodies, cameras and an in-memory bus.

One heap of timed entries drives everything: a broadcast is one entry that fans out to its receivers when it is
delivered (after `latency_s`, each receiver losing it with probability `loss`; a Pose is handed to all its receivers
in one `FlsCore.deliver_pose` call), timers and flight ends are one entry each. A camera frame (`MeasureBatch`) is
answered at once with one vectorised sensor call, FLS k's noise drawn from `camera_rng(seed, k)` as the networked
agents draw it. Every message is encoded with the protocol codec and logged on its Zenoh key in the one MCAP layout
(`orchestrator.mcap_log`), together with the bodies' `World` truth at the start and end of every move, so metrics read
simulated and recorded runs alike. Same inputs and seed, same file contents.
"""

from __future__ import annotations

import heapq
import json
import math
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

from agent import keys
from agent.body import Body, make_draws
from agent.camera_emulation import camera_rng, sensor_for
from agent.config import CoreConfig, WorldConfig
from agent.core import FlsCore
from agent.events import (
    MeasureBatch,
    MeasuredBatch,
    MessageReceived,
    Move,
    MoveFinished,
    Publish,
    Started,
    StartTimer,
    TimerFired,
)
from agent.protocol import Follow, Notify, Pose, Vec3, World, encode
from orchestrator.assignments import ORIGIN, assignment_for
from orchestrator.mcap_log import McapLog
from planner.plan import Plan
from swarical import __version__

DELIVER, POSE, TIMER, MOVE_DONE, START = range(5)  # POSE: a Pose to all its receivers at once
NS = 1_000_000_000
# The bus's message-loss draws. FLS k's dead reckoning draws from spawn key (k,), its camera from (0, k)
# (agent.camera_emulation): a key of two elements starting with 1 collides with neither.
LOSS_STREAM = (1, 0)


@dataclass(frozen=True)
class SimConfig:
    """The run: how long (virtual seconds), the seed of every random draw, the network model and the dispatchers."""

    duration_s: float = 60.0
    seed: int = 0
    latency_s: float = 0.001
    loss: float = 0.0
    show: str = "sim"
    dispatchers: tuple[Vec3, ...] = ORIGIN

    def __post_init__(self) -> None:
        if not (self.duration_s > 0 and math.isfinite(self.duration_s)):
            raise ValueError(f"duration {self.duration_s}: expected a positive number of seconds")
        if not 0.0 <= self.loss < 1.0:
            raise ValueError(f"loss {self.loss}: expected a probability in [0, 1)")
        if not (self.latency_s >= 0 and math.isfinite(self.latency_s)):
            raise ValueError(f"latency {self.latency_s}: expected a non-negative number of seconds")


@dataclass(frozen=True)
class SimSummary:
    events: int
    messages: int
    moves: int
    virtual_s: float


class Simulation:
    """A whole show in one process. `run()` advances the virtual clock to `duration_s`."""

    def __init__(self, plan: Plan, core: CoreConfig, world: WorldConfig, sim: SimConfig, log: McapLog | None) -> None:
        self.plan, self.sim, self.log = plan, sim, log
        n = plan.fls_count
        self.assignments = [assignment_for(plan, fid, sim.dispatchers) for fid in range(n)]
        self.cores = [FlsCore(a, core) for a in self.assignments]
        draws = make_draws(world.dr_rng, sim.seed, n)
        self.bodies = [Body(fid, a.dispatcher, draws, world.dr_angle_deg) for fid, a in enumerate(self.assignments)]
        self.positions = np.array([a.dispatcher for a in self.assignments], dtype=float)
        self.sensor = sensor_for(world, plan.sensor.camera)
        # The world's cap on what a camera sees; the exact and reference sensors already apply it (`sensor_for` gives
        # them it as their range), so only the others need it applied again.
        self.cap = None if getattr(self.sensor, "max_range_m", None) == world.visibility_m else world.visibility_m
        self.cameras = plan.camera.astype(np.int8)
        # FLS k's camera draws from `camera_rng(seed, k)`, as the networked agents' do: one seed, the same noise
        # whether the show is simulated or flown over Zenoh (made when k first measures).
        self.camera_rngs: list[np.random.Generator | None] = [None] * n
        self.loss_rng = np.random.default_rng(np.random.SeedSequence(sim.seed, spawn_key=LOSS_STREAM))
        self.mates = [tuple(int(f) for f in plan.members(a.sid) if f != a.fid) for a in self.assignments]
        self.mate_cores = [[self.cores[f] for f in mates] for mates in self.mates]
        self.world_seq = [0] * n
        self.world_keys = [keys.key_for(sim.show, World(fid, 0, (0.0, 0.0, 0.0), False)) for fid in range(n)]
        self.keys: dict[tuple, str] = {}  # (message type, src, sid or dest) -> key
        self.timer_tokens: dict[tuple[int, str], int] = {}
        self.heap: list[tuple] = []
        self.counter = 0
        self.now = 0.0
        self.events = 0
        self.messages = 0
        self.moves = 0

    # ---- the clock --------------------------------------------------------------------------------------------
    def _push(self, t: float, kind: int, who, what) -> None:
        self.counter += 1
        heapq.heappush(self.heap, (t, self.counter, kind, who, what))

    def run(self, progress: Callable[[float], None] | None = None) -> SimSummary:
        for fid in range(len(self.cores)):
            self._push(0.0, START, fid, None)
            self._world(fid, 0.0, moving=False)
        end = self.sim.duration_s
        cores = self.cores
        heap = self.heap
        pop = heapq.heappop
        carry_out = self._carry_out
        deliver_pose = FlsCore.deliver_pose
        next_report = 1.0 if progress is not None else math.inf
        while heap and heap[0][0] <= end:
            t, _, kind, who, what = pop(heap)
            self.now = t
            if t >= next_report:
                progress(t)
                next_report = math.floor(t) + 1.0
            if kind == POSE:
                self.events += len(who)
                message, receivers = what
                for i, actions in deliver_pose(receivers, t, message):
                    carry_out(who[i], actions)
                continue
            if kind == DELIVER:
                for fid in who:
                    self.events += 1
                    actions = cores[fid].handle(what)
                    if actions:
                        carry_out(fid, actions)
                continue
            self.events += 1
            if kind == TIMER:
                name, token = what
                if self.timer_tokens.get((who, name)) != token:
                    continue
                event = TimerFired(t, name)
            elif kind == MOVE_DONE:
                x, y, z = self.bodies[who].finish_move()
                self.positions[who] = (x, y, z)
                self._world(who, t, moving=False)
                event = MoveFinished(t)
            else:
                event = Started(t)
            carry_out(who, cores[who].handle(event))
        if progress is not None:
            progress(end)
        self.now = end
        return SimSummary(self.events, self.messages, self.moves, end)

    # ---- actions ----------------------------------------------------------------------------------------------
    def _carry_out(self, fid: int, actions: list) -> None:
        now = self.now
        for action in actions:
            kind = type(action)
            if kind is Publish:
                self._publish(fid, action.message, now)
            elif kind is MeasureBatch:
                vectors = self._measure(fid, action.targets)
                self.events += 1
                follow_up = self.cores[fid].handle(MeasuredBatch(now, action.targets, vectors))
                if follow_up:
                    self._carry_out(fid, follow_up)
            elif kind is Move:
                self._start_move(fid, action.vector, now)
            elif kind is StartTimer:
                key = (fid, action.name)
                token = self.timer_tokens.get(key, 0) + 1
                self.timer_tokens[key] = token
                self._push(now + action.delay, TIMER, fid, (action.name, token))
            else:
                raise TypeError(f"FLS {fid}: unsupported action {action!r}")

    def _measure(self, fid: int, targets: tuple[int, ...]) -> np.ndarray:
        true = np.take(self.positions, targets, axis=0) - self.positions[fid]
        rng = self.camera_rngs[fid]
        if rng is None:
            rng = self.camera_rngs[fid] = camera_rng(self.sim.seed, fid)
        measured, _visible = self.sensor.measure(true, self.cameras[fid], rng)
        if self.cap is not None:
            far = np.einsum("ij,ij->i", true, true) > self.cap * self.cap
            measured[far] = np.nan
        return measured

    def _start_move(self, fid: int, vector: np.ndarray, now: float) -> None:
        body = self.bodies[fid]
        self._world(fid, now, moving=True)
        duration = body.start_move((float(vector[0]), float(vector[1]), float(vector[2])))
        self.moves += 1
        self._push(now + duration, MOVE_DONE, fid, None)

    def _world(self, fid: int, now: float, moving: bool) -> None:
        self.world_seq[fid] += 1
        p = self.bodies[fid].position
        self.messages += 1
        if self.log is not None:
            ns = round(now * NS)
            self.log.write(self.world_keys[fid], encode(World(fid, self.world_seq[fid], p, moving)), ns, ns)

    def _publish(self, fid: int, message, now: float) -> None:
        arrival = now + self.sim.latency_s
        self._log(message, now, arrival)
        kind = type(message)
        if kind is Pose or kind is Follow:
            receivers = self.mates[fid]
        elif kind is Notify:
            receivers = (message.dest,) if 0 <= message.dest < len(self.cores) and message.dest != fid else ()
        else:
            return
        lossy = self.sim.loss > 0.0 and receivers
        if lossy:
            kept = self.loss_rng.random(len(receivers)) >= self.sim.loss
            receivers = tuple(r for r, k in zip(receivers, kept, strict=True) if k)
        if receivers:
            if kind is Pose:
                cores = [self.cores[r] for r in receivers] if lossy else self.mate_cores[fid]
                self._push(arrival, POSE, receivers, (message, cores))
            else:
                self._push(arrival, DELIVER, receivers, MessageReceived(arrival, message))

    def _log(self, message, sent: float, received: float) -> None:
        self.messages += 1
        if self.log is not None:
            kind = type(message)
            which = (kind, message.src, message.sid if kind is Pose or kind is Follow else getattr(message, "dest", 0))
            key = self.keys.get(which)
            if key is None:
                key = self.keys[which] = keys.key_for(self.sim.show, message)
            self.log.write(key, encode(message), round(received * NS), round(sent * NS))


def manifest(plan_digest: str, core: CoreConfig, world: WorldConfig, sim: SimConfig) -> dict[str, str]:
    """What a reader needs to know how a log was made (the MCAP `manifest` metadata record)."""
    return {
        "kind": "simulation",
        "plan_digest": plan_digest,
        "technique": core.technique,
        "seed": str(sim.seed),
        "core_config": json.dumps(asdict(core), sort_keys=True),
        "world_config": json.dumps(asdict(world), sort_keys=True),
        "sim_config": json.dumps(asdict(sim), sort_keys=True),
        "show": sim.show,
        "swarical_version": __version__,
        "numpy_version": np.__version__,
    }
