"""The Zenoh JSON5 configuration of each role of a secure show: TLS only, mutual TLS, absolute paths, no scouting.

Every file names its certificate files by absolute path, so it works from any working directory (and, mounted at the
same path, inside a container). Only the `tls` protocol is enabled, so no plain-TCP link can be opened or accepted;
multicast scouting is off. The hub's file makes it the router, listening on the `--listen` endpoint with the access
control list of `orchestrator.security.acl`; every other file makes a client that connects to the hub.
"""

from __future__ import annotations

import json
from pathlib import Path

HEADER = "// Zenoh configuration made by `hub secure init` (swarical); docs/SECURITY.md says what it protects.\n"


def _tls(ca: Path, key: Path, cert: Path, side: str) -> dict:
    return {"root_ca_certificate": str(ca), "enable_mtls": True,
            f"{side}_private_key": str(key), f"{side}_certificate": str(cert)}


def _base(mode: str, tls: dict) -> dict:
    return {
        "mode": mode,
        "scouting": {"multicast": {"enabled": False}, "gossip": {"enabled": False}, "delay": 0},
        "transport": {"shared_memory": {"enabled": False}, "link": {"protocols": ["tls"], "tls": tls}},
    }


def router_config(ca: Path, key: Path, cert: Path, listen: str, acl: dict) -> dict:
    """The hub's router: listens with its certificate, asks every client for one signed by the CA, enforces `acl`."""
    conf = _base("router", _tls(ca, key, cert, "listen"))
    conf["listen"] = {"endpoints": [listen]}
    conf["transport"]["unicast"] = {"max_sessions": 10_000}
    conf["access_control"] = acl
    return conf


def client_config(ca: Path, key: Path, cert: Path, connect: str) -> dict:
    """A client of the hub's router, presenting its own certificate and trusting only the show's CA."""
    conf = _base("client", _tls(ca, key, cert, "connect"))
    conf["connect"] = {"endpoints": [connect]}
    return conf


def render(conf: dict) -> str:
    """JSON5 text (JSON is JSON5) with a header saying where it came from."""
    return HEADER + json.dumps(conf, indent=2) + "\n"
