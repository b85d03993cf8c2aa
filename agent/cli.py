"""The `agent` command: host one FLS (`--id 42`) or many (`--ids 0-199,300,310-320`) over one Zenoh session.

It fetches each FLS's assignment from the hub, waits for `control/deploy`, flies and localizes in real time, and exits
0 when the hub publishes `control/stop` (or on SIGTERM / Ctrl-C, cleanly). A hub that is not there yet is waited for
(`--wait` seconds, then a clear error), an id the plan does not have is a clear error.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
from collections.abc import Sequence

from agent.config import SENSORS, WorldConfig
from agent.id_ranges import parse_ids
from agent.zenoh_config import add_zenoh_arguments, flags_from_args
from swarical import __version__
from swarical.cli import run_main
from swarical.errors import UserError

DEFAULT_WAIT_S = 30.0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="agent", description="swarical agent: run FLSs of a show over Zenoh.")
    parser.add_argument("--version", action="version", version=f"swarical {__version__}")
    which = parser.add_mutually_exclusive_group(required=True)
    which.add_argument("--id", type=int, help="run one FLS")
    which.add_argument("--ids", help="run many FLSs in one process: ids and ranges, e.g. 0-199,300,310-320")
    parser.add_argument("--show", required=True, help="show name (the key prefix swarical/<show>/)")
    parser.add_argument("--sensor", choices=SENSORS, default=WorldConfig().sensor,
                        help=f"emulated camera's sensor model (default: {WorldConfig().sensor})")
    parser.add_argument("--reference", action="store_true",
                        help="behave as the public reference implementation (its rules, 8 cm visibility, shared "
                             "dead-reckoning draws)")
    parser.add_argument("--lens", default="wide", help="the camera the plan was made for (default: wide)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the dead-reckoning and camera draws")
    parser.add_argument("--wait", type=float, default=DEFAULT_WAIT_S,
                        help=f"seconds to wait for the hub and its plan (default {DEFAULT_WAIT_S:g})")
    parser.add_argument("--duration", type=float, help="leave after this many seconds even if the hub never stops")
    parser.add_argument("--report", help="write what this process sent, received and dropped as JSON here")
    add_zenoh_arguments(parser, default_mode="client")
    return parser


def run(args: argparse.Namespace) -> int:
    from agent.host import AgentHost

    fids = (args.id,) if args.id is not None else parse_ids(args.ids)
    if args.id is not None and args.id < 0:
        raise UserError(f"--id {args.id}: expected a non-negative FLS id")
    world = WorldConfig.reference(args.sensor) if args.reference else WorldConfig(sensor=args.sensor)
    host = AgentHost(flags_from_args(args), args.show, fids, world=world, reference=args.reference, lens=args.lens,
                     seed=args.seed,
                     wait_s=args.wait)
    for signum in (signal.SIGTERM, signal.SIGINT):
        signal.signal(signum, lambda *_: host.stop())
    with host:
        reason = host.run(duration_s=args.duration)
    summary = {"fids": len(fids), "ended": reason, **host.counts.as_dict()}
    print(f"agent: {len(fids)} FLS(s) {reason}; sent {summary['sent']}, received {summary['received']}, "
          f"dropped {summary['dropped']} malformed", file=sys.stderr)
    if args.report:
        from swarical.files import atomic_output

        with atomic_output(args.report) as tmp:
            tmp.write_text(json.dumps(summary, indent=1, sort_keys=True))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    return run_main("agent", build_parser(), run, argv)


if __name__ == "__main__":
    sys.exit(main())
