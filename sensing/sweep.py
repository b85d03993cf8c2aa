"""The calibration sweep: render a marker across distances, marker sizes and small pose perturbations, detect it with
each corner refinement, and record what came out (the synthetic counterpart of the paper's Figures 6–9).

Every sample has its own generator, seeded from (seed, sample index), so results do not depend on how the samples
are spread over worker processes.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Iterator
from dataclasses import astuple, dataclass, field, fields
from multiprocessing import get_context
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from sensing.cameras import Camera
from sensing.pose import REFINEMENTS, PoseEstimator
from sensing.render import MarkerPlacement, RenderOptions, facing_pose, render_marker
from swarical.errors import UserError
from swarical.files import atomic_output

PAPER_DISTANCES_MM = (40.0, 42.5, 45.0, 50.0, 60.0, 70.0, 75.0, 80.0, 100.0, 150.0, 200.0, 300.0)
PAPER_MARKERS_MM = (1.2, 1.8, 2.3, 2.9, 3.5, 4.7, 5.9, 10.4, 17.5)
# Thin-lens blur multiplier that gives each lens its measured near cut-off (SENSING.md: the wide lens needs 4–5×).
DEFOCUS_SCALE = {"wide": 4.5, "regular": 1.0}


@dataclass(frozen=True)
class SweepConfig:
    """What to sweep. Perturbations per sample: tilt about the marker's x and y axes uniform in ±tilt_deg, in-plane
    turn uniform in yaw_deg ± yaw_jitter_deg (the authors' rig: yaw 90), lateral offset uniform in ±offset_mm."""

    camera: Camera
    distances_mm: tuple[float, ...] = PAPER_DISTANCES_MM
    markers_mm: tuple[float, ...] = PAPER_MARKERS_MM
    poses: int = 16
    refinements: tuple[str, ...] = ("subpix", "authors")
    seed: int = 0
    tilt_deg: float = 3.0
    yaw_deg: float = 90.0
    yaw_jitter_deg: float = 10.0
    offset_mm: float = 1.0
    marker_id: int = 0
    render: RenderOptions = field(default_factory=RenderOptions)

    def __post_init__(self):
        bad = [r for r in self.refinements if r not in REFINEMENTS]
        if bad:
            raise UserError(f"corner refinement {bad[0]!r}: expected one of {', '.join(REFINEMENTS)}")
        if self.poses < 1:
            raise UserError(f"poses per point {self.poses}: expected at least 1")
        for name in ("distances_mm", "markers_mm"):
            values = getattr(self, name)
            if not values or any(not (v > 0 and math.isfinite(v)) for v in values):
                raise UserError(f"{name.removesuffix('_mm')}: expected positive millimetres, got {values}")

    @property
    def samples(self) -> int:
        return len(self.distances_mm) * len(self.markers_mm) * self.poses


@dataclass(frozen=True)
class SweepRow:
    """One image × one refinement. Errors: range in % of the true range; tilt_x/tilt_y/yaw the rotation error about
    the marker's own axes (degrees); roll/pitch/yaw_err the error of the reported Euler angles (as the paper's
    Figure 9); lateral the position error across the line of sight (mm)."""

    sample: int
    refinement: str
    marker_mm: float
    distance_mm: float
    true_range_mm: float
    depth_mm: float
    side_px: float
    detected: bool
    measured_mm: float = math.nan
    error_pct: float = math.nan
    lateral_mm: float = math.nan
    lateral_x_mm: float = math.nan
    lateral_y_mm: float = math.nan
    tilt_x_deg: float = math.nan
    tilt_y_deg: float = math.nan
    yaw_deg: float = math.nan
    roll_err_deg: float = math.nan
    pitch_err_deg: float = math.nan
    yaw_err_deg: float = math.nan
    reprojection_px: float = math.nan
    ambiguity: float = math.nan


COLUMNS = tuple(f.name for f in fields(SweepRow))


def _tasks(config: SweepConfig) -> Iterator[tuple[int, float, float]]:
    index = 0
    for marker in config.markers_mm:
        for distance in config.distances_mm:
            for _ in range(config.poses):
                yield index, marker, distance
                index += 1


_WORKER: dict = {}


def _init_worker(config: SweepConfig) -> None:
    import cv2

    cv2.setNumThreads(1)
    _WORKER.clear()
    _WORKER["config"] = config


def _estimator(config: SweepConfig, marker_mm: float, refinement: str) -> PoseEstimator:
    key = (marker_mm, refinement)
    cache = _WORKER.setdefault("estimators", {})
    if key not in cache:
        cache[key] = PoseEstimator(config.camera, marker_mm / 1000.0, refinement=refinement)
    return cache[key]


def _run_sample(task: tuple[int, float, float]) -> list[SweepRow]:
    config: SweepConfig = _WORKER["config"]
    index, marker_mm, distance_mm = task
    rng = np.random.default_rng([config.seed, index])
    tilt = rng.uniform(-config.tilt_deg, config.tilt_deg, 2)
    yaw = config.yaw_deg + rng.uniform(-config.yaw_jitter_deg, config.yaw_jitter_deg)
    offset = rng.uniform(-config.offset_mm, config.offset_mm, 2) / 1000.0
    rotation, translation = facing_pose(distance_mm / 1000.0, tilt[0], tilt[1], yaw, tuple(offset))
    placement = MarkerPlacement(config.marker_id, marker_mm / 1000.0, rotation, translation)
    image = render_marker(config.camera, placement, config.render, rng)
    true_range = float(np.linalg.norm(translation))
    base = {"sample": index, "marker_mm": marker_mm, "distance_mm": distance_mm, "true_range_mm": true_range * 1000,
            "depth_mm": translation[2] * 1000, "side_px": config.camera.fx * marker_mm / (translation[2] * 1000)}
    rows = []
    for refinement in config.refinements:
        found = [p for p in _estimator(config, marker_mm, refinement).detect(image) if p.marker_id == config.marker_id]
        if not found:
            rows.append(SweepRow(refinement=refinement, detected=False, **base))
            continue
        pose = found[0]
        unit = translation / true_range
        miss = pose.tvec - translation
        across = miss - unit * (miss @ unit)
        err = Rotation.from_matrix(rotation.T @ pose.rotation).as_rotvec(degrees=True)
        roll, pitch, yaw_e = (pose.rpy_deg - _euler(rotation) + 180.0) % 360.0 - 180.0
        rows.append(SweepRow(refinement=refinement, detected=True, measured_mm=pose.distance_m * 1000,
                             error_pct=(pose.distance_m / true_range - 1) * 100,
                             lateral_mm=float(np.linalg.norm(across)) * 1000,
                             lateral_x_mm=across[0] * 1000, lateral_y_mm=across[1] * 1000,
                             tilt_x_deg=err[0], tilt_y_deg=err[1], yaw_deg=err[2], roll_err_deg=roll,
                             pitch_err_deg=pitch, yaw_err_deg=yaw_e, reprojection_px=pose.reprojection_px,
                             ambiguity=pose.ambiguity, **base))
    return rows


def _euler(rotation: np.ndarray) -> np.ndarray:
    return Rotation.from_matrix(rotation).as_euler("xyz", degrees=True)


def run_sweep(config: SweepConfig, jobs: int | None = None, progress: bool = True) -> list[SweepRow]:
    """All rows, in sample order. jobs: worker processes (default: all cores; 1 runs in this process)."""
    jobs = jobs or os.cpu_count() or 1
    tasks = list(_tasks(config))
    from tqdm import tqdm

    bar = tqdm(total=len(tasks), desc="calibration sweep", unit="img", disable=not progress)
    rows: list[SweepRow] = []
    try:
        if jobs == 1:
            _init_worker(config)
            for task in tasks:
                rows.extend(_run_sample(task))
                bar.update()
        else:
            with get_context("spawn").Pool(jobs, initializer=_init_worker, initargs=(config,)) as pool:
                for result in pool.imap(_run_sample, tasks, chunksize=max(1, len(tasks) // (jobs * 16))):
                    rows.extend(result)
                    bar.update()
    finally:
        bar.close()
    return rows


def write_rows(path: Path, rows: list[SweepRow]) -> None:
    with atomic_output(path) as tmp, open(tmp, "w", newline="") as out:
        writer = csv.writer(out)
        writer.writerow(COLUMNS)
        for row in rows:
            writer.writerow([int(v) if isinstance(v, bool) else f"{v:.6g}" if isinstance(v, float) else v
                             for v in astuple(row)])


def read_rows(path: Path) -> list[SweepRow]:
    """Rows of a sweep CSV written by `write_rows`."""
    types = {f.name: f.type for f in fields(SweepRow)}
    try:
        with open(path, newline="") as f:
            reader = csv.DictReader(f)
            if tuple(reader.fieldnames or ()) != COLUMNS:
                raise UserError(f"{path}: not a sweep CSV (expected columns {', '.join(COLUMNS)})")
            return [SweepRow(**{k: _parse(types[k], v) for k, v in row.items()}) for row in reader]
    except OSError as exc:
        raise UserError(f"{path}: cannot read ({exc.strerror})") from None
    except ValueError as exc:
        raise UserError(f"{path}: bad value in sweep CSV ({exc})") from None


def _parse(kind: str, text: str):
    if kind == "int":
        return int(text)
    if kind == "bool":
        return text == "1"
    if kind == "str":
        return text
    return float(text)
