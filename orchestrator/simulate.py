"""The discrete-event simulator: the real FLS cores on a virtual clock, with bodies, cameras and an in-memory bus.

One heap of timed entries drives everything: a broadcast is one entry that fans out to its receivers when it is
delivered (after `latency_s`, each receiver losing it with probability `loss`; a Pose is handed to all its receivers in
one `FlsCore.deliver_pose` call), timers and flight ends are one entry each. With `hosts` > 1 the FLSs are placed on
that many emulated agent processes (whole swarms each, as `hub demo` and `agent --swarms` place them, or contiguous id
ranges, as `agent --ids` splits a show) and `latency_s` applies only between processes: a process's own FLSs hear each
other at once, as `agent.node` hands local messages over. With `host_cost_s` > 0 each process is also loaded: it handles
one entry at a time at that cost per event, and what falls due while it is busy waits (agent.runtime.host_load). A
camera frame (`MeasureBatch`) is answered at once with one vectorised sensor call, FLS k's noise drawn from
`camera_rng(seed, k)` as the networked agents draw it. Every message is encoded with the protocol codec and logged on
its Zenoh key in the one MCAP layout (`swarical.mcap_log`), together with the bodies' `World` truth at the start and end
of every move, so metrics read simulated and recorded runs alike. Same inputs and seed, same file contents. Injected
failures (orchestrator.fault_injection) happen between the entries due at their time and the later ones, each logged as
a `Fault` record; with reserve standbys in the plan the hub's takeovers (orchestrator.standby) follow at once. FLSs that
come back (`--back-ids`) are re-hosted as by a restarted agent process, told their slot by the hub's `Role`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

from agent import keys
from agent.body import Body, make_draws
from agent.camera_emulation import camera_for
from agent.config import CoreConfig, WorldConfig
from agent.core import FlsCore
from agent.events import MessageReceived
from agent.protocol import HUB_ID, Fault, Role, Takeover, Vec3, encode
from agent.runtime.bus import NS, InProcessBus, MessageLog
from agent.runtime.flight_log import FlightLog
from agent.runtime.host_load import HostLoad
from agent.runtime.kernel import DELIVER, Kernel, VirtualClock
from agent.swarmer.config import SWARMER, config_for
from agent.swarmer.runner import SwarmerShow, swarmer_cores
from agent.tree_poses import SwarmTrees
from orchestrator.assignments import ORIGIN, assignment_for
from orchestrator.standby import StandbyPool
from orchestrator.standby_roles import stand_down
from planner.plan import Plan
from swarical import __version__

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
    dispatch_rate_hz: float = 0.0  # FLSs each dispatcher launches a second, one after another (0: all at once)
    hosts: int = 1
    placement: str = "swarms"
    host_cost_s: float = 0.0  # each kernel event costs this much of its process's time (0: no load model)
    failures: tuple[tuple[float, tuple[int, ...]], ...] = ()  # (virtual time, FLS ids that fail then)
    returns: tuple[tuple[float, tuple[int, ...]], ...] = ()  # (virtual time, failed FLS ids that come back then)

    def __post_init__(self) -> None:
        if not (self.duration_s > 0 and math.isfinite(self.duration_s)):
            raise ValueError(f"duration {self.duration_s}: expected a positive number of seconds")
        if not 0.0 <= self.loss < 1.0:
            raise ValueError(f"loss {self.loss}: expected a probability in [0, 1)")
        if not (self.latency_s >= 0 and math.isfinite(self.latency_s)):
            raise ValueError(f"latency {self.latency_s}: expected a non-negative number of seconds")
        if not (self.dispatch_rate_hz >= 0 and math.isfinite(self.dispatch_rate_hz)):
            raise ValueError(f"dispatch rate {self.dispatch_rate_hz}: expected FLSs per second ≥ 0 (0: all at once)")
        if self.hosts < 1:
            raise ValueError(f"hosts {self.hosts}: expected at least 1 emulated agent process")
        if self.placement not in PLACEMENTS:
            raise ValueError(f"placement {self.placement!r}: expected one of {', '.join(PLACEMENTS)}")
        if not (self.host_cost_s >= 0 and math.isfinite(self.host_cost_s)):
            raise ValueError(f"host cost {self.host_cost_s}: expected a non-negative number of seconds per event")
        if self.host_cost_s > 0 and self.returns:
            raise ValueError("host cost: FLSs cannot come back into a loaded run (their waiting entries are out of "
                             "the heap)")


PLACEMENTS = ("swarms", "ids")


def host_of(plan: Plan, hosts: int, placement: str) -> list[int] | None:
    """The emulated agent process of every FLS (None for one process): whole swarms in contiguous runs of about equal
    FLS counts (`orchestrator.demo.swarm_ranges`), or `hosts` contiguous id ranges of about equal size."""
    if hosts == 1:
        return None
    n = plan.fls_count
    if placement == "ids":
        return [fid * hosts // n for fid in range(n)]
    from orchestrator.demo import swarm_ranges

    sizes = np.bincount(plan.swarm, minlength=plan.swarm_count).tolist()
    host_of_swarm = np.zeros(plan.swarm_count, dtype=int)
    for host, run in enumerate(swarm_ranges(sizes, hosts)):  # "A-B" runs of swarm ids
        first, last = (int(part) for part in run.split("-"))
        host_of_swarm[first:last + 1] = host
    return host_of_swarm[plan.swarm].tolist()


@dataclass(frozen=True)
class SimSummary:
    events: int
    messages: int
    moves: int
    virtual_s: float


class Simulation:
    """A whole show in one process: the runtime kernel on a virtual clock with the in-process bus. `run()` advances
    the clock to `duration_s`."""

    def __init__(self, plan: Plan, core: CoreConfig, world: WorldConfig, sim: SimConfig, log: MessageLog | None,
                 flight_log: FlightLog | None = None, lens: str | None = None) -> None:
        """`lens`: the camera the sensor models (default: the plan's); `flight_log`: where to log every core input."""
        self.plan, self.sim = plan, sim
        n = plan.fls_count
        self.assignments = [assignment_for(plan, fid, sim.dispatchers) for fid in range(n)]
        self.clock = VirtualClock()
        camera = camera_for(world, lens or plan.sensor.camera, sim.seed)
        self.kernel = Kernel(n, self.clock, camera, flight_log=flight_log)
        self.draws, self.core_config, self.world = make_draws(world.dr_rng, sim.seed, n), core, world
        cameras = plan.camera.astype(np.int8)
        # A loaded process handles a flight's end late, but the body lands on time: cameras then find bodies along
        # their flights, as on a wall-clock agent.
        loaded = sim.host_cost_s > 0
        for fid, a in enumerate(self.assignments):
            self.kernel.host(fid, Body(fid, a.dispatcher, self.draws, world.dr_angle_deg, interpolate=loaded),
                             cameras[fid])
        trees = self.trees = SwarmTrees()
        swarmer = config_for(world) if core.technique == SWARMER else None  # issue 9: its own core, same kernel
        self.cores = (swarmer_cores(self.assignments, swarmer, sim.seed) if swarmer is not None
                      else [FlsCore(a, core, trees) for a in self.assignments])
        if flight_log is not None:
            for a in self.assignments:
                flight_log.header(a, core)
        mates = [tuple(int(f) for f in plan.members(a.sid) if f != a.fid) for a in self.assignments]
        loss_rng = np.random.default_rng(np.random.SeedSequence(sim.seed, spawn_key=LOSS_STREAM))
        hosts = host_of(plan, sim.hosts, sim.placement)
        self.bus = InProcessBus(self.kernel, sim.show, mates, sim.latency_s, sim.loss, loss_rng, log, hosts)
        if loaded and swarmer is not None:
            raise ValueError("host cost: not for --technique swarmer (its runner has a loop of its own)")
        self.load = HostLoad(sim.host_cost_s, hosts) if loaded else None
        self.kernel.transport = self.bus
        self.log = log
        self.fault_seq = 0
        self.swarmer = (SwarmerShow(self.kernel, self.bus, self.cores, plan.positions, swarmer)
                        if swarmer is not None else None)
        self.standbys = StandbyPool(plan) if plan.standby.any() and swarmer is None else None

    @property
    def positions(self) -> np.ndarray:
        """(n, 3) where every body rests (it jumps to its destination when a flight ends)."""
        return self.kernel.positions

    @property
    def bodies(self) -> list[Body]:
        return self.kernel.bodies

    @property
    def moves(self) -> int:
        """Moves started so far."""
        return self.kernel.moves

    @property
    def now(self) -> float:
        return self.clock.t

    def run(self, progress: Callable[[float], None] | None = None) -> SimSummary:
        kernel = self.kernel
        self.start()
        end = self.sim.duration_s
        changes = [(t, 0, fids) for t, fids in self.sim.failures] + [(t, 1, fids) for t, fids in self.sim.returns]
        for t, back, fids in sorted(changes):
            if t < end:
                self.advance(t, progress)
                (self._back if back else self._fail)(t, fids)
        self.advance(end, progress)
        if progress is not None:
            progress(end)
        return SimSummary(kernel.events, self.bus.messages, kernel.moves, end)

    def start(self) -> None:
        """Install every core (each launched by its dispatcher: at t = 0, or its `dispatch_index / rate` later, as an
        agent does after `deploy`) and log where every body rests before the show."""
        rate = self.sim.dispatch_rate_hz
        for fid, core in enumerate(self.cores):
            self.kernel.add_core(fid, core, self.assignments[fid].dispatch_index / rate if rate > 0 else 0.0)
            self.kernel.announce(fid, 0.0)

    def advance(self, t: float, progress: Callable[[float], None] | None = None) -> None:
        """Handle everything due by virtual time `t` (`run` calls it once; `hub compare` in steps, to sample HD)."""
        if self.load is not None:
            self.load.run(self.kernel, t, progress)
        else:
            (self.kernel.run_virtual if self.swarmer is None else self.swarmer.run_virtual)(t, progress)


    def _fail(self, now: float, fids: tuple[int, ...]) -> None:
        """FLSs `fids` fail at `now`: they stop and go dark (Kernel.fail), and the log says so; with standbys in the
        plan the hub's takeovers follow at once (orchestrator.standby), each reaching its receivers after the latency
        (never lost: hub messages are not, as with `agent --loss`)."""
        fresh = tuple(fid for fid in fids if fid not in self.kernel.failed)
        for fid in fresh:
            self.kernel.fail(fid)
            self._log_hub(Fault(HUB_ID, self._next_seq(), fid, True, "injected"), now)
        if self.standbys is None:
            return
        at = now + self.sim.latency_s
        for takeover in self.standbys.fail(fresh, self._next_seq):
            self._log_hub(takeover, now)
            if takeover.standby >= 0:  # (not a vacancy notice: a reserve failed)
                self.kernel.camera_types[takeover.standby] = self.plan.camera[self.standbys.role[takeover.standby]]
            self.kernel.schedule(at, DELIVER, self.standbys.receivers(takeover), MessageReceived(at, takeover))
            if takeover.members:  # a reserve crossed over: it flies in the role's swarm now, and hears it
                self._regroup((takeover.sid, self.standbys.left[takeover.standby]))

    def _back(self, now: float, fids: tuple[int, ...]) -> None:
        """Failed FLSs `fids` come back at `now`, as in a restarted agent process: a new body at the dispatcher and a
        new core, deployed at once, and the log says so. With standbys in the plan the hub's `Role` records follow
        (orchestrator.standby_roles): one whose role a standby took stands down to the slot its id holds now (a
        reserve's; its new core is made with it), and its swarm-mates hear theirs after the latency."""
        back = tuple(f for f in fids if f in self.kernel.failed)
        roles: dict[int, Role] = {}
        if self.standbys is not None:
            alive = frozenset(range(self.plan.fls_count)) - (self.kernel.failed - set(back))
            before = {f: int(self.standbys.swarm_of[f]) for f in back}
            stand_down(self.standbys, back, alive, lambda r: roles.__setitem__(r.fid, r), self._next_seq,
                       lambda _: None, self.sim.dispatchers)
            self._regroup(tuple(sorted({*before.values(), *(int(self.standbys.swarm_of[f]) for f in back)})))
        self.bus.mate_cores = None  # (the new cores)
        for f in back:
            self._log_hub(Fault(HUB_ID, self._next_seq(), f, False, "rejoined"), now)
            slot = int(self.standbys.role[f]) if self.standbys is not None else f
            a = roles.pop(f, self.assignments[f])
            if isinstance(a, Role):
                self._log_hub(a, now)
            self.kernel.rehost(f, Body(f, a.dispatcher, self.draws, self.world.dr_angle_deg), self.plan.camera[slot])
            self.cores[f] = FlsCore(a, self.core_config, self.trees)
            self.kernel.add_core(f, self.cores[f], now)
            self.kernel.announce(f, now)
        at = now + self.sim.latency_s
        for role in roles.values():  # the mates'
            self._log_hub(role, now)
            self.kernel.schedule(at, DELIVER, [role.fid], MessageReceived(at, role))

    def _regroup(self, swarms: tuple[int, ...]) -> None:
        """Who hears whose swarm broadcasts in `swarms`, after a reserve moved between them."""
        swarm_of = self.standbys.swarm_of
        for sid in swarms:
            fids = [int(f) for f in np.flatnonzero(swarm_of == sid)]
            for fid in fids:
                self.bus.mates[fid] = tuple(f for f in fids if f != fid)
        self.bus.mate_cores = None  # rebuilt at the next broadcast

    def _next_seq(self) -> int:
        self.fault_seq += 1
        return self.fault_seq

    def _log_hub(self, message: Fault | Takeover | Role, now: float) -> None:
        if self.log is not None:
            ns = round(now * NS)
            self.log.write(keys.key_for(self.sim.show, message), encode(message), ns, ns)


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
