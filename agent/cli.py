"""The `agent` command: host one FLS (`--id 42`) or many (`--ids 0-199,300,310-320`) over one Zenoh session.

It fetches the show's configuration (sensor, reference mode, lens, seed: set once at the hub) and each FLS's
assignment from the hub, waits for `control/deploy`, flies and localizes in real time, and exits 0 when the hub
publishes `control/stop` (or on SIGTERM / Ctrl-C, cleanly). A hub that is not there yet is waited for (`--wait`
seconds, then a clear error), an id the plan does not have is a clear error. `--sensor`, `--reference-mode`, `--lens`
and `--seed` override the hub's values (for experiments): each one that differs is reported in a one-line warning.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

from agent.config import SENSORS
from agent.id_ranges import parse_ids
from agent.zenoh_config import add_zenoh_arguments, flags_from_args
from swarical import __version__
from swarical.cli import run_main
from swarical.errors import UserError
from swarical.stop_signals import on_stop_signal

DEFAULT_WAIT_S = 30.0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="agent", description="swarical agent: run FLSs of a show over Zenoh.")
    parser.add_argument("--version", action="version", version=f"swarical {__version__}")
    which = parser.add_mutually_exclusive_group(required=True)
    which.add_argument("--id", type=int, help="run one FLS")
    which.add_argument("--ids", help="run many FLSs in one process: ids and ranges, e.g. 0-199,300,310-320")
    which.add_argument("--swarms", help="run every FLS of these swarms (ids and ranges, e.g. 0-3,7): most of a swarm's "
                                        "traffic then stays inside this process")
    parser.add_argument("--show", required=True, help="show name (the key prefix swarical/<show>/)")
    show = parser.add_argument_group("overrides of the show's configuration (default: the hub's, `hub serve`)")
    show.add_argument("--sensor", choices=SENSORS, help="emulated camera's sensor model")
    show.add_argument("--reference-mode", dest="reference_mode", action=argparse.BooleanOptionalAction,
                      help="behave as the public reference implementation (its rules, 8 cm visibility, shared "
                           "dead-reckoning draws), or not")
    show.add_argument("--lens", help="the camera the sensor models (preset or calibration file)")
    show.add_argument("--seed", type=int, help="the show's seed of the dead-reckoning and camera draws")
    parser.add_argument("--wait", type=float, default=DEFAULT_WAIT_S,
                        help=f"seconds to wait for the hub and its plan (default {DEFAULT_WAIT_S:g})")
    parser.add_argument("--duration", type=float, help="leave after this many seconds even if the hub never stops")
    parser.add_argument("--loss", type=float, default=0.0, metavar="P",
                        help="drop each pose, FOLLOW and notify for each hosted receiver with probability P, from "
                             "this process's FLSs too (seeded by the show's seed; default 0)")
    parser.add_argument("--report", help="write what this process sent, received and dropped as JSON here")
    parser.add_argument("--flight-log", metavar="DIR",
                        help="write every input of every hosted FLS core, with its answer, to DIR/agent-<first id>"
                             ".mcap (for `hub replay --redrive DIR`)")
    add_zenoh_arguments(parser, default_mode="client")
    return parser


def run(args: argparse.Namespace) -> int:
    from agent.host import AgentHost

    swarms = parse_ids(args.swarms) if args.swarms is not None else None
    fids = None if swarms is not None else (args.id,) if args.id is not None else parse_ids(args.ids)
    if args.id is not None and args.id < 0:
        raise UserError(f"--id {args.id}: expected a non-negative FLS id")
    overrides = {"sensor": args.sensor, "reference_mode": args.reference_mode, "lens": args.lens, "seed": args.seed}
    host = AgentHost(flags_from_args(args), args.show, fids, overrides=overrides, wait_s=args.wait,
                     flight_log=args.flight_log, swarms=swarms, loss=args.loss)
    on_stop_signal(host.stop)
    with host:
        reason = host.run(duration_s=args.duration)
    fids = host.fids
    summary = {"fids": len(fids), "ended": reason, **host.counts.as_dict(),
               "show_config": host.config.as_dict() if host.config is not None else None,
               "overridden": list(host.overridden),
               "loss": host.loss.as_dict() if host.loss is not None else None,
               "hearing_loss": host.hearing_loss()}
    why = ", ".join(f"{n} {r}" for r, n in sorted(host.counts.dropped.items()))
    print(f"agent: {len(fids)} FLS(s) {reason}; sent {summary['sent']}, received {summary['received']}, "
          f"dropped {summary['dropped']}{f' ({why})' if why else ''}", file=sys.stderr)
    if args.report:
        from swarical.files import atomic_output

        with atomic_output(args.report) as tmp:
            tmp.write_text(json.dumps(summary, indent=1, sort_keys=True))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    return run_main("agent", build_parser(), run, argv)


if __name__ == "__main__":
    sys.exit(main())
