"""The one place that turns the uniform connectivity flags (`--mode --connect --listen --config`) into a `zenoh.Config`.

Used by `hub` and `agent` alike, after the zenoh-python examples' common helper. Whatever the flags say, the safe
defaults measured on this kind of machine (docs/ZENOH.md) are applied first: multicast scouting off (nothing probes the
network), scouting delay 0 (a router opens at once instead of after 500 ms), shared memory off (it capped a router at
about 351 sessions and leaves files in /dev/shm), a large session limit for routers, a fast reconnect so that a
restarted hub is found again within a second, and a 2 s link lease (`--lease`) so that a dead or silent process loses
its liveliness tokens within 2 s instead of Zenoh's 10 s (orchestrator.failures). A `--config FILE` (JSON5, Zenoh's
own format) is loaded first and the flags override it; the other safe defaults are only applied to keys the file does
not set, but multicast scouting is off whatever the file says.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from agent.zenoh_flags import (  # noqa: F401 (re-exported)
    DEFAULT_HUB_ENDPOINT,
    DEFAULT_LEASE_S,
    MODES,
    add_zenoh_arguments,
)
from swarical.errors import UserError

if TYPE_CHECKING:
    import zenoh

ROUTER_MAX_SESSIONS = 10_000
# Reconnect quickly after a hub restart or a cut link (ZENOH.md: about 4 s by default, 0.4 s tuned).
CONNECT_RETRY = {"period_init_ms": 100, "period_max_ms": 1000, "period_increase_factor": 2}


@dataclass(frozen=True)
class ZenohFlags:
    """The connectivity flags as given on a command line (empty lists: not given)."""

    mode: str
    connect: tuple[str, ...] = ()
    listen: tuple[str, ...] = ()
    config_file: str | None = None
    lease_s: float | None = None  # None: DEFAULT_LEASE_S unless the config file sets a lease

    def __post_init__(self) -> None:
        if self.lease_s is not None and not 0.1 <= self.lease_s <= 3600:
            raise UserError(f"--lease {self.lease_s:g}: expected seconds in [0.1, 3600]")


def flags_from_args(args: argparse.Namespace) -> ZenohFlags:
    return ZenohFlags(mode=args.mode, connect=tuple(args.connect), listen=tuple(args.listen),
                      config_file=args.zenoh_config, lease_s=getattr(args, "lease", None))


def build_config(flags: ZenohFlags) -> zenoh.Config:
    """A `zenoh.Config` from the flags, with the safe defaults of this module's docstring.

    Without `--listen`, a router listens on tcp/127.0.0.1:7447 (never on every interface); without `--connect`, a
    client connects there.
    """
    import zenoh

    if flags.config_file:
        path = Path(flags.config_file)
        if not path.is_file():
            raise UserError(f"{path}: no such Zenoh configuration file")
        try:
            conf = zenoh.Config.from_file(str(path))
        except Exception as exc:  # zenoh raises ZError with the parser's message
            raise UserError(f"{path}: not a valid Zenoh configuration ({exc})") from None
    else:
        conf = zenoh.Config()
    _insert(conf, "mode", flags.mode)
    _insert(conf, "scouting/multicast/enabled", False)  # always: nothing of ours probes the network
    defaults: dict[str, object] = {
        "scouting/delay": 0,
        "transport/shared_memory/enabled": False,
        "connect/retry": CONNECT_RETRY,
        # Failure detection (orchestrator.failures): a process silent for the lease loses its tokens; 4 keep-alives
        # a lease, as Zenoh's default
        "transport/link/tx/lease": round(1000 * DEFAULT_LEASE_S),
        "transport/link/tx/keep_alive": 4,
    }
    if flags.lease_s is not None:
        _insert(conf, "transport/link/tx/lease", round(1000 * flags.lease_s))
    if flags.mode == "router":
        defaults["transport/unicast/max_sessions"] = ROUTER_MAX_SESSIONS
    for key, value in defaults.items():
        if not _set_in_file(conf, key):
            _insert(conf, key, value)
    if flags.listen or not _set_in_file(conf, "listen/endpoints"):
        default_listen = [DEFAULT_HUB_ENDPOINT] if flags.mode == "router" else []
        _insert(conf, "listen/endpoints", list(flags.listen) or default_listen)
    connect = list(flags.connect)
    if not connect and flags.mode == "client" and not _set_in_file(conf, "connect/endpoints"):
        connect = [DEFAULT_HUB_ENDPOINT]
    if connect:
        _insert(conf, "connect/endpoints", connect)
    return conf


def open_session(flags: ZenohFlags, wait_s: float = 0.0) -> zenoh.Session:
    """Open a session; a client retries for `wait_s` seconds while no router answers, then gives a clear error."""
    import zenoh

    conf_error = None
    deadline = time.monotonic() + wait_s
    while True:
        try:
            return zenoh.open(build_config(flags))
        except zenoh.ZError as exc:
            conf_error = exc
        if time.monotonic() >= deadline:
            break
        time.sleep(0.2)
    where = ", ".join(flags.connect or flags.listen) or DEFAULT_HUB_ENDPOINT
    reason = str(conf_error).split(" at /")[0]
    raise UserError(f"cannot open a Zenoh {flags.mode} session with {where} (waited {wait_s:g} s): {reason}")


def _insert(conf: zenoh.Config, key: str, value: object) -> None:
    try:
        conf.insert_json5(key, json.dumps(value))
    except Exception as exc:
        raise UserError(f"Zenoh configuration {key} = {value!r}: {exc}") from None


def _set_in_file(conf: zenoh.Config, key: str) -> bool:
    """True if a loaded configuration file already gave `key` a non-default value (then the file wins)."""
    import zenoh

    try:
        return conf.get_json(key) != zenoh.Config().get_json(key)
    except Exception:
        return False
