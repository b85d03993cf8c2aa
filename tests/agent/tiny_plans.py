"""Tiny hand-made plans for simulator and core tests (metres; the planner is not needed to make them), and the few
helpers that drive one FLS core with scripted events."""

from __future__ import annotations

import numpy as np

from planner.plan import CAMERA_TYPES, NO_FLS, Plan, TrackingSensor


def chain_plan(swarms: int, per_swarm: int = 4, spacing_m: float = 0.07, lift_m: float = 1.0,
               source: str = "chains (test)") -> Plan:
    """`swarms` chains of `per_swarm` FLSs along X, 7 cm apart, at height `lift_m`, one after the other; swarm s hangs
    off swarm s-1: its primary (the first FLS of its chain) is anchored to the last FLS of swarm s-1."""
    n = swarms * per_swarm
    x = np.arange(n) * spacing_m
    positions = np.column_stack([x, np.zeros(n), np.full(n, lift_m)])
    swarm = np.repeat(np.arange(swarms), per_swarm).astype(np.int32)
    parent = np.arange(-1, n - 1, dtype=np.int32)
    anchor = np.full(n, NO_FLS, dtype=np.int32)
    primaries = np.arange(1, swarms) * per_swarm
    parent[primaries] = NO_FLS
    anchor[primaries] = primaries - 1
    camera = np.full(n, CAMERA_TYPES.index("side"), dtype=np.int8)
    return Plan(positions=positions, dark=np.zeros(n, dtype=bool), swarm=swarm, parent=parent, anchor=anchor,
                camera=camera, swarm_parent=np.arange(-1, swarms - 1, dtype=np.int32),
                sensor=TrackingSensor(0.06, 0.08), seed=0, source=source, group_size=per_swarm)


def two_swarm_plan(per_swarm: int = 6, spacing_m: float = 0.07, lift_m: float = 1.0) -> Plan:
    """Two chains of `per_swarm` FLSs along X, 7 cm apart, at height `lift_m`; swarm 1 hangs off swarm 0's last FLS."""
    return chain_plan(2, per_swarm, spacing_m, lift_m, source="two chains (test)")


# ---- driving one core with scripted events --------------------------------------------------------------------------
def landed(plan: Plan, fid: int, config):
    """FLS `fid`'s core, started at the dispatcher (the origin) and landed at its target at t = 1 s; returns the core
    and what it did on landing."""
    from agent.core import FlsCore
    from agent.events import MoveFinished, Started
    from orchestrator.assignments import assignment_for

    core = FlsCore(assignment_for(plan, fid), config)
    core.handle(Started(0.0))
    return core, core.handle(MoveFinished(1.0))


def primary_with_anchor_unseen(config, own_moves: dict[int, tuple[float, float, float]] | None = None) -> tuple:
    """Swarm 1's primary (FLS 4) of `chain_plan(2)`, its swarm settled (FLSs 5, 6, 7 each at its planned edge; those
    in `own_moves` saying their own moves sum to that) and its anchor's notify
    in: it measures its anchor (FLS 3), unseen. Returns the core and what it did then."""
    from agent.events import MeasureBatch, MeasuredBatch, MessageReceived, TimerFired
    from agent.protocol import Notify, Pose

    primary, _ = landed(chain_plan(2), 4, config)
    primary.handle(MessageReceived(1.1, Notify(3, 1, 4, "inter")))
    for fid in (5, 6, 7):
        primary.handle(MessageReceived(1.1, Pose(fid, 1, 1, fid - 1, (-0.07, 0.0, 0.0), 0, 1e-5,
                                                 own_moves=(own_moves or {}).get(fid))))
    out = primary.handle(TimerFired(1.2, "debounce"))
    assert [a.targets for a in out if isinstance(a, MeasureBatch)] == [(3,)]
    return primary, primary.handle(MeasuredBatch(1.2, (3,), np.full((1, 3), np.nan)))


def published(actions: list, kind) -> list:
    """The messages of type `kind` that `actions` publish, in order."""
    from agent.events import Publish

    return [a.message for a in actions if isinstance(a, Publish) and isinstance(a.message, kind)]


def batches(actions: list) -> list[tuple[int, ...]]:
    """The targets of every camera frame `actions` ask for."""
    from agent.events import MeasureBatch

    return [a.targets for a in actions if isinstance(a, MeasureBatch)]


def answer(core, now: float, actions: list, seen: dict) -> list:
    """`actions` plus the core's answer to their last camera frame (if any), the camera seeing only the FLSs in `seen`
    (fid -> vector from `core`'s FLS to it)."""
    from agent.events import MeasuredBatch

    frames = batches(actions)
    if not frames:
        return actions
    vectors = np.array([seen.get(t, (np.nan,) * 3) for t in frames[-1]], dtype=float)
    return actions + core.handle(MeasuredBatch(now, frames[-1], vectors))


def ticking(core, seen: dict, frames: int) -> list[list]:
    """`core` (landed at t = 1 s) through `frames` ticks 0.5 s apart from t = 1.5 s, each frame seeing `seen`
    (`answer`) and each move landing 0.2 s later; what each tick did."""
    from agent.events import MoveFinished, TimerFired

    ticks = []
    for i in range(frames):
        now = 1.5 + 0.5 * i
        ticks.append(answer(core, now, core.handle(TimerFired(now, "tick")), seen))
        if core.moving:
            core.handle(MoveFinished(now + 0.2))
    return ticks


def member_ticking(config, seen: dict, frames: int) -> list[list]:
    """Member 1 of `two_swarm_plan(4)`, landed and having heard its parent's pose, through `frames` ticks (`ticking`);
    what each tick did."""
    from agent.events import MessageReceived
    from agent.protocol import Pose

    member, _ = landed(two_swarm_plan(4), 1, config)
    member.handle(MessageReceived(1.1, Pose(0, 1, 0, -1, None, 0, 0.0)))
    return ticking(member, seen, frames)


def moved(actions: list) -> np.ndarray:
    """The sum of the moves `actions` fly."""
    from agent.events import Move

    return sum((a.vector for a in actions if isinstance(a, Move)), np.zeros(3))


def answer_each(core, now: float, actions: list, seen: dict, frames: int = 3) -> list:
    """`answer`, then the same for each further frame the answer asks for (a primary that cannot see its anchor
    looks at its landmarks next), up to `frames` frames in all."""
    for _ in range(frames):
        asked = len(batches(actions))
        actions = answer(core, now, actions, seen)
        if len(batches(actions)) == asked:
            break
    return actions


def reference_converge(core, now: float, seen: dict, step_s: float = 0.5) -> tuple[float, list]:
    """Reference mode: tick, answer the frame and land the move until `core` is no longer LOCALIZING (the 5-move
    count); returns the time and every action on the way."""
    from agent.core import Phase
    from agent.events import Move, MoveFinished, TimerFired

    seen_all: list = []
    for _ in range(20):
        if core.phase is not Phase.LOCALIZING:
            break
        out = answer(core, now, core.handle(TimerFired(now, "tick")), seen)
        if any(isinstance(a, Move) for a in out):
            out += core.handle(MoveFinished(now + 0.1))
        seen_all += out
        now += step_s
    return now, seen_all
