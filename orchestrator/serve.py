"""`hub serve`: one show over Zenoh, from the plan to the stop command, as small components with start/stop.

The hub's session (a router by default: nothing else to install on one machine) carries: the tap (one data and one
liveliness subscriber, fanned out to presence, the live view and the recorder), the plan service (queryable), and
the show control (deploy, stop). The show: wait until the expected FLSs joined (or the join timeout, then say who is
missing), deploy, run for the duration with live progress, stop, wait (bounded) for the agents to leave so the
recording holds their last words, close the recording. While the show runs, the failure detector
(orchestrator.failures) names every FLS whose liveliness token went away and the hub puts a `Fault` record for it on
`fault/<fid>`. With SwarMer the hub also thaws (orchestrator.swarmer_thaw). The show's sensing and behaviour
(`ShowConfig`) go to every agent in `plan/meta` and into the recording's manifest. A signal ends the hub early
without stopping the agents: a restarted hub picks the show up again (agents keep their assignments and re-register
by themselves).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from agent import keys
from agent.id_ranges import format_ids
from agent.protocol import Assignment, PlanMeta, ProtocolError, Role, Vec3, decode
from agent.show_config import ShowConfig
from agent.swarmer.config import SWARMER, config_for
from agent.zenoh_config import ZenohFlags, open_session
from orchestrator.assignments import ORIGIN
from orchestrator.dispatch import ShowControl
from orchestrator.dissemination import Dissemination
from orchestrator.failures import FailureDetector, announce
from orchestrator.live import LiveView, ProgressPrinter
from orchestrator.presence import Presence
from orchestrator.recorder import Recorder
from orchestrator.standby import StandbyPool, hand_over
from orchestrator.standby_roles import holds_plan_role, holds_slot, learn, role_of, stand_down
from orchestrator.swarmer_thaw import ThawService
from orchestrator.tap import Tap
from planner.plan import NO_FLS, Plan

LEAVE_TIMEOUT_S = 10.0
HELD_TIMEOUT_S = 2.0  # how long a starting hub waits for the agents to say what their FLSs hold


@dataclass(frozen=True)
class ShowSettings:
    show: str
    plan: Plan
    plan_bytes: bytes
    plan_digest: str
    flags: ZenohFlags
    dispatchers: tuple[Vec3, ...]
    rate_hz: float
    duration_s: float
    expect: int
    join_timeout_s: float
    config: ShowConfig = field(default_factory=ShowConfig)  # sensing and behaviour of every agent (plan/meta)
    record: Path | None = None
    progress_period_s: float = 1.0
    wait_s: float = 0.0  # how long a client hub waits for its router (compose starts them together)
    foxglove_port: int | None = None  # serve the show live to Foxglove on 127.0.0.1:PORT (orchestrator.foxglove_live)
    foxglove_rate_hz: float = 5.0
    manifest: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class ShowResult:
    joined: int
    missing: tuple[int, ...]
    interrupted: bool
    recorder_counts: dict[str, int] | None
    rejoins: int
    failed: tuple[int, ...] = ()  # FLSs that failed during the show and had not come back at its end


def deploy_joiners(alive: frozenset[int], deployed_to: frozenset[int], standbys: StandbyPool | None,
                   send: Callable[[str], None], publish: Callable[[Role], None], next_seq: Callable[[], int],
                   say: Callable[[str], None], dispatchers: tuple[Vec3, ...] = ORIGIN) -> frozenset[int]:
    """FLSs that joined since the deploy (late, or back in a restarted agent process) missed it: deploy again (a
    process already deployed ignores a repeated deploy). With standbys, first a `Role` to each whose role a standby
    took (it stands down to a reserve's slot) or whose tree changed meanwhile (orchestrator.standby_roles), so no
    role is flown twice. Returns the FLSs deployed to, as far as the hub knows."""
    fresh = alive - deployed_to
    if not fresh:
        return alive
    if standbys is not None:
        stand_down(standbys, fresh, alive, publish, next_seq, say, dispatchers)
    send("deploy")
    return alive


def learn_roles(session, show: str, pool: StandbyPool, here: frozenset[int], control: ShowControl,
                say: Callable[[str], None], dispatchers: tuple[Vec3, ...]) -> None:
    """A hub (restarted, maybe) asks the agents what every FLS holds (`held/*`, orchestrator.standby_roles `learn`),
    so that it neither hands a role to a standby that holds one already nor deploys a returning FLS to a role a
    standby holds; each FLS whose role is not the plan's hears its `Role` again, so this hub's recording knows it
    too (a core that holds it already changes nothing). Replies that are not a `Role` on their FLS's key are counted
    and dropped."""
    records, dropped = [], 0
    for reply in session.get(keys.held(show, "*"), timeout=HELD_TIMEOUT_S):
        try:
            record = decode(reply.ok.payload.to_bytes()) if reply.ok is not None else None
        except ProtocolError:
            record = None
        if isinstance(record, Role) and str(reply.ok.key_expr) == keys.held(show, record.fid):
            records.append(record)
        else:
            dropped += 1
    dropped += learn(pool, records, here)
    moved = sorted(r.fid for r in records if not holds_plan_role(pool, r.fid, dispatchers))
    for fid in moved:
        control.put(role_of(pool, fid, dispatchers, control.next_seq()))
    taken = [f"{f}->{int(pool.role[f])}" for f in range(pool.plan.fls_count)
             if pool.role[f] not in (f, NO_FLS) and holds_slot(pool, f)]
    say(f"learned: {len(records)} FLS(s) said what they hold" + (f", {dropped} unusable answer(s) dropped"
                                                                  if dropped else "")
        + (f"; slots held by others than the plan's: {', '.join(taken)}" if taken else ""))


def serve(settings: ShowSettings, stop: threading.Event) -> ShowResult:
    """Run one show; `stop` (set by a signal handler) ends it early without stopping the agents."""
    from orchestrator.assignments import assignment_for

    plan = settings.plan
    prefix = keys.show_prefix(settings.show)
    meta = PlanMeta(src=-1, seq=0, show=settings.show, fls=plan.fls_count, swarms=plan.swarm_count,
                    digest=settings.plan_digest, **settings.config.meta_fields())

    def assignment_of(fid: int) -> Assignment:
        return assignment_for(plan, fid, settings.dispatchers)

    presence = Presence(f"{prefix}/alive")
    detector = FailureDetector(f"{prefix}/alive")
    standbys = StandbyPool(plan) if plan.standby.any() else None  # hot standbys take failed roles (issue 11)
    live = LiveView(settings.show, plan.positions, plan.dark)
    recorder = None
    if settings.record is not None:
        recorder = Recorder(settings.record, settings.plan_bytes, {
            "show": settings.show, "plan_digest": settings.plan_digest, "technique": settings.config.technique,
            "rate_hz": str(settings.rate_hz), "duration_s": str(settings.duration_s),
            "plan_seed": str(plan.seed), "started_unix_ns": str(time.time_ns()), **settings.config.manifest(),
            **settings.manifest})
    printer = ProgressPrinter(settings.progress_period_s)
    viewer = None
    if settings.foxglove_port is not None:
        from orchestrator.foxglove_live import FoxgloveLive

        viewer = FoxgloveLive(settings.show, plan, live, lambda: len(presence.alive()), settings.foxglove_port,
                              settings.foxglove_rate_hz)
        viewer.start()
        printer.say(f"live view for Foxglove on ws://127.0.0.1:{viewer.port}")

    def phase(text: str) -> None:
        if viewer is not None:
            viewer.phase = text

    try:
        session = open_session(settings.flags, settings.wait_s)
    except BaseException:
        if viewer is not None:
            viewer.stop()
        raise
    service = Dissemination(session, settings.show, meta, settings.plan_bytes, plan.fls_count, assignment_of,
                            lambda sid: int(plan.members(sid)[0]))
    control = ShowControl(session, settings.show, settings.config.technique, settings.rate_hz)
    thaw = None
    if settings.config.technique == SWARMER:
        thaw = ThawService(settings.show, plan.fls_count, config_for(settings.config.world()), control.put)
    tap = Tap(session, settings.show, [s for s in (presence, detector, live, recorder, thaw) if s is not None])
    counts = None
    try:
        if recorder is not None:
            recorder.start()
        tap.start()
        service.start()
        expect = settings.expect

        join_deadline = time.monotonic() + settings.join_timeout_s

        def joined_or_stopped(alive: frozenset[int]) -> bool:
            left = max(0.0, join_deadline - time.monotonic())
            printer.maybe_print(live, len(alive), note=f"waiting for {expect} FLS(s) ({left:.0f} s of --join-timeout "
                                                       f"left; --expect N starts with fewer) ")
            return len(alive) >= expect or stop.is_set()

        presence.wait_until(joined_or_stopped, settings.join_timeout_s)
        alive = presence.alive()
        missing = tuple(sorted(set(range(plan.fls_count)) - alive)) if len(alive) < expect else ()
        if missing and not stop.is_set():
            printer.say(f"join timeout after {settings.join_timeout_s:g} s: {len(alive)} of {expect} FLSs joined; "
                        f"missing {format_ids(missing)}")
        if standbys is not None and not stop.is_set():
            learn_roles(session, settings.show, standbys, presence.alive(), control, printer.say, settings.dispatchers)
        if not stop.is_set():
            detector.arm()
            control.send("deploy")
            deployed_to = presence.alive()
            if thaw is not None:
                thaw.start()
            phase("running")
            printer.say(f"deployed: {len(presence.alive())} FLS(s), technique {settings.config.technique}, "
                        f"{settings.duration_s:g} s")
            end = time.monotonic() + settings.duration_s
            while not stop.wait(min(0.2, max(0.0, end - time.monotonic()))) and time.monotonic() < end:
                down = announce(detector, control.fault, printer.say)
                if standbys is not None and down:  # [standby hook, issue 11]
                    hand_over(standbys, down, control.put, control.next_seq, printer.say)
                deployed_to = deploy_joiners(presence.alive(), deployed_to, standbys, control.send, control.put,
                                             control.next_seq, printer.say, settings.dispatchers)
                printer.maybe_print(live, len(presence.alive()))
            detector.disarm()
            if thaw is not None:
                thaw.stop()
                printer.say(f"swarmer: {thaw.rule.rounds} thaw(s)")
            announce(detector, control.fault, printer.say)
            printer.maybe_print(live, len(presence.alive()), force=True)
        if not stop.is_set():
            control.send("stop")
            phase("stopping")
            if not presence.wait_until(lambda a: not a, LEAVE_TIMEOUT_S):
                printer.say(f"{len(presence.alive())} FLS(s) did not leave within {LEAVE_TIMEOUT_S:g} s: "
                            f"{format_ids(presence.alive())}")
        tap.stop()
        if recorder is not None:
            counts = recorder.stop()
            recorder = None
    finally:
        try:
            if recorder is not None:
                tap.stop()
                recorder.stop()  # keep what was recorded (an interrupted show is still a show worth reading)
        finally:
            if thaw is not None:
                thaw.stop()  # (idempotent) before the session it publishes on closes
            service.stop()
            session.close()
            if viewer is not None:
                viewer.stop()
    return ShowResult(len(alive), missing, stop.is_set(), counts, presence.rejoins, tuple(sorted(detector.failed())))
