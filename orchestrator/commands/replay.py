"""hub replay: recompute a recorded show's metrics and plots, or play its messages back onto Zenoh."""

from __future__ import annotations

import argparse

from agent.zenoh_flags import add_zenoh_arguments

HELP = ("recompute a recording's metrics and plots; --republish plays it back onto Zenoh at its original timing; "
        "--foxglove writes a Foxglove-viewable MCAP; --redrive DIR feeds flight logs to fresh FLS cores")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("log", metavar="RUN.mcap", nargs="?",
                        help="a recording (hub serve --record, hub record) or simulation")
    parser.add_argument("--redrive", metavar="DIR",
                        help="instead: feed the flight logs in DIR (agent/hub simulate --flight-log) to fresh cores "
                        "and compare what they answer with what the originals did")
    parser.add_argument("--core", metavar="NAME=VALUE", action="append", default=[],
                        help="with --redrive: change one option of the re-driven cores; repeatable")
    parser.add_argument("--ids", metavar="LIST",
                        help="with --redrive: only these FLSs, e.g. 0-49,60 (default: every FLS in the logs)")
    parser.add_argument("--json", action="store_true", help="with --redrive: print the comparison as JSON")
    parser.add_argument("-o", "--output", help="directory for the metrics and plots (default: RUN.replay/)")
    parser.add_argument("--republish", action="store_true", help="publish the recorded messages onto Zenoh instead")
    parser.add_argument("--foxglove", metavar="VIEW.mcap",
                        help="write a Foxglove view instead: targets, tree links, FLS positions, HD as JSON channels")
    parser.add_argument("--rate", type=float, default=10.0, metavar="HZ",
                        help="samples per second of positions and HD in the --foxglove view (default 10)")
    parser.add_argument("--speed", type=float, default=1.0, help="playback speed factor for --republish (default 1)")
    add_zenoh_arguments(parser, default_mode="client")


def run(args: argparse.Namespace) -> int:
    import sys

    from swarical.errors import UserError

    if args.redrive is not None:
        return _redrive(args)
    if args.ids is not None:
        raise UserError(f"--ids {args.ids}: only with --redrive DIR")
    if args.log is None:
        raise UserError("expected a recording RUN.mcap, or --redrive DIR")
    if not args.speed > 0:
        raise UserError(f"--speed {args.speed}: expected a positive factor")
    if args.republish and args.foxglove:
        raise UserError("--republish and --foxglove: expected at most one of them")
    if args.republish:
        return _republish(args)
    if args.foxglove:
        return _foxglove(args)
    from orchestrator.replay import default_output_dir, recompute

    out = args.output or default_output_dir(args.log)
    written = recompute(args.log, out)
    for path in written:
        print(path)
    print(f"hub: replayed {args.log}: {len(written)} file(s) in {out}", file=sys.stderr)
    return 0


def _republish(args: argparse.Namespace) -> int:
    import sys
    import threading

    from agent import keys
    from agent.zenoh_config import flags_from_args, open_session
    from orchestrator.replay import republish
    from swarical.errors import UserError
    from swarical.mcap_log import read_manifest, read_messages, read_plan_bytes
    from swarical.stop_signals import on_stop_signal

    stop = threading.Event()
    on_stop_signal(stop.set)
    messages = read_messages(args.log)
    show = read_manifest(args.log).get("show")
    try:
        plan = (keys.plan_file(show), read_plan_bytes(args.log)) if show else None
    except UserError:
        plan = None  # a recording without its plan still replays
    session = open_session(flags_from_args(args))
    try:
        counts = republish(session, messages, args.speed, stop, plan)
    finally:
        session.close()
    print(f"hub: republished {counts.messages} messages and {counts.liveliness} liveliness changes from {args.log} "
          f"in {counts.duration_s:.1f} s", file=sys.stderr)
    return 0


def _foxglove(args: argparse.Namespace) -> int:
    import sys

    from orchestrator.foxglove_view import write_view

    summary = write_view(args.log, args.foxglove, args.rate)
    print(summary.output)
    print(f"hub: wrote the Foxglove view of {args.log}: {summary.fls_count} FLSs, {summary.samples} samples over "
          f"{summary.duration_s:.1f} s, {summary.messages} messages", file=sys.stderr)
    return 0


def _redrive(args: argparse.Namespace) -> int:
    import json
    import sys

    from agent.id_ranges import parse_ids
    from orchestrator.redrive import redrive
    from swarical.errors import UserError

    if args.log is not None:
        raise UserError(f"{args.log}: --redrive takes a folder of flight logs, not a recording")
    fids = None if args.ids is None else parse_ids(args.ids)
    try:
        report = redrive(args.redrive, args.core, fids)
    except (FileNotFoundError, ValueError) as exc:  # no flight logs there, or a bad --core option
        raise UserError(str(exc)) from None
    if args.json:
        print(json.dumps(report.as_dict()))
    print(f"hub: re-drove {report.fls} FLS(s), {report.events} inputs, {report.outputs} outputs: {report.differing} "
          f"input(s) of {report.fls_differing} FLS(s) answered differently", file=sys.stderr)
    if report.first_difference is not None:
        print(f"hub: first difference: {report.first_difference}", file=sys.stderr)
    return 0
