"""hub router: a Zenoh router and nothing else, for deployments (compose, a host's router) without `zenohd`.

There is no `zenohd` on PyPI or in Debian, and the `eclipse/zenoh` image is one more thing to pull; the project's own
image plays the router with this command. It holds the session until SIGTERM or Ctrl-C.
"""

from __future__ import annotations

import argparse

from agent.zenoh_flags import add_zenoh_arguments

HELP = "run a Zenoh router (e.g. --config deploy/zenoh/router.json5) until a stop signal"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--duration", type=float, help="stop after this many seconds (default: run until a signal)")
    add_zenoh_arguments(parser, default_mode="router")


def run(args: argparse.Namespace) -> int:
    import json
    import sys
    import threading

    from agent.zenoh_config import build_config, flags_from_args, open_session
    from swarical.errors import UserError
    from swarical.stop_signals import on_stop_signal

    if args.duration is not None and not args.duration >= 0:
        raise UserError(f"--duration {args.duration}: expected a number of seconds >= 0")
    stop = threading.Event()
    on_stop_signal(stop.set)
    flags = flags_from_args(args)
    listen = json.loads(build_config(flags).get_json("listen/endpoints"))
    session = open_session(flags)  # kept referenced until the stop: closing it ends the router
    try:
        print(f"hub: router {session.zid()} listening on {', '.join(listen) or '-'}", file=sys.stderr, flush=True)
        stop.wait(args.duration)
    finally:
        session.close()
    print("hub: router stopped", file=sys.stderr)
    return 0
