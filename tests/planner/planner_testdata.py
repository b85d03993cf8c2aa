"""Shared paths and options of the planner tests: where the shared data lives, reference-mode flags."""

from __future__ import annotations

from pathlib import Path

DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data"
REFERENCE_PLANS = DATA / "reference-plans"
# The paper's reference-mode options: planner units × 0.034 m, thresholds 1.8/2.3 pu (SPEC 2.7).
REFERENCE_ARGS = ["--scale", "0.034", "--range", "0.0612", "0.0782", "--dark", "reference", "--cameras", "reference"]


def reference_txt(group: int, standby: bool = False) -> Path:
    return REFERENCE_PLANS / f"skateboard_1372_{group}_spanning_2{'_sb' if standby else ''}.txt"
