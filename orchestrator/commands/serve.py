"""hub serve: serve a plan over Zenoh and run the show with agents (optionally recording it to MCAP)."""

from __future__ import annotations

import argparse

from agent.zenoh_flags import add_zenoh_arguments

HELP = "serve a plan over Zenoh and run the show with `agent` processes (router on tcp/127.0.0.1:7447 by default)"

EXIT_NOBODY_JOINED = 1  # a show nobody flew is a failed show, not a user error
EXIT_RECORDING_LOST = 1


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from agent.show_config import add_show_arguments  # numpy and the FLS core: only for this command

    parser.add_argument("plan", metavar="PLAN",
                        help="plan file (.npz from `hub plan`) or a built-in such as builtin:grid")
    parser.add_argument("--show", required=True, help="show name: the key prefix swarical/<show>/")
    parser.add_argument("--record", metavar="RUN.mcap", help="record every message of the show to this MCAP file")
    parser.add_argument("--duration", type=float, default=30.0, help="seconds from deploy to stop (default 30)")
    parser.add_argument("--expect", type=int, help="FLSs to wait for before deploying (default: all of the plan)")
    parser.add_argument("--join-timeout", type=float, default=60.0,
                        help="seconds to wait for them; then say who is missing and deploy those present (default 60)")
    parser.add_argument("--dispatchers", default="0,0,0",
                        help="dispatcher positions in metres, 'x,y,z;x,y,z;...' (default: one at the origin)")
    parser.add_argument("--dispatch-rate", type=float, default=0.0,
                        help="FLSs each dispatcher launches per second (default 0: all at once, as the simulator)")
    add_show_arguments(parser)
    parser.add_argument("--progress", type=float, default=1.0, help="seconds between progress lines (default 1)")
    parser.add_argument("--foxglove", type=int, metavar="PORT",
                        help="serve the show live to Foxglove (WebSocket) on 127.0.0.1:PORT (docs/DEPLOY.md)")
    parser.add_argument("--foxglove-rate", type=float, default=5.0, metavar="HZ",
                        help="updates per second of the live view's FLS and metric channels (default 5)")
    parser.add_argument("--wait", type=float, default=0.0, metavar="S",
                        help="as a client: seconds to wait for the router to answer (default 0: fail at once)")
    add_zenoh_arguments(parser, default_mode="router")


def run(args: argparse.Namespace) -> int:
    import sys
    import threading
    from pathlib import Path

    from agent.id_ranges import format_ids
    from agent.show_config import from_args
    from agent.zenoh_config import flags_from_args
    from orchestrator.dispatch import parse_dispatchers
    from orchestrator.plan_source import load_plan_source
    from orchestrator.serve import ShowSettings, serve
    from swarical.errors import UserError
    from swarical.stop_signals import WRITER_STOP_GRACE_S, on_stop_signal

    if args.duration < 0 or args.join_timeout < 0 or args.dispatch_rate < 0 or args.wait < 0 or args.progress <= 0:
        raise UserError("--duration, --join-timeout, --dispatch-rate and --wait must be >= 0 and --progress > 0")
    if args.foxglove is not None and not 0 <= args.foxglove <= 65535:
        raise UserError(f"--foxglove {args.foxglove}: expected a TCP port (0 picks a free one)")
    if not 0 < args.foxglove_rate <= 100:
        raise UserError(f"--foxglove-rate {args.foxglove_rate}: expected updates per second in (0, 100]")
    source = load_plan_source(args.plan)
    plan = source.plan
    config = from_args(args, plan.sensor.camera)
    expect = plan.fls_count if args.expect is None else args.expect
    if not 0 <= expect <= plan.fls_count:
        raise UserError(f"--expect {args.expect}: the plan has {plan.fls_count} FLSs")
    settings = ShowSettings(
        show=args.show, plan=plan, plan_bytes=source.plan_bytes, plan_digest=source.digest,
        flags=flags_from_args(args), dispatchers=parse_dispatchers(args.dispatchers),
        rate_hz=args.dispatch_rate, config=config,
        duration_s=args.duration, expect=expect, join_timeout_s=args.join_timeout,
        record=Path(args.record) if args.record else None, progress_period_s=args.progress, wait_s=args.wait,
        foxglove_port=args.foxglove, foxglove_rate_hz=args.foxglove_rate,
        manifest={"plan": args.plan, "dispatchers": args.dispatchers})
    stop = threading.Event()
    on_stop_signal(stop.set, grace_s=WRITER_STOP_GRACE_S)
    try:
        from agent.keys import show_prefix

        show_prefix(args.show)
    except ValueError as exc:
        raise UserError(f"--show: {exc}") from None
    from orchestrator.recorder import RecordingLost

    try:
        result = serve(settings, stop)
    except RecordingLost as exc:
        print(f"hub: error: {exc}", file=sys.stderr)
        return EXIT_RECORDING_LOST
    print(f"hub: show {args.show!r}: {result.joined} FLS(s) joined"
          + (f", missing {len(result.missing)}" if result.missing else "")
          + (f", {result.rejoins} re-join(s)" if result.rejoins else "")
          + (f", {len(result.failed)} failed ({format_ids(result.failed)})" if result.failed else "")
          + ("; ended by signal (agents left running)" if result.interrupted else "; stopped"), file=sys.stderr)
    if result.recorder_counts is not None:
        c = result.recorder_counts
        print(f"hub: recorded {c['written']} of {c['seen']} messages to {args.record} ({c['unwritable']} unwritable)",
              file=sys.stderr)
    if result.joined == 0 and expect > 0 and not result.interrupted:
        print(f"hub: error: nobody joined show {args.show!r} within --join-timeout {args.join_timeout:g} s (start "
              f"`agent --ids 0-{plan.fls_count - 1} --show {args.show}`)", file=sys.stderr)
        return EXIT_NOBODY_JOINED
    return 0
