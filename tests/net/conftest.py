"""Fixtures of the network tests: small plans made once per session with `hub plan`, and a free port per test."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest
from net_helpers import HUB, LEASE, REPO, free_port


def _plan(tmp_path_factory: pytest.TempPathFactory, name: str, *args: str) -> Path:
    path = tmp_path_factory.mktemp("plans") / f"{name}.npz"
    subprocess.run([*HUB, "plan", *args, "-o", str(path)], cwd=REPO, check=True, capture_output=True, timeout=120)
    return path


@pytest.fixture(scope="session")
def grid121(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A flat 11 x 11 grid, 121 FLSs in 3 swarms (the end-to-end shape: at least 100 FLSs)."""
    return _plan(tmp_path_factory, "grid121", "builtin:grid", "--size", "0.7")


@pytest.fixture(scope="session")
def grid25(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 5 x 5 grid, 25 FLSs in one swarm (for quick shows)."""
    return _plan(tmp_path_factory, "grid25", "builtin:grid", "--size", "0.3")


@pytest.fixture(scope="session")
def chess(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The built-in chess piece, 295 FLSs in 5 swarms (the demo's shape)."""
    return _plan(tmp_path_factory, "chess", "builtin:chess")


@pytest.fixture
def port() -> int:
    return free_port()


@pytest.fixture
def lease_flags(tmp_path: Path) -> list[str]:
    """`--config FILE` of a Zenoh config with the 2 s lease (a cut link is noticed in 2 s), for every process."""
    path = tmp_path / "lease.json5"
    path.write_text(LEASE)
    return ["--config", str(path)]
