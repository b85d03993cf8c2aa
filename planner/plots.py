"""Pictures of a plan, like the paper's Figures 10–13 (headless, PNG), and the report folder `hub plan --report`.

  swarm_size.png    distribution of swarm sizes (Figure 10)
  link_length.png   distance between localizing and anchor FLSs, FLS-trees vs swarm-tree, with [Tmin, Tmax] (Fig. 11)
  branching.png     localizing FLSs per anchor / child swarms per swarm (Figure 12)
  cameras.png       camera mix (top / side / bottom)
  nn_spacing.png    nearest-neighbour spacing of the illuminating FLSs, with [Tmin, Tmax]
  plan_3d.png       the plan in 3D coloured by swarm, FLS-tree links thin, swarm-tree links thick, dark FLSs black
  stats.json        every statistic (planner/stats.py)
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from planner.plan import CAMERA_TYPES, NO_FLS, Plan
from planner.sampling import nearest_spacing
from planner.stats import branching, fls_tree_links, swarm_tree_links
from swarical.figures import pyplot, save_png
from swarical.files import atomic_output

MM = 1000.0


def write_report(plan: Plan, stats: dict, directory: str | os.PathLike[str]) -> list[Path]:
    """Write stats.json and every PNG into `directory` (each file atomically); returns the paths written."""
    out = Path(directory)
    written = []
    with atomic_output(out / "stats.json") as tmp:
        tmp.write_text(json.dumps(stats, indent=1, sort_keys=True))
    written.append(out / "stats.json")
    for name, draw in (("swarm_size", _swarm_size), ("link_length", _link_length), ("branching", _branching),
                       ("cameras", _cameras), ("nn_spacing", _nn_spacing), ("plan_3d", _plan_3d)):
        written.append(save_png(draw(plan), out / f"{name}.png", tight=False))
    return written


def _figure(title: str, three_d: bool = False):
    fig = pyplot().figure(figsize=(7.5, 6.5) if three_d else (6.4, 4.2))
    ax = fig.add_subplot(projection="3d") if three_d else fig.add_subplot()
    ax.set_title(title, fontsize=10)
    return fig, ax


def _finish(fig, ax, xlabel: str, ylabel: str, legend: bool = False):
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if legend:
        ax.legend()
    fig.tight_layout()
    return fig


def _band(ax, plan: Plan) -> None:
    for value in (plan.sensor.tmin_m, plan.sensor.tmax_m):
        ax.axvline(value * MM, color="k", linestyle="--", linewidth=0.8)


def _swarm_size(plan: Plan):
    fig, ax = _figure(f"Swarm size, G = {plan.group_size} ({plan.swarm_count} swarms)")
    sizes = np.bincount(plan.swarm, minlength=plan.swarm_count)
    ax.hist(sizes, bins=min(40, max(5, plan.swarm_count)), color="tab:blue")
    return _finish(fig, ax, "FLSs in a swarm (dark included)", "swarms")


def _link_length(plan: Plan):
    fig, ax = _figure("Distance between localizing and anchor FLS")
    fls_links, swarm_links = fls_tree_links(plan) * MM, swarm_tree_links(plan) * MM
    every = np.concatenate([fls_links, swarm_links])
    bins = np.linspace(every.min(), every.max(), 40) if every.size else 10
    ax.hist(fls_links, bins=bins, alpha=0.7, label=f"FLS-trees ({fls_links.size})")
    if swarm_links.size:
        ax.hist(swarm_links, bins=bins, alpha=0.7, label=f"swarm-tree ({swarm_links.size})")
    _band(ax, plan)
    ax.set_yscale("log")
    return _finish(fig, ax, "link length (mm); dashed: Tmin, Tmax", "links", legend=True)


def _branching(plan: Plan):
    fig, ax = _figure("Branching factor")
    fls_b = branching(plan.parent, plan.fls_count)
    swarm_b = branching(plan.swarm_parent, plan.swarm_count)
    top = int(max(fls_b.max(), swarm_b.max())) + 1
    width = 0.4
    ax.bar(np.arange(top) - width / 2, np.bincount(fls_b, minlength=top) / max(1, fls_b.size), width,
           label="FLS-trees: children per FLS")
    ax.bar(np.arange(top) + width / 2, np.bincount(swarm_b, minlength=top) / max(1, swarm_b.size), width,
           label="swarm-tree: child swarms per swarm")
    return _finish(fig, ax, "branching factor", "fraction", legend=True)


def _cameras(plan: Plan):
    fig, ax = _figure(f"Camera mix ({plan.options.get('cameras', '?')} rule, lens {plan.sensor.camera})")
    counts = np.bincount(plan.camera, minlength=len(CAMERA_TYPES))
    bars = ax.bar(CAMERA_TYPES, counts, color=["tab:orange", "tab:green", "tab:purple"])
    for bar, count in zip(bars, counts, strict=True):
        ax.annotate(f"{count} ({100 * count / plan.fls_count:.1f} %)", (bar.get_x() + bar.get_width() / 2,
                    bar.get_height()), ha="center", va="bottom", fontsize=8)
    return _finish(fig, ax, "camera type", "FLSs")


def _nn_spacing(plan: Plan):
    fig, ax = _figure("Nearest-neighbour spacing of illuminating FLSs")
    spacing = nearest_spacing(plan.positions[~plan.dark]) * MM
    ax.hist(spacing[np.isfinite(spacing)], bins=50, color="tab:gray")
    _band(ax, plan)
    return _finish(fig, ax, "nearest-neighbour distance (mm); dashed: Tmin, Tmax", "FLSs")


def _plan_3d(plan: Plan):
    """Left: 3D view; right: seen from above. FLS-tree links in the swarm's colour, the swarm-tree as thick black lines
    between swarm centres (its primary–anchor links are a few cm, too short to see at this scale), dark FLSs as x."""
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    plt = pyplot()
    p = plan.positions
    colours = plt.get_cmap("tab20")(plan.swarm % 20)
    child = np.flatnonzero(plan.parent != NO_FLS)
    fls_links = np.stack([p[child], p[plan.parent[child]]], axis=1)
    centres = np.array([p[plan.members(s)].mean(axis=0) for s in range(plan.swarm_count)])
    swarm_links = np.stack([centres[1:], centres[plan.swarm_parent[1:]]], axis=1)
    fig = plt.figure(figsize=(13, 6))
    fig.suptitle(f"{Path(plan.source).name}: {plan.fls_count} FLSs in {plan.swarm_count} swarms, "
                 f"{int(plan.dark.sum())} dark (x)", fontsize=10)
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax3.add_collection3d(Line3DCollection(fls_links, colors=colours[child], linewidths=0.6))
    ax3.add_collection3d(Line3DCollection(swarm_links, colors="black", linewidths=2.0))
    ax3.scatter(*p[plan.dark].T, c="black", s=14, marker="x", depthshade=False)
    span = (p.max(axis=0) - p.min(axis=0)).max() / 2
    centre = (p.max(axis=0) + p.min(axis=0)) / 2
    for setter, c in zip((ax3.set_xlim, ax3.set_ylim, ax3.set_zlim), centre, strict=True):
        setter(c - span, c + span)
    ax3.set_zlabel("z (m)")
    _finish(fig, ax3, "x (m)", "y (m)")
    from matplotlib.collections import LineCollection

    top = fig.add_subplot(1, 2, 2)
    top.add_collection(LineCollection(fls_links[:, :, :2], colors=colours[child], linewidths=0.6))
    top.add_collection(LineCollection(swarm_links[:, :, :2], colors="black", linewidths=2.0))
    top.scatter(*centres[:, :2].T, c="black", s=12)
    top.scatter(*p[plan.dark][:, :2].T, c="black", s=14, marker="x")
    top.set_aspect("equal")
    top.autoscale()
    top.set_title("seen from above (+z)", fontsize=9)
    return _finish(fig, top, "x (m)", "y (m)")
