"""`hub replay --redrive DIR`: feed the inputs of logged FLS cores (agent.runtime.flight_log) to fresh cores and
compare, input by input, what they answer with what the originals answered (which is what they published, measured,
flew and timed). The core is deterministic and sans-IO, so any difference is a difference of code or configuration:
the tool turns a misbehaving networked show into a deterministic offline debugging session (change a core option
with `--core NAME=VALUE`, or the code, and see where the behaviour departs)."""

from __future__ import annotations

import heapq
import os
from collections import deque
from collections.abc import Collection
from dataclasses import dataclass, field

from agent.config import CoreConfig, with_options
from agent.core import FlsCore
from agent.events import Event, MessageReceived
from agent.protocol import Pose
from agent.runtime.flight_log import FlightHeader, decode_event, describe_action, encode_action, read_flight_records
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

    The FLSs' inputs are fed in time order as the logs stream in (`read_flight_records`: memory holds the cores and
    one instant's inputs, not the logs), and a pose that several swarm-mates received at the same instant goes to
    those of them still answering as logged in one batch (`FlsCore.deliver_pose`, as the runtimes deliver it; a pose
    handed to one receiver at a time costs ~9× more, docs/BENCHMARKS.md). Cores are independent, so the answers are
    those of feeding each FLS alone; the first difference is the earliest in time (then by fid). An FLS that two
    processes hosted one after the other (a flight log each) is re-driven as two cores, one per flight."""
    options = core_options or []
    with_options(CoreConfig(), options)  # a bad option is named before any log is read
    run = _Redrive(options)
    instant: dict[FlightKey, deque[tuple[list, list]]] = {}
    now: float | None = None
    for fid, source, item in read_flight_records(folder, None if fids is None else frozenset(fids)):
        if isinstance(item, FlightHeader):
            run.host((fid, source), item)
            continue
        if item[0][1] != now:
            run.feed(now, instant)
            now, instant = item[0][1], {}
        instant.setdefault((fid, source), deque()).append(item)
    run.feed(now, instant)
    if fids is not None and not run.cores:
        raise ValueError(f"{folder}: none of the FLSs asked for are in its flight logs")
    return run.finish()


FlightKey = tuple[int, int]  # (fid, flight log file): an FLS's flight as one process hosted it


class _Redrive:
    """The fresh cores, one per flight, and what they answered so far."""

    def __init__(self, options: list[str]) -> None:
        self.options, self.trees, self.report = options, SwarmTrees(), RedriveReport()
        self.cores: dict[FlightKey, FlsCore] = {}
        self.position: dict[FlightKey, int] = {}  # each flight's next input
        self.wrong: dict[FlightKey, int] = {}
        self.raised: set[FlightKey] = set()  # re-driven cores that raised: their later inputs no longer fit them

    def host(self, flight: FlightKey, header: FlightHeader) -> None:
        self.cores[flight] = FlsCore(header.assignment, with_options(header.config, self.options), self.trees)
        self.position[flight], self.wrong[flight] = 0, 0

    def feed(self, now: float | None, instant: dict[FlightKey, deque[tuple[list, list]]]) -> None:
        """Every input of the instant `now` (per flight, in its order), by fid, a pose's receivers in one batch."""
        messages: dict[bytes, object] = {}  # the instant's decoded messages: a broadcast is logged once per receiver
        due = sorted(instant)
        while due:
            flight = heapq.heappop(due)
            step = instant[flight].popleft()
            group, steps = [flight], [step]
            if flight in self.raised:
                self._count(flight, step[1], differs=True)
            else:
                event = decode_event(step[0], messages)
                if isinstance(event, MessageReceived) and isinstance(event.message, Pose) and self.wrong[flight] == 0:
                    mates = [f for f in due if self.wrong[f] == 0 and f not in self.raised
                             and instant[f][0][0][0] == "message" and instant[f][0][0][2] == step[0][2]]
                    for f in mates:
                        due.remove(f)
                        steps.append(instant[f].popleft())
                    group += mates
                    heapq.heapify(due)
                answers = _answer([self.cores[f] for f in group], event)
                for f, (_event, logged), (got, failure) in zip(group, steps, answers, strict=True):
                    differs = got != logged or failure is not None
                    if differs:
                        self._first_difference(f, now, event, logged, got, failure)
                    self._count(f, logged, differs)
                    if failure is not None:
                        self.raised.add(f)
            for f in group:
                if instant[f]:
                    heapq.heappush(due, f)

    def _count(self, flight: FlightKey, logged: list, differs: bool) -> None:
        report = self.report
        report.events += 1
        report.outputs += len(logged)
        self.position[flight] += 1
        self.wrong[flight] += differs

    def _first_difference(self, flight: FlightKey, now: float, event: Event, logged: list, got: list,
                          failure: str | None) -> None:
        first, fid = self.report.first_difference, flight[0]
        if first is None or (now, fid) < (first["time_s"], first["fls"]):
            self.report.first_difference = {
                "fls": fid, "input": self.position[flight], "time_s": now, "event": type(event).__name__,
                "logged": [describe_action(a) for a in logged],
                "redriven": [describe_action(a) for a in got] if failure is None else [f"raised {failure}"]}

    def finish(self) -> RedriveReport:
        report = self.report
        report.fls = len({fid for fid, _source in self.cores})
        for (fid, _source), count in self.wrong.items():
            if count:
                report.per_fls[fid] = report.per_fls.get(fid, 0) + count
                report.differing += count
        report.fls_differing = len(report.per_fls)
        return report


def _answer(cores: list[FlsCore], event: Event) -> list[tuple[list, str | None]]:
    """What each of `cores` answers to `event` (encoded actions, or why it raised)."""
    try:
        if len(cores) > 1:
            answered = dict(FlsCore.deliver_pose(cores, event.now, event.message))
            return [([encode_action(a) for a in answered.get(i, [])], None) for i in range(len(cores))]
        return [([encode_action(a) for a in cores[0].handle(event)], None)]
    except Exception as exc:  # a core that departed may not accept the logged inputs any more
        return [([], f"{type(exc).__name__}: {exc}")] * len(cores)
