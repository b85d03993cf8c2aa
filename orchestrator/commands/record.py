"""hub record: record every message of a running show (and its liveliness) to an MCAP file."""

from __future__ import annotations

import argparse

from agent.zenoh_flags import add_zenoh_arguments

HELP = "record every message of a show over Zenoh to an MCAP file (ends at the show's stop, --duration or a signal)"
PLAN_WAIT_S = 10.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("-o", "--output", required=True, metavar="RUN.mcap", help="MCAP file to write")
    parser.add_argument("--show", required=True, help="show name: the key prefix swarical/<show>/")
    parser.add_argument("--duration", type=float, help="stop recording after this many seconds")
    parser.add_argument("--wait", type=float, default=0.0, metavar="S",
                        help="seconds to wait for the router and then for the hub's plan (default 0: no router is an "
                             f"error at once; the plan is waited for {PLAN_WAIT_S:g} s at least)")
    parser.add_argument("--keep-going", action="store_true",
                        help="do not end when the show stops (record until --duration or a signal)")
    add_zenoh_arguments(parser, default_mode="client")


def run(args: argparse.Namespace) -> int:
    import sys
    import threading
    import time

    from agent import keys
    from agent.zenoh_config import flags_from_args, open_session
    from orchestrator.presence import Presence
    from orchestrator.recorder import Recorder, RecordingLost
    from orchestrator.serve import LEAVE_TIMEOUT_S
    from orchestrator.tap import Tap, TapSample
    from swarical.errors import UserError
    from swarical.stop_signals import WRITER_STOP_GRACE_S, on_stop_signal

    if not args.wait >= 0:
        raise UserError(f"--wait {args.wait}: expected a number of seconds >= 0")
    try:
        prefix = keys.show_prefix(args.show)
    except ValueError as exc:
        raise UserError(f"--show: {exc}") from None
    stop = threading.Event()
    stop_seen = threading.Event()
    on_stop_signal(stop.set, grace_s=WRITER_STOP_GRACE_S)

    class StopWatcher:
        def on_sample(self, sample: TapSample) -> None:
            if sample.key == keys.control(args.show, "stop"):
                stop_seen.set()

    lost: RecordingLost | None = None
    session = open_session(flags_from_args(args), args.wait)
    try:
        presence = Presence(f"{prefix}/alive")
        recorder = Recorder(args.output, None, {"show": args.show, "recorder": "hub record",
                                                 "started_unix_ns": str(time.time_ns())})
        tap = Tap(session, args.show, [recorder, presence, StopWatcher()])
        recorder.start()
        tap.start()
        print(f"hub: recording {keys.everything(args.show)} to {args.output}", file=sys.stderr, flush=True)
        end = None if args.duration is None else time.monotonic() + args.duration
        try:
            # The plan is asked for while recording runs, for as long as the show may take to come, but never past
            # the recording's own end (--duration, a stop signal, the show's stop).
            plan_wait_s = max(PLAN_WAIT_S, args.wait)
            if args.duration is not None:
                plan_wait_s = min(plan_wait_s, args.duration)
            _fetch_plan(session, args.show, recorder, lambda: stop.is_set() or stop_seen.is_set(), plan_wait_s)
            while not stop.wait(0.1):
                if end is not None and time.monotonic() >= end:
                    break
                if stop_seen.is_set() and not args.keep_going:
                    presence.wait_until(lambda alive: not alive or stop.is_set(), LEAVE_TIMEOUT_S)
                    break
        finally:
            tap.stop()
            try:
                counts = recorder.stop()
            except RecordingLost as exc:
                lost = exc
    finally:
        session.close()
    if lost is not None:
        print(f"hub: error: {lost}", file=sys.stderr)
        return 1
    print(f"hub: recorded {counts['written']} of {counts['seen']} messages to {args.output} "
          f"({counts['unwritable']} unwritable)", file=sys.stderr)
    return 0


def _fetch_plan(session, show: str, recorder, ended, wait_s: float) -> None:
    """Ask the hub for the plan file and summary (while recording already runs) and hand them to the recorder."""
    import sys
    import time

    from agent import keys
    from agent.protocol import PlanMeta, ProtocolError, decode
    from agent.show_config import InvalidShowConfig, from_meta

    deadline = time.monotonic() + wait_s
    while time.monotonic() < deadline and not ended():
        for reply in session.get(keys.plan_file(show), timeout=2.0):
            if reply.ok is not None:
                recorder.set_plan(reply.ok.payload.to_bytes())
                for meta_reply in session.get(keys.plan_meta(show), timeout=2.0):
                    try:
                        meta = decode(meta_reply.ok.payload.to_bytes()) if meta_reply.ok is not None else None
                    except ProtocolError:
                        meta = None
                    if isinstance(meta, PlanMeta):
                        try:
                            show_manifest = from_meta(meta).manifest()
                        except InvalidShowConfig:
                            show_manifest = {}
                        recorder.add_manifest(plan_digest=meta.digest, fls=str(meta.fls), **show_manifest)
                return
        time.sleep(0.2)
    print(f"hub: warning: nothing answered {keys.plan_file(show)} within {wait_s:g} s; recording without the "
          "plan attachment", file=sys.stderr)
