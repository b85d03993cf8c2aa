"""Metrics of a run, from its MCAP log alone (simulated or recorded: one code path).

Positions over time are rebuilt from the `world/<fid>` channels (the bodies' truth: a `World` when a move starts and
ends, or, recorded from agents, one `Flight` per move, whose end comes from its profile); the ground truth is the
attached plan. Hausdorff and Chamfer follow SPEC.md 4.4: translate the estimated cloud E
so that its centroid matches the ground truth P, then
  HD = max(max_e min_p |e − p|, max_p min_e |p − e|)
  CD = mean_p min_e |p − e|² + mean_e min_p |e − p|²   (squared, as the paper; `cd_mm` is the non-squared mean)
with KD-trees. As the reference, an FLS enters E once it has landed at least once, and P holds the targets of the FLSs
deployed so far; dark FLSs count unless `include_dark` is False. A recording begun mid-show (a restarted hub's) first
hears a flown FLS at rest (`World.flown`): it has landed, and counts from then on.

The shape as it is lit: a failed FLS (the hub's `Fault` records on `fault/<fid>`, orchestrator.failures; the
simulator's injected failures) lights nothing, so it leaves E from the instant it failed until it comes back, while its
target stays in P: the hole it leaves shows in HD and CD. A dark spot lights nothing either, so it is in P only while
an FLS that has not failed holds it: an empty one (its relay failed, or stood in for a lit role) is no hole in the lit
shape. Without failures every dark spot is held, and P is the reference's. `failed` counts the FLSs failed at the end
of the run, and `survivors_hd_mm` is the final HD of the others to their own targets (how well the rest held its
shape). Hot standbys (issue 11): a reserve standby lights nothing and its reserve spot is no part of P; once a
`Takeover` record (`takeover/<fid>`) gives it a failed FLS's role it enters E (if the role lights, or dark FLSs count),
so the hole closes as it reaches the role's target; `replaced` counts the takeovers. A `Role` record (`role/<fid>`)
puts its FLS in the slot it names from then on: an FLS back after a standby took its role stands down to a reserve's
slot and lights nothing there (orchestrator.standby_roles). A failed FLS whose pose or status is recorded later is
back from then on, with or without a `Fault` saying so: a hub restarted while the FLS was cut off knows nothing of its
failure, so it never announces its return.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from agent.body import flight_time_between
from agent.protocol import Fault, Flight, ProtocolError, Role, Takeover, World, decode
from planner.plan import Plan
from planner.plan_file import plan_from_bytes
from swarical.errors import UserError
from swarical.mcap_log import read_messages, read_plan_bytes
from swarical.portable import length

DEFAULT_INTERVAL_S = 0.25
CONVERGENCE_BAND = 0.05


@dataclass(frozen=True)
class Trajectories:
    """Every truth record of a log (a `World`, or a networked flight's `Flight`: its start and, when its profile
    says, its end), in time order: t (k,)
    seconds from the first record, fid (k,), position (k, 3) metres, moving (k,) bool, flown (k,) bool (the body had
    flown before: `World.flown`). Plus message counts by kind, how
    many payloads could not be decoded, and `end_s`, the time of the log's last message of any kind on the same clock
    (a run that went quiet still lasted until then). `faults`: (t, fid, failed) of every `Fault` record,
    `takeovers`: (t, failed, standby) of every `Takeover`, `roles`: (t, fid, sid, index of fid in the swarm's members)
    of every `Role`, in time order."""

    t: np.ndarray
    fid: np.ndarray
    position: np.ndarray
    moving: np.ndarray
    flown: np.ndarray
    counts: dict[str, int]
    malformed: int
    end_s: float
    faults: tuple[tuple[float, int, bool], ...] = ()
    takeovers: tuple[tuple[float, int, int], ...] = ()
    roles: tuple[tuple[float, int, int, int], ...] = ()


def read_trajectories(path: str, fls_count: int) -> Trajectories:
    t, fid, pos, moving, flown = [], [], [], [], []
    counts: Counter[str] = Counter()
    malformed = 0
    start: int | None = None
    last_ns = 0
    faults: list[tuple[int, int, bool]] = []
    takeovers: list[tuple[int, int, int]] = []
    roles: list[tuple[int, int, int, int]] = []
    down: set[int] = set()  # failed by the Fault records so far
    landings: list[tuple[int, int, tuple[float, float, float]]] = []  # each Flight's end: (ns, fid, where)
    for logged in read_messages(path):
        last_ns = max(last_ns, logged.publish_ns)
        kind = _kind_of(logged.key)
        if kind == "fault":
            fault = _hub_record(logged.payload, fls_count, Fault)
            if fault is None:
                malformed += 1
                continue
            faults.append((logged.publish_ns, fault.fid, fault.failed))
            (down.add if fault.failed else down.discard)(fault.fid)
        elif down and (kind == "pose" or kind == "status"):  # heard again: back (a hub restarted meanwhile forgot)
            back = _fid_in_key(logged.key)
            if back in down:
                faults.append((logged.publish_ns, back, False))
                down.discard(back)
        if kind == "takeover":
            takeover = _hub_record(logged.payload, fls_count, Takeover)
            if takeover is None or not -1 <= takeover.standby < fls_count:
                malformed += 1
                continue
            if takeover.standby < 0:
                continue  # a vacancy notice (a reserve failed): nothing is replaced, the shape does not change
            takeovers.append((logged.publish_ns, takeover.failed, takeover.standby))
        if kind == "role":
            role = _hub_record(logged.payload, fls_count, Role)
            if role is None:
                malformed += 1
                continue
            roles.append((logged.publish_ns, role.fid, role.sid, role.members.index(role.fid)))
        if kind != "world":
            counts[kind] += 1
            continue
        try:
            message = decode(logged.payload)
        except ProtocolError:
            malformed += 1
            continue
        if isinstance(message, Flight):  # a networked flight's start (agent.node): where it leaves from, moving
            position, flying, has_flown = message.start, True, True
        elif isinstance(message, World):
            position, flying, has_flown = message.position, message.moving, message.flown
        else:
            malformed += 1
            continue
        if not 0 <= message.src < fls_count:
            malformed += 1
            continue
        counts[message.KIND] += 1
        start = logged.publish_ns if start is None else start
        t.append((logged.publish_ns - start) / 1e9)
        fid.append(message.src)
        pos.append(position)
        moving.append(flying)
        flown.append(has_flown)
        if isinstance(message, Flight):  # its end, which the node does not send: the profile says when
            ends_ns = logged.publish_ns + round(flight_time_between(message.start, message.destination) * 1e9)
            landings.append((ends_ns, message.src, message.destination))
    for ns, src, destination in landings:  # (a flight still on its way when the log ends has not landed in it)
        if ns <= last_ns:
            t.append((ns - start) / 1e9)
            fid.append(src)
            pos.append(destination)
            moving.append(False)
            flown.append(True)
    order = np.argsort(t, kind="stable") if landings else slice(None)
    return Trajectories(np.array(t, dtype=float)[order], np.array(fid, dtype=np.int64)[order],
                        np.array(pos, dtype=float).reshape(-1, 3)[order], np.array(moving, dtype=bool)[order],
                        np.array(flown, dtype=bool)[order], dict(counts),
                        malformed, 0.0 if start is None else max(0.0, (last_ns - start) / 1e9),
                        tuple(sorted(((ns - (start or 0)) / 1e9, fid, failed) for ns, fid, failed in faults)),
                        tuple(sorted(((ns - (start or 0)) / 1e9, f, s) for ns, f, s in takeovers)),
                        tuple(sorted(((ns - (start or 0)) / 1e9, f, sid, i) for ns, f, sid, i in roles)))


def _hub_record(payload: bytes, fls_count: int,
               kind: type[Fault] | type[Takeover] | type[Role]) -> Fault | Takeover | Role | None:
    """The `Fault`, `Takeover` or `Role` record in `payload`, or None if it is not a valid one of this show's FLSs."""
    try:
        message = decode(payload)
    except ProtocolError:
        return None
    fid = getattr(message, "failed" if kind is Takeover else "fid", -1)
    return message if isinstance(message, kind) and 0 <= fid < fls_count else None


def _fid_in_key(key: str) -> int:
    """The sender of a `.../pose/<fid>` or `.../status/<fid>` key (-1 if the last chunk is not an id)."""
    last = key.rpartition("/")[2]
    return int(last) if last.isdigit() else -1


def _kind_of(key: str) -> str:
    """The message kind a key carries: `.../swarm/<sid>/pose/<fid>` → pose, `.../fls/<fid>/notify` → notify, ..."""
    parts = key.split("/")
    if len(parts) < 3:
        return "other"
    head = parts[2]
    if head == "swarm" and len(parts) >= 5:
        return parts[4]
    if head == "fls" and len(parts) >= 5:
        return parts[4]
    return head


def hausdorff_chamfer(estimated: np.ndarray, truth: np.ndarray) -> tuple[float, float, float]:
    """(HD m, CD m² squared, CD m non-squared mean) after centroid alignment (SPEC.md 4.4)."""
    e = estimated + (truth.mean(axis=0) - estimated.mean(axis=0))
    d_e, _ = cKDTree(truth).query(e)
    d_p, _ = cKDTree(e).query(truth)
    hd = max(float(d_e.max()), float(d_p.max()))
    cd2 = float(np.mean(d_p**2) + np.mean(d_e**2))
    cd = float(np.mean(d_p) + np.mean(d_e))
    return hd, cd2, cd


@dataclass(frozen=True)
class RunMetrics:
    t_s: np.ndarray
    hd_m: np.ndarray
    cd_m2: np.ndarray
    cd_m: np.ndarray
    parent_within: np.ndarray  # fraction of FLSs with a parent whose true distance to it is within `sight_m`
    distance_m: np.ndarray  # (N,) flown per FLS (deployment included)
    final_positions: np.ndarray  # (N, 3) NaN rows for FLSs that never landed
    counts: dict[str, int]
    malformed: int
    failed: tuple[int, ...] = ()  # FLSs failed at the end of the run (they light nothing)
    survivors_hd_m: float | None = None  # final HD of the FLSs not failed to their own targets (how well they held)
    replaced: int = 0  # roles of failed FLSs a standby took (`Takeover` records)

    def convergence_s(self) -> float | None:
        """First sample time from which the HD stays within 5 % of its final value."""
        valid = ~np.isnan(self.hd_m)
        if not valid.any():
            return None
        final = self.hd_m[valid][-1]
        outside = valid & (np.abs(self.hd_m - final) > CONVERGENCE_BAND * final)
        if not outside.any():
            return float(self.t_s[valid][0])
        last = int(np.flatnonzero(outside)[-1])
        return float(self.t_s[last + 1]) if last + 1 < len(self.t_s) else None

    def as_json(self) -> dict:
        valid = ~np.isnan(self.hd_m)
        final = {"hd_mm": None, "cd_mm2": None, "cd_mm": None}
        if valid.any():
            k = int(np.flatnonzero(valid)[-1])
            final = {"hd_mm": self.hd_m[k] * 1e3, "cd_mm2": self.cd_m2[k] * 1e6, "cd_mm": self.cd_m[k] * 1e3}
        d = self.distance_m
        return {
            "final": final,
            "series": {"t_s": self.t_s.tolist(), "hd_mm": _mm(self.hd_m, 1e3), "cd_mm2": _mm(self.cd_m2, 1e6),
                       "parent_within": [None if math.isnan(x) else x for x in self.parent_within.tolist()]},
            "convergence_s": self.convergence_s(),
            "distance_m": {"total": float(d.sum()), "mean": float(d.mean()), "min": float(d.min()),
                           "max": float(d.max())},
            "messages": dict(sorted(self.counts.items())),
            "malformed": self.malformed,
            "failed": len(self.failed),
            "failed_fids": list(self.failed),
            "replaced": self.replaced,
            "survivors_hd_mm": None if self.survivors_hd_m is None else self.survivors_hd_m * 1e3,
        }


def _mm(values: np.ndarray, factor: float) -> list[float | None]:
    return [None if math.isnan(v) else v * factor for v in values.tolist()]


def compute_metrics(path: str, interval_s: float = DEFAULT_INTERVAL_S, include_dark: bool = True,
                    sight_m: float = 0.2) -> tuple[RunMetrics, Plan]:
    """Metrics of the log at `path`, sampled every `interval_s` virtual (or recorded) seconds."""
    if not (interval_s > 0 and math.isfinite(interval_s)):
        raise UserError(f"--interval {interval_s}: expected a positive number of seconds")
    plan, tr = read_run(path)
    return measure_run(plan, tr, interval_s, include_dark, sight_m), plan


def read_run(path: str) -> tuple[Plan, Trajectories]:
    """The plan attached to the log at `path` and every World record in it (one pass over the file)."""
    plan = plan_from_bytes(read_plan_bytes(path), f"{path} (attached plan)")
    tr = read_trajectories(path, plan.fls_count)
    if tr.t.size == 0:
        raise UserError(f"{path}: no world/ messages (nothing to measure positions from)")
    return plan, tr


def measure_run(plan: Plan, tr: Trajectories, interval_s: float = DEFAULT_INTERVAL_S, include_dark: bool = True,
                sight_m: float = 0.2) -> RunMetrics:
    """The metrics of trajectories already read (see `read_run`), sampled every `interval_s` seconds."""
    n = plan.fls_count
    keep = np.ones(n, dtype=bool) if include_dark else ~plan.dark
    truth = plan.positions
    position = np.full((n, 3), np.nan)
    last = np.full((n, 3), np.nan)  # last known position, to add up the distance flown
    deployed = np.zeros(n, dtype=bool)
    landed = np.zeros(n, dtype=bool)
    distance = np.zeros(n)
    children = np.flatnonzero(plan.parent >= 0)
    end = max(float(tr.t[-1]), tr.end_s)
    samples = np.arange(0.0, end + interval_s / 2, interval_s)
    hd = np.full(samples.size, np.nan)
    cd2 = np.full(samples.size, np.nan)
    cd = np.full(samples.size, np.nan)
    within = np.full(samples.size, np.nan)
    failed = np.zeros(n, dtype=bool)
    role = np.arange(n)  # the plan id whose target each FLS holds (a standby takes over a failed FLS's)
    lights = keep & ~plan.standby  # a reserve standby lights nothing, nor is its spot part of the shape
    shape = keep & ~plan.standby
    k = kf = kt = kr = 0
    for j, ts in enumerate(samples):
        while kf < len(tr.faults) and tr.faults[kf][0] <= ts + 1e-12:
            _, f, down = tr.faults[kf]
            failed[f] = down
            kf += 1
        while kt < len(tr.takeovers) and tr.takeovers[kt][0] <= ts + 1e-12:
            _, f, s = tr.takeovers[kt]
            role[s] = role[f]
            lights[s] = keep[role[f]]
            kt += 1
        while kr < len(tr.roles) and tr.roles[kr][0] <= ts + 1e-12:
            _, f, sid, i = tr.roles[kr]
            slots = plan.members(sid) if sid < plan.swarm_count else ()
            if i < len(slots):  # (a record of another plan's swarm puts nobody anywhere)
                role[f] = slots[i]
                lights[f] = keep[role[f]] and not plan.standby[role[f]]
            kr += 1
        while k < tr.t.size and tr.t[k] <= ts + 1e-12:
            f = tr.fid[k]
            p = tr.position[k]
            if not np.isnan(last[f, 0]):
                distance[f] += length(p - last[f])
            last[f] = p
            if tr.moving[k]:
                deployed[f] = True
            elif deployed[f] or tr.flown[k]:  # (flown: it landed before the recording began)
                deployed[f] = landed[f] = True
                position[f] = p
            k += 1
        e_mask = landed & lights & ~failed
        held = np.zeros(n, dtype=bool)
        held[role[~failed]] = True  # the slots an FLS that has not failed holds
        if e_mask.sum() > 1:
            hd[j], cd2[j], cd[j] = hausdorff_chamfer(position[e_mask], truth[deployed & shape & (held | ~plan.dark)])
        both = landed[children] & landed[plan.parent[children]]
        if both.any():
            gap = np.linalg.norm(position[children[both]] - position[plan.parent[children[both]]], axis=1)
            within[j] = float(np.mean(gap <= sight_m))
    alive = landed & lights & ~failed
    survivors = (hausdorff_chamfer(position[alive], truth[role[alive]])[0] if failed.any() and alive.sum() > 1
                 else None)
    return RunMetrics(samples, hd, cd2, cd, within, distance, position, tr.counts, tr.malformed,
                      tuple(int(f) for f in np.flatnonzero(failed)), survivors, len(tr.takeovers))
