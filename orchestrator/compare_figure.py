"""The comparison's figure (the paper's `swarmer_Swarical`): HD over time, one line per technique (the median over
seeds) with the seeds' spread shaded, one panel per sensor, log scale in mm."""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np

from orchestrator.compare import RunResult
from swarical.figures import pyplot, save_png


def hd_figure(results: list[RunResult], path: str | os.PathLike[str], title: str) -> Path:
    plt = pyplot()
    sensors = list(dict.fromkeys(r.sensor for r in results))
    figure, axes = plt.subplots(1, len(sensors), figsize=(6.4 * len(sensors), 4.2), squeeze=False)
    for ax, sensor in zip(axes[0], sensors, strict=True):
        drawn = False
        for technique in dict.fromkeys(r.technique for r in results):
            runs = [r for r in results if r.sensor == sensor and r.technique == technique]
            if not runs:
                continue
            hd = np.array([r.hd_m for r in runs]) * 1e3
            hd[hd <= 0] = np.nan  # an exact shape (HD 0) has no place on a log axis
            drawn = drawn or bool(np.isfinite(hd).any())
            t = runs[0].t_s
            with warnings.catch_warnings():  # samples before anybody landed are NaN for every seed
                warnings.simplefilter("ignore", RuntimeWarning)
                line, = ax.plot(t, np.nanmedian(hd, axis=0), label=f"{technique} ({len(runs)} seeds)")
                ax.fill_between(t, np.nanmin(hd, axis=0), np.nanmax(hd, axis=0), color=line.get_color(), alpha=0.2)
        if drawn:
            ax.set_yscale("log")
        else:  # a run too short for anybody to land: nothing a log axis can hold
            ax.text(0.5, 0.5, "no HD yet: no FLS had landed", ha="center", va="center", transform=ax.transAxes)
        ax.set_xlabel("virtual time (s)")
        ax.set_ylabel("Hausdorff distance (mm)")
        ax.set_title(f"{title}, sensor {sensor}")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    return save_png(figure, path)
