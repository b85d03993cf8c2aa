"""The `hub` command: one sub-command per module in `orchestrator.commands`.

Each command module exposes `HELP` (one line), `add_arguments(parser)` and `run(args) -> int`, and keeps heavy
imports (Zenoh, OpenCV, trimesh) inside `run` so that `hub --help` and quick commands start fast.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from swarical import __version__
from swarical.cli import run_main

COMMANDS = (
    "plan",
    "inspect",
    "serve",
    "record",
    "router",
    "replay",
    "sense",
    "calibrate",
    "simulate",
    "metrics",
    "estimate-hd",
    "report",
    "demo",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="hub", description="swarical hub: plan shapes, run and measure FLS shows.")
    parser.add_argument("--version", action="version", version=f"swarical {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMANDS:
        module = importlib.import_module(f"orchestrator.commands.{name.replace('-', '_')}")
        command = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(command)
        command.set_defaults(handler=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    return run_main("hub", build_parser(), lambda args: args.handler(args), argv)


if __name__ == "__main__":
    sys.exit(main())
