"""`hub replay --redrive DIR`: feed the inputs of logged FLS cores (agent.runtime.flight_log) to fresh cores and
compare, input by input, what they answer with what the originals answered (which is what they published, measured,
flew and timed). The core is deterministic and sans-IO, so any difference is a difference of code or configuration:
the tool turns a misbehaving networked show into a deterministic offline debugging session (change a core option
with `--core NAME=VALUE`, or the code, and see where the behaviour departs)."""

from __future__ import annotations

import heapq
import os
from collections.abc import Collection
from dataclasses import dataclass, field

from agent.config import with_options
from agent.core import FlsCore
from agent.events import Event, MessageReceived
from agent.protocol import Pose
from agent.runtime.flight_log import FlsFlight, decode_event, describe_action, encode_action, read_flight_logs
from agent.tree_poses import SwarmTrees


@dataclass
class RedriveReport:
    fls: int = 0
    events: int = 0
    outputs: int = 0
    differing: int = 0  # inputs whose answers differ
    fls_differing: int = 0
    first_difference: dict | None = None
    per_fls: dict[int, int] = field(default_factory=dict)  # fid -> inputs whose answers differ

    def as_dict(self) -> dict[str, object]:
        return {"fls": self.fls, "events": self.events, "outputs": self.outputs, "differing": self.differing,
                "fls_differing": self.fls_differing, "first_difference": self.first_difference}


def redrive(folder: str | os.PathLike[str], core_options: list[str] | None = None,
            fids: Collection[int] | None = None) -> RedriveReport:
    """Re-drive every FLS of the flight logs in `folder` (or only those in `fids`), each with its logged `CoreConfig`
    changed by `core_options` (`NAME=VALUE`, as `--core`).

    The FLSs' inputs are fed in time order, and a pose that several swarm-mates received at the same instant goes to
    those of them still answering as logged in one batch (`FlsCore.deliver_pose`, as the runtimes deliver it; a pose
    handed to one receiver at a time costs ~9× more, docs/BENCHMARKS.md). Cores are independent, so the answers are
    those of feeding each FLS alone; the first difference is the earliest in time (then by fid)."""
    report = RedriveReport()
    trees = SwarmTrees()
    messages: dict[bytes, object] = {}
    flights = dict(read_flight_logs(folder, None if fids is None else frozenset(fids)))
    if fids is not None and not flights:
        raise ValueError(f"{folder}: none of the FLSs asked for are in its flight logs")
    cores = {fid: FlsCore(f.assignment, with_options(f.config, core_options or []), trees)
             for fid, f in flights.items()}
    position = dict.fromkeys(flights, 0)  # each FLS's next input
    wrong = dict.fromkeys(flights, 0)
    report.fls = len(flights)
    due = [(f.steps[0][0][1], fid) for fid, f in flights.items() if f.steps]
    heapq.heapify(due)
    while due:
        now, fid = heapq.heappop(due)
        event = decode_event(flights[fid].steps[position[fid]][0], messages)
        group = [fid]
        if isinstance(event, MessageReceived) and isinstance(event.message, Pose) and wrong[fid] == 0:
            group += _same_pose(due, now, event.message, flights, position, wrong, messages)
        answers = _answer([cores[f] for f in group], event)
        for f, (got, failure) in zip(group, answers, strict=True):
            index = position[f]
            logged = flights[f].steps[index][1]
            report.events += 1
            report.outputs += len(logged)
            position[f] += 1
            if got != logged or failure is not None:
                wrong[f] += 1
                first = report.first_difference
                if first is None or (now, f) < (first["time_s"], first["fls"]):
                    report.first_difference = {
                        "fls": f, "input": index, "time_s": now, "event": type(event).__name__,
                        "logged": [describe_action(a) for a in logged],
                        "redriven": [describe_action(a) for a in got] if failure is None else [f"raised {failure}"]}
                if failure is not None:  # the rest of this FLS's inputs no longer fit the re-driven core
                    rest = flights[f].steps[position[f]:]
                    report.events += len(rest)
                    report.outputs += sum(len(actions) for _e, actions in rest)
                    wrong[f] += len(rest)
                    position[f] = len(flights[f].steps)
            steps = flights[f].steps
            if position[f] < len(steps):
                heapq.heappush(due, (steps[position[f]][0][1], f))
    for fid, count in wrong.items():
        if count:
            report.per_fls[fid] = count
            report.differing += count
            report.fls_differing += 1
    return report


def _same_pose(due: list[tuple[float, int]], now: float, pose: Pose, flights: dict[int, FlsFlight],
               position: dict[int, int], wrong: dict[int, int], messages: dict[bytes, object]) -> list[int]:
    """Take from `due` the FLSs whose next input is `pose` received at `now` too, and that still answer as logged
    (the originals handled it, so these cores will too: a departed core goes alone, and may raise alone)."""
    mates: list[int] = []
    others: list[tuple[float, int]] = []
    while due and due[0][0] == now:
        item = heapq.heappop(due)
        f = item[1]
        step = flights[f].steps[position[f]][0]
        if wrong[f] == 0 and step[0] == "message" and messages.get(step[2]) is pose:
            mates.append(f)
        else:
            others.append(item)
    for item in others:
        heapq.heappush(due, item)
    return mates


def _answer(cores: list[FlsCore], event: Event) -> list[tuple[list, str | None]]:
    """What each of `cores` answers to `event` (encoded actions, or why it raised)."""
    try:
        if len(cores) > 1:
            answered = dict(FlsCore.deliver_pose(cores, event.now, event.message))
            return [([encode_action(a) for a in answered.get(i, [])], None) for i in range(len(cores))]
        return [([encode_action(a) for a in cores[0].handle(event)], None)]
    except Exception as exc:  # a core that departed may not accept the logged inputs any more
        return [([], f"{type(exc).__name__}: {exc}")] * len(cores)
