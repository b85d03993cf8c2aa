"""Small helpers on 3-vectors held as tuples (what messages carry)."""

from __future__ import annotations

from agent.protocol import Vec3 as Vec  # the protocol's 3-vector, named for the core's use


def close(a: Vec | None, b: Vec | None, tol: float) -> bool:
    """Both None, or every component within `tol`."""
    if a is None or b is None:
        return a is b
    return abs(a[0] - b[0]) <= tol and abs(a[1] - b[1]) <= tol and abs(a[2] - b[2]) <= tol

