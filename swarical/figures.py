"""Headless PNG output shared by every report (plans, runs, calibration sweeps)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from swarical.files import atomic_output


def pyplot() -> Any:
    """matplotlib's pyplot on the Agg backend: reports are written on servers and in CI, never shown."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_png(figure: Any, path: str | os.PathLike[str], dpi: int = 110, tight: bool = True) -> Path:
    """Write `figure` to `path` atomically, close it (figures hold memory until closed) and return the path."""
    target = Path(path)
    with atomic_output(target) as tmp:
        figure.savefig(tmp, dpi=dpi, bbox_inches="tight" if tight else None)
    pyplot().close(figure)
    return target
