"""PNG plots of a calibration sweep on the axes of the paper's Figures 6–9, with the paper's own measurements
(`paper-figure-data.csv`) drawn on the same axes when that file is at hand."""

from __future__ import annotations

import csv
from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sensing.sweep import SweepRow
from swarical.errors import UserError
from swarical.figures import pyplot, save_png


@dataclass(frozen=True)
class PaperPoint:
    """One row of paper-figure-data.csv (value: detection %, measured mm, or mean |Euler angle| degrees)."""

    figure: str
    lens: str
    medium: str
    marker_mm: float
    true_mm: float
    value: float
    axis: str


def read_paper_points(path: Path) -> list[PaperPoint]:
    try:
        with open(path, newline="") as f:
            lines = [line for line in f if not line.startswith("#")]
    except OSError as exc:
        raise UserError(f"{path}: cannot read paper figure data ({exc.strerror})") from None
    try:
        return [PaperPoint(r["figure"], r["lens"], r["medium"], float(r["marker_mm"]), float(r["true_mm"]),
                           float(r["value"]), r["axis"]) for r in csv.DictReader(lines)]
    except (KeyError, ValueError) as exc:
        raise UserError(f"{path}: not the paper's figure data ({exc})") from None


# The paper's true orientation in Figure 9: roll 180, pitch 0, yaw 90.
_PAPER_TRUE_DEG = {"roll": 180.0, "pitch": 0.0, "yaw": 90.0}


@dataclass(frozen=True)
class Curve:
    x: np.ndarray
    mean: np.ndarray
    sd: np.ndarray


def curve(rows: list[SweepRow], x: Callable[[SweepRow], float], y: Callable[[list[SweepRow]], list[float]]) -> Curve:
    """Mean and standard deviation of y over the rows sharing each x (y gets the group, returns values)."""
    groups: dict[float, list[SweepRow]] = defaultdict(list)
    for row in rows:
        groups[x(row)].append(row)
    xs = np.array(sorted(groups))
    values = [np.asarray(y(groups[k]), dtype=float) for k in xs]
    mean = np.array([v.mean() if v.size else np.nan for v in values])
    sd = np.array([v.std() if v.size else np.nan for v in values])
    return Curve(xs, mean, sd)


def detection_pct(group: list[SweepRow]) -> list[float]:
    return [100.0 * r.detected for r in group]


def range_errors(group: list[SweepRow]) -> list[float]:
    return [r.error_pct for r in group if r.detected]


def write_figures(rows: list[SweepRow], out_dir: Path, lens: str, marker_mm: float, size_distance_mm: float,
                  paper: list[PaperPoint] | None = None) -> list[Path]:
    """fig6_detection.png, fig7_distance_error.png, fig8_marker_size_error.png, fig9_orientation_error.png."""
    plt = pyplot()

    paper = [p for p in (paper or []) if p.lens == lens]
    refinements = sorted({r.refinement for r in rows})
    by_distance = {ref: [r for r in rows if r.refinement == ref and np.isclose(r.marker_mm, marker_mm)]
                   for ref in refinements}
    by_size = {ref: [r for r in rows if r.refinement == ref and np.isclose(r.distance_mm, size_distance_mm)]
               for ref in refinements}
    written = []

    def save(fig, name: str) -> None:
        written.append(save_png(fig, out_dir / name))

    def panel(title: str, xlabel: str, ylabel: str):
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        ax.set(title=title, xlabel=xlabel, ylabel=ylabel)
        ax.grid(alpha=0.3)
        return fig, ax

    fig, ax = panel(f"Detection rate, {lens} lens, {marker_mm:g} mm marker (paper Fig. 6)", "distance (mm)",
                    "detection rate (%)")
    for ref, sel in by_distance.items():
        c = curve(sel, lambda r: r.distance_mm, detection_pct)
        ax.plot(c.x, c.mean, "o-", label=f"synthetic, {ref}")
    pts = [p for p in paper if p.figure == "detection_rate" and np.isclose(p.marker_mm, marker_mm)]
    if pts:
        ax.plot([p.true_mm for p in pts], [p.value for p in pts], "ks--", mfc="none", label="paper (measured)")
    ax.legend()
    save(fig, "fig6_detection.png")

    fig, ax = panel(f"Distance error, {lens} lens, {marker_mm:g} mm marker (paper Fig. 7)", "distance (mm)",
                    "distance error (% of distance)")
    for ref, sel in by_distance.items():
        c = curve(sel, lambda r: r.distance_mm, range_errors)
        ax.errorbar(c.x, c.mean, yerr=c.sd, fmt="o-", capsize=3, label=f"synthetic, {ref} (mean ± sd)")
    pts = [p for p in paper if p.figure == "distance" and np.isclose(p.marker_mm, marker_mm)]
    if pts:
        ax.plot([p.true_mm for p in pts], [100 * (p.value / p.true_mm - 1) for p in pts], "ks--", mfc="none",
                label="paper (measured)")
    ax.axhline(0, color="grey", lw=0.8)
    ax.legend()
    save(fig, "fig7_distance_error.png")

    fig, ax = panel(f"Distance error vs marker size at {size_distance_mm:g} mm, {lens} lens (paper Fig. 8)",
                    "marker size (mm)", "distance error (% of distance)")
    for ref, sel in by_size.items():
        c = curve(sel, lambda r: r.marker_mm, range_errors)
        ax.errorbar(c.x, c.mean, yerr=c.sd, fmt="o-", capsize=3, label=f"synthetic, {ref} (mean ± sd)")
    for medium, style in (("paper", "ks--"), ("lcd", "k^:")):
        pts = [p for p in paper if p.figure == "marker_size" and p.medium == medium]
        if pts:
            ax.plot([p.marker_mm for p in pts], [100 * (p.value / p.true_mm - 1) for p in pts], style, mfc="none",
                    label=f"paper, {medium} marker (measured at {pts[0].true_mm:g} mm)")
    ax.axhline(0, color="grey", lw=0.8)
    _size_axis(ax, rows)
    ax.legend()
    save(fig, "fig8_marker_size_error.png")

    fig, ax = panel(f"Orientation error vs marker size at {size_distance_mm:g} mm, {lens} lens (paper Fig. 9)",
                    "marker size (mm)", "mean |Euler angle error| (deg)")
    colours = {"roll": "C0", "pitch": "C1", "yaw": "C2"}
    for i, (ref, sel) in enumerate(by_size.items()):
        for axis, colour in colours.items():
            c = curve(sel, lambda r: r.marker_mm, lambda g, a=axis: [abs(getattr(r, f"{a}_err_deg")) for r in g
                                                                      if r.detected])
            ax.plot(c.x, c.mean, "o-" if i == 0 else "x:", color=colour, label=f"{axis}, synthetic {ref}")
    for axis, colour in colours.items():
        pts = [p for p in paper if p.figure == "orientation" and p.axis == axis]
        if pts:
            ax.plot([p.marker_mm for p in pts], [abs(p.value - _PAPER_TRUE_DEG[axis]) for p in pts], "s--",
                    color=colour, mfc="none", label=f"{axis}, paper")
    _size_axis(ax, rows)
    ax.legend(fontsize=7, ncol=2)
    save(fig, "fig9_orientation_error.png")
    return written


def _size_axis(ax, rows: list[SweepRow]) -> None:
    """Logarithmic marker-size axis labelled with the swept sizes in plain millimetres."""
    from matplotlib.ticker import NullFormatter

    sizes = sorted({r.marker_mm for r in rows})
    ax.set_xscale("log")
    ax.set_xticks(sizes, [f"{s:g}" for s in sizes])
    ax.xaxis.set_minor_formatter(NullFormatter())
