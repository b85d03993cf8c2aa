"""`hub secure init`: a show's certificate authority, each role's key and certificate and its Zenoh configuration.

Everything is written into a fresh temporary directory beside `DIR` and renamed to `DIR` at the end, so a failure
leaves nothing half-made, and an existing non-empty `DIR` is refused (its keys are never overwritten).
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from orchestrator.security import acl, configs, pki
from planner.plan import Plan
from swarical.errors import UserError

READERS = (acl.RECORDER_CN, acl.VIEWER_CN)
RESERVED = {"ca", "hub", "hub-client", *READERS}
HOST_NAME = re.compile(r"[a-z0-9][a-z0-9_-]{0,62}")
DEFAULT_LISTEN = "tls/127.0.0.1:7447"
WILDCARD_HOSTS = {"0.0.0.0", "[::]", "::"}


@dataclass(frozen=True)
class SecureLayout:
    """What `init` wrote: the directory and each role's configuration file."""

    directory: Path
    configs: dict[str, Path]


def parse_host(text: str, fls_count: int) -> tuple[str, tuple[int, ...]]:
    """`NAME=IDS` (e.g. `a=0-146`) -> (name, ids); a one-line error naming what is wrong."""
    from agent.id_ranges import parse_ids

    name, eq, ids = text.partition("=")
    if not eq or not ids:
        raise UserError(f"--host {text!r}: expected NAME=IDS, e.g. a=0-146")
    if not HOST_NAME.fullmatch(name) or name in RESERVED:
        raise UserError(f"--host {text!r}: name {name!r} must be lower-case letters, digits, - or _ and not one of "
                        f"{', '.join(sorted(RESERVED))}")
    fids = parse_ids(ids)
    bad = [f for f in fids if f >= fls_count]
    if bad:
        raise UserError(f"--host {text!r}: FLS {bad[0]} is not in the plan (ids 0-{fls_count - 1})")
    return name, fids


def check_hosts(hosts: Sequence[tuple[str, tuple[int, ...]]]) -> dict[str, tuple[int, ...]]:
    """Names unique, no FLS hosted twice."""
    out: dict[str, tuple[int, ...]] = {}
    owner: dict[int, str] = {}
    for name, fids in hosts:
        if name in out:
            raise UserError(f"--host {name}: given twice")
        for fid in fids:
            if fid in owner:
                raise UserError(f"--host {name}: FLS {fid} is already hosted by {owner[fid]!r}")
            owner[fid] = name
        out[name] = fids
    return out


def endpoint_host(endpoint: str, flag: str) -> str:
    """`tls/HOST:PORT` -> HOST (brackets kept off IPv6 addresses); an error for anything but a TLS endpoint."""
    proto, slash, address = endpoint.partition("/")
    host, colon, port = address.rpartition(":")
    if proto != "tls" or not slash or not colon or not port.isdigit() or not host:
        raise UserError(f"{flag} {endpoint!r}: expected tls/HOST:PORT")
    return host.strip("[]")


def init(directory: Path, plan: Plan, hosts: Mapping[str, Sequence[int]], show: str = "*",
         listen: str = DEFAULT_LISTEN, connect: str | None = None) -> SecureLayout:
    """Make the CA, every role's key, certificate and configuration in `directory` (which must not hold files yet)."""
    listen_host = endpoint_host(listen, "--listen")
    if connect is None:
        if listen_host in WILDCARD_HOSTS:
            raise UserError(f"--listen {listen!r}: clients cannot dial a wildcard; give --connect tls/HOST:PORT")
        connect = listen
    connect_host = endpoint_host(connect, "--connect")
    final = directory.resolve()
    if final.exists() and (not final.is_dir() or any(final.iterdir())):
        raise UserError(f"{directory}: exists and is not an empty directory (its keys are never overwritten)")
    final.parent.mkdir(parents=True, exist_ok=True)
    names = ("127.0.0.1", "localhost", *(h for h in (listen_host, connect_host) if h not in WILDCARD_HOSTS))
    work = Path(tempfile.mkdtemp(prefix=f".{final.name}.", dir=final.parent))  # mode 0700 until it is complete
    try:
        layout = _write_all(work, final, plan, hosts, show, listen, connect, names)
        os.chmod(work, 0o755)
        if final.exists():
            final.rmdir()
        os.replace(work, final)
    except BaseException:
        shutil.rmtree(work, ignore_errors=True)
        raise
    return layout


def _write_all(work: Path, final: Path, plan: Plan, hosts: Mapping[str, Sequence[int]], show: str, listen: str,
               connect: str, names: tuple[str, ...]) -> SecureLayout:
    """Write into `work` files that name their siblings by their paths under `final` (where they end up)."""
    ca_key, ca = pki.make_ca(f"swarical show CA ({show})")
    pki.write_file(work / "ca.key", ca.key_pem, pki.KEY_MODE)
    pki.write_file(work / "ca.pem", ca.cert_pem, pki.CERT_MODE)
    ca_path = final / "ca.pem"

    def role(stem: str, cn: str) -> tuple[Path, Path, Path]:
        pki.write_pair(work, stem, pki.issue(ca_key, ca.cert_pem, cn, names))
        return ca_path, final / f"{stem}.key", final / f"{stem}.pem"

    out: dict[str, Path] = {}

    def write_config(stem: str, conf: dict) -> None:
        pki.write_file(work / f"{stem}.json5", configs.render(conf).encode(), pki.CERT_MODE)
        out[stem] = final / f"{stem}.json5"

    hub_files = role("hub", acl.HUB_CN)
    write_config("hub", configs.router_config(*hub_files, listen, acl.access_control(plan, show, hosts)))
    write_config("hub-client", configs.client_config(*hub_files, connect))
    for reader in READERS:
        write_config(reader, configs.client_config(*role(reader, reader), connect))
    for name in hosts:
        write_config(name, configs.client_config(*role(name, acl.host_cn(name)), connect))
    return SecureLayout(final, out)
