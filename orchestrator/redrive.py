"""`hub replay --redrive DIR`: feed the inputs of logged FLS cores (agent.runtime.flight_log) to fresh cores and
compare, input by input, what they answer with what the originals answered (which is what they published, measured,
flew and timed). The core is deterministic and sans-IO, so any difference is a difference of code or configuration:
the tool turns a misbehaving networked show into a deterministic offline debugging session (change a core option
with `--core NAME=VALUE`, or the code, and see where the behaviour departs)."""

from __future__ import annotations

import os
from collections.abc import Collection
from dataclasses import dataclass, field

from agent.config import with_options
from agent.core import FlsCore
from agent.runtime.flight_log import decode_event, describe_action, encode_action, read_flight_logs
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
    """Re-drive every FLS of the flight logs in `folder` (or only those in `fids`: each FLS re-drives on its own, so
    a few are quicker to look at), each with its logged `CoreConfig` changed by `core_options` (`NAME=VALUE`, as
    `--core`)."""
    report = RedriveReport()
    trees = SwarmTrees()
    messages: dict[bytes, object] = {}
    for fid, flight in read_flight_logs(folder, None if fids is None else frozenset(fids)):
        core = FlsCore(flight.assignment, with_options(flight.config, core_options or []), trees)
        report.fls += 1
        wrong = 0
        for index, (event_item, logged) in enumerate(flight.steps):
            event = decode_event(event_item, messages)
            report.events += 1
            report.outputs += len(logged)
            try:
                got = [encode_action(a) for a in core.handle(event)]
                failure = None
            except Exception as exc:  # a core that departed may not accept the logged inputs any more
                got, failure = [], f"{type(exc).__name__}: {exc}"
            if got == logged and failure is None:
                continue
            wrong += 1
            if report.first_difference is None:
                report.first_difference = {
                    "fls": fid, "input": index, "time_s": event.now, "event": type(event).__name__,
                    "logged": [describe_action(a) for a in logged],
                    "redriven": [describe_action(a) for a in got] if failure is None else [f"raised {failure}"]}
            if failure is not None:  # the rest of this FLS's inputs no longer fit the re-driven core
                rest = flight.steps[index + 1:]
                report.events += len(rest)
                report.outputs += sum(len(actions) for _e, actions in rest)
                wrong += len(rest)
                break
        if wrong:
            report.per_fls[fid] = wrong
            report.differing += wrong
            report.fls_differing += 1
    if fids is not None and report.fls == 0:
        raise ValueError(f"{folder}: none of the FLSs asked for are in its flight logs")
    return report
