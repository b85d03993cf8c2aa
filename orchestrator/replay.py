"""Replaying a recorded show: its metrics and plots again (the metrics and report modules, from the log alone), or its
messages back onto Zenoh at its original timing (or `speed` times faster), liveliness included.

Every message goes out on its original key with its original payload and publish-time attachment, paced by its log
time; `alive/<fid>` entries become liveliness tokens again (declared on `put`, dropped on `delete`), and the plan is
served on `plan/file` as the hub would, so a live viewer or a new recorder sees the show as it happened.
"""

from __future__ import annotations

import json
import os
import threading
import time
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from agent.wire import publish_time_attachment
from orchestrator.tap import ALIVE_DELETE, ALIVE_PUT
from swarical.files import staged_directory
from swarical.mcap_log import LoggedMessage


@dataclass(frozen=True)
class RepublishCounts:
    messages: int
    liveliness: int
    duration_s: float


def republish(session, messages: Iterable[LoggedMessage], speed: float, stop: threading.Event,
              plan: tuple[str, bytes] | None = None) -> RepublishCounts:
    """Publish `messages` (in log-time order) on `session`; `stop` ends it early.

    `plan` (key, plan file bytes): answered meanwhile, as the hub would, so a new recorder attaches the plan too.
    """
    import zenoh

    if speed <= 0:
        raise ValueError("speed must be positive")
    queryable = None
    if plan is not None:
        plan_key, plan_bytes = plan
        queryable = session.declare_queryable(plan_key, lambda query: query.reply(plan_key, plan_bytes))
    tokens: dict[str, object] = {}
    liveliness = session.liveliness()
    sent = changes = 0
    start = time.monotonic()
    first_ns = None
    try:
        for m in messages:
            if first_ns is None:
                first_ns = m.log_ns
            due = start + (m.log_ns - first_ns) / 1e9 / speed
            if stop.wait(max(0.0, due - time.monotonic())):
                break
            if "/alive/" in m.key and m.payload in (ALIVE_PUT, ALIVE_DELETE):
                token = tokens.pop(m.key, None)
                if token is not None:
                    token.undeclare()
                if m.payload == ALIVE_PUT:
                    tokens[m.key] = liveliness.declare_token(m.key)
                changes += 1
                continue
            session.put(m.key, m.payload, congestion_control=zenoh.CongestionControl.BLOCK,
                        attachment=publish_time_attachment(m.publish_ns))
            sent += 1
    finally:
        for token in tokens.values():
            token.undeclare()
        if queryable is not None:
            queryable.undeclare()
    return RepublishCounts(sent, changes, time.monotonic() - start)


def recompute(log: str | os.PathLike[str], directory: str | os.PathLike[str]) -> list[Path]:
    """The run's metrics (`metrics.json`, as `hub metrics --json`) and plots (as `hub report`) from the log alone."""
    from orchestrator.metrics import compute_metrics
    from orchestrator.report import write_report

    metrics, plan = compute_metrics(os.fspath(log))
    out = Path(directory)
    with staged_directory(out) as stage:  # all of it or nothing
        (stage / "metrics.json").write_text(json.dumps(metrics.as_json()))
        names = [p.name for p in write_report([(Path(log).stem, metrics, plan)], stage)]
    return [out / "metrics.json", *(out / name for name in names)]


def default_output_dir(path: str | os.PathLike[str]) -> str:
    """`runs/x.mcap` -> `runs/x.replay`: where the recomputed metrics and plots go unless told otherwise."""
    root, _ = os.path.splitext(os.fspath(path))
    return root + ".replay"
