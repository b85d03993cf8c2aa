"""Shared by the secure network tests: `hub secure init` into a test folder, and sessions made from its configs."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

from net_helpers import HUB, REPO

from agent.zenoh_config import ZenohFlags, open_session


def tls_endpoint(port: int) -> str:
    return f"tls/127.0.0.1:{port}"


def secure_init(directory: Path, plan: Path, port: int, *hosts: str) -> Path:
    """Credentials for a show on tls/127.0.0.1:PORT with `hosts` (`NAME=IDS`); returns the directory."""
    args = [a for h in hosts for a in ("--host", h)]
    subprocess.run([*HUB, "secure", "init", str(directory), "--plan", str(plan), *args, "--listen",
                    tls_endpoint(port)], cwd=REPO, check=True, capture_output=True, timeout=120)
    return directory


def load_config(path: Path) -> dict:
    """A generated JSON5 file is JSON after its comment line."""
    return json.loads("".join(line for line in path.read_text().splitlines(keepends=True)
                              if not line.startswith("//")))


def write_config(path: Path, conf: dict) -> Path:
    path.write_text(json.dumps(conf))
    return path


def client(config: Path):
    """A client session from a generated (or derived) configuration file."""
    return open_session(ZenohFlags(mode="client", config_file=str(config)))
