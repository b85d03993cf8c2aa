"""The `hub` command: one sub-command per module in `orchestrator.commands`.

Each command module exposes `HELP` (one line), `add_arguments(parser)` and `run(args) -> int`, and keeps heavy
imports (Zenoh, OpenCV, trimesh, numpy) inside `add_arguments` or `run`; `main` adds the arguments of the one command
on its command line only, so `hub --help` imports no more than argparse and `hub plan` nothing of the FLS core.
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
    "compare",
    "metrics",
    "estimate-hd",
    "report",
    "demo",
    "secure",
)


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The whole `hub` parser; with `only`, every command is listed but only that one gets its arguments (an
    unknown name: none does)."""
    parser = argparse.ArgumentParser(prog="hub", description="swarical hub: plan shapes, run and measure FLS shows.")
    parser.add_argument("--version", action="version", version=f"swarical {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMANDS:
        module = importlib.import_module(f"orchestrator.commands.{name.replace('-', '_')}")
        command = sub.add_parser(name, help=module.HELP, description=module.HELP)
        if only is None or only == name:
            module.add_arguments(command)
        command.set_defaults(handler=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    words = sys.argv[1:] if argv is None else list(argv)
    chosen = next((word for word in words if not word.startswith("-")), "")  # hub's own options take no value
    return run_main("hub", build_parser(only=chosen), lambda args: args.handler(args), words)


if __name__ == "__main__":
    sys.exit(main())
