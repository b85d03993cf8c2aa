"""The uniform connectivity flags (`--mode --connect --listen --config`) of every command that opens a Zenoh session.

Apart from `agent.zenoh_config` (which turns them into a `zenoh.Config`) so that building the `hub` and `agent` parsers
imports argparse only: `hub --help` and `hub plan` need neither dataclasses, json nor Zenoh.
"""

from __future__ import annotations

import argparse

MODES = ("router", "peer", "client")
DEFAULT_HUB_ENDPOINT = "tcp/127.0.0.1:7447"
DEFAULT_LEASE_S = 2.0  # Zenoh's own default is 10 s: a dead process would light the show for 10 s more


def add_zenoh_arguments(parser: argparse.ArgumentParser, default_mode: str) -> None:
    """Add `--mode --connect --listen --config` to a command's parser."""
    group = parser.add_argument_group("zenoh connectivity")
    group.add_argument("--mode", choices=MODES, default=default_mode,
                       help=f"Zenoh session mode (default: {default_mode})")
    group.add_argument("-e", "--connect", action="append", default=[], metavar="ENDPOINT",
                       help=f"endpoint to connect to, repeatable (default: {DEFAULT_HUB_ENDPOINT} in client mode)")
    group.add_argument("-l", "--listen", action="append", default=[], metavar="ENDPOINT",
                       help=f"endpoint to listen on, repeatable (default: {DEFAULT_HUB_ENDPOINT} in router mode)")
    group.add_argument("-c", "--config", dest="zenoh_config", metavar="FILE",
                       help="Zenoh JSON5 configuration file; the flags above override it")
    group.add_argument("--lease", type=float, metavar="S",
                       help=f"Zenoh link lease this process announces: silent this long, it is taken for dead and its "
                            f"liveliness tokens go (default {DEFAULT_LEASE_S:g} s unless the --config file sets one)")
