"""PNG plots of one or more runs (like the paper's Figures 1, 14, 15): HD and CD over time for all runs in one figure,
the distance flown per FLS, and a 3D snapshot of the final positions against the ground truth.

A run whose HD is undefined throughout (fewer than two FLSs landed: a one-FLS show) still gets its plots, on linear
axes with a note, instead of failing on a log scale with nothing to show.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from orchestrator.metrics import RunMetrics
from planner.plan import Plan
from swarical.figures import pyplot, save_png


def write_report(runs: list[tuple[str, RunMetrics, Plan]], directory: str | Path) -> list[Path]:
    """Write the plots for `runs` (label, metrics, plan) into `directory`; returns the files written."""
    plt = pyplot()
    out = Path(directory)
    written: list[Path] = []

    def save(fig, name: str) -> None:
        written.append(save_png(fig, out / name, dpi=120))

    fig, (ax_hd, ax_cd) = plt.subplots(2, 1, figsize=(7, 7), sharex=True)
    for label, m, _plan in runs:
        ax_hd.plot(m.t_s, m.hd_m * 1e3, label=label)
        ax_cd.plot(m.t_s, m.cd_m2 * 1e6, label=label)
    for ax, series in ((ax_hd, [m.hd_m for _l, m, _p in runs]), (ax_cd, [m.cd_m2 for _l, m, _p in runs])):
        values = np.concatenate(series) if series else np.array([])
        if (values[np.isfinite(values)] > 0).any():
            ax.set_yscale("log")
        else:
            ax.text(0.5, 0.5, "undefined: fewer than 2 FLSs landed", transform=ax.transAxes, ha="center")
    ax_hd.set_ylabel("Hausdorff distance (mm)")
    ax_cd.set_ylabel("Chamfer distance, squared (mm²)")
    ax_cd.set_xlabel("time (s)")
    ax_hd.legend()
    ax_hd.grid(True, which="both", alpha=0.3)
    ax_cd.grid(True, which="both", alpha=0.3)
    save(fig, "hd_cd.png")

    fig, ax = plt.subplots(figsize=(7, 4))
    labels = [label for label, _m, _p in runs]
    ax.boxplot([m.distance_m for _l, m, _p in runs], showfliers=False)
    ax.set_xticks(range(1, len(labels) + 1), labels)
    ax.set_ylabel("distance flown per FLS (m)")
    save(fig, "distance.png")

    for i, (label, m, plan) in enumerate(runs):
        fig = plt.figure(figsize=(7, 6))
        ax = fig.add_subplot(projection="3d")
        truth = plan.positions
        landed = ~np.isnan(m.final_positions[:, 0])
        est = m.final_positions[landed]
        est = est + (truth.mean(axis=0) - est.mean(axis=0)) if est.size else est
        if est.size:
            ax.scatter(*est.T, s=4, c="tab:red", depthshade=False, label="FLSs, final (centroid-aligned)")
        # the ground truth last and hollow, so that FLSs sitting on their targets do not hide it
        ax.scatter(*truth.T, s=18, facecolors="none", edgecolors="black", linewidths=0.6, depthshade=False,
                   label="ground truth (targets)")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
        ax.set_title(label)
        ax.legend()
        save(fig, f"snapshot_{i}.png")
    return written
