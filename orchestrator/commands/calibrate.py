"""`hub calibrate --camera wide --marker-mm 4.7 -o DIR`: a synthetic calibration sweep, its plots and a fitted model."""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = "render and detect markers across distances and sizes; write CSV, Figure 6-9 plots and a fitted sensor model"

_PAPER_DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "camera-calibration" / \
    "paper-figure-data.csv"


def _millimetres(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated millimetres, got {text!r}") from None
    if not values or any(not v > 0 for v in values):
        raise argparse.ArgumentTypeError(f"expected positive millimetres, got {text!r}")
    return values


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("-o", "--output", metavar="DIR", required=True, help="folder for the CSV, plots and model")
    parser.add_argument("--camera", default="wide", help="camera preset or OpenCV calibration file (default wide)")
    parser.add_argument("--marker-mm", type=float, default=4.7, help="marker of Figures 6-7 (default 4.7)")
    parser.add_argument("--distances", type=_millimetres, metavar="MM,MM,...",
                        help="distances (default: the paper's, 40 to 300)")
    parser.add_argument("--sizes", type=_millimetres, metavar="MM,MM,...",
                        help="marker sizes (default: the paper's, 1.2 to 17.5)")
    parser.add_argument("--poses", type=int, default=16, help="perturbed poses per distance and size (default 16)")
    parser.add_argument("--refinements", default="subpix,authors",
                        help="corner refinements to run on every image (default subpix,authors)")
    parser.add_argument("--fit", default="subpix", help="refinement whose rows the sensor model is fitted to")
    parser.add_argument("--defocus-scale", type=float, help="thin-lens blur multiplier (default: wide 4.5, else 1)")
    parser.add_argument("--seed", type=int, default=0, help="random seed, recorded with the results (default 0)")
    parser.add_argument("--jobs", type=int, help="worker processes (default: all cores)")
    parser.add_argument("--paper-data", type=Path, default=_PAPER_DATA, help="paper-figure-data.csv to overlay")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    import json
    from dataclasses import asdict

    from sensing.cameras import get_camera
    from sensing.figures import read_paper_points, write_figures
    from sensing.fit import fit_params, save_fitted
    from sensing.ranges import derive_range
    from sensing.render import RenderOptions
    from sensing.sweep import DEFOCUS_SCALE, PAPER_DISTANCES_MM, PAPER_MARKERS_MM, SweepConfig, run_sweep, write_rows
    from swarical.errors import UserError
    from swarical.files import atomic_output

    camera = get_camera(args.camera)
    lens = camera.name.removesuffix("-datasheet")
    refinements = tuple(r.strip() for r in args.refinements.split(",") if r.strip())
    if args.fit not in refinements:
        raise UserError(f"--fit {args.fit!r} is not among --refinements {','.join(refinements)}")
    size_distance = camera.min_focus_m * 1000 or min(args.distances)
    distances = tuple(sorted(set(args.distances or PAPER_DISTANCES_MM) | {size_distance}))
    sizes = tuple(sorted(set(args.sizes or PAPER_MARKERS_MM) | {args.marker_mm}))
    scale = args.defocus_scale if args.defocus_scale is not None else DEFOCUS_SCALE.get(lens, 1.0)
    config = SweepConfig(camera.undistorted(), distances, sizes, args.poses, refinements, args.seed,
                         render=RenderOptions(defocus_scale=scale))
    print(f"sweep: {config.samples} images ({len(distances)} distances x {len(sizes)} sizes x {args.poses} poses), "
          f"camera {camera.name}, refinements {','.join(refinements)}, seed {args.seed}")
    rows = run_sweep(config, jobs=args.jobs, progress=not args.no_progress)
    out = Path(args.output)
    write_rows(out / "sweep.csv", rows)
    camera_ref = args.camera if args.camera == camera.name else str(Path(args.camera).resolve())
    params = fit_params(rows, config.camera, args.fit)
    save_fitted(out / "sensor-model.json", params, camera_ref, args.fit, args.seed, config.samples)
    record = {"camera": camera_ref, "marker_mm": args.marker_mm, "distances_mm": distances, "sizes_mm": sizes,
              "poses": args.poses, "refinements": refinements, "seed": args.seed, "render": asdict(config.render),
              "perturbation": {k: getattr(config, k) for k in ("tilt_deg", "yaw_deg", "yaw_jitter_deg", "offset_mm",
                                                               "marker_id")}}
    with atomic_output(out / "sweep.json") as tmp:
        tmp.write_text(json.dumps(record, indent=1) + "\n")
    paper = read_paper_points(args.paper_data) if args.paper_data.is_file() else None
    if paper is None:
        print(f"note: {args.paper_data} not found; plots without the paper's measurements")
    figures = write_figures(rows, out, lens, args.marker_mm, size_distance, paper)
    _print_summary(rows, args.marker_mm, refinements)
    tmin, tmax = derive_range(args.camera, args.marker_mm, 1.15, f"fitted:{out / 'sensor-model.json'}")
    print(f"fitted model ({args.fit}): {out / 'sensor-model.json'}; range with <= 1.15 % error for "
          f"{args.marker_mm:g} mm: [{tmin * 1000:.1f}, {tmax * 1000:.1f}] mm")
    print(f"wrote {out / 'sweep.csv'}, {out / 'sweep.json'} and {len(figures)} plots")
    return 0


def _print_summary(rows, marker_mm: float, refinements: tuple[str, ...]) -> None:
    import numpy as np

    from sensing.figures import curve, detection_pct, range_errors

    print(f"{marker_mm:g} mm marker: distance mm, then per refinement detection % / mean error % / sd %")
    curves = {}
    for ref in refinements:
        sel = [r for r in rows if r.refinement == ref and np.isclose(r.marker_mm, marker_mm)]
        curves[ref] = (curve(sel, lambda r: r.distance_mm, detection_pct),
                       curve(sel, lambda r: r.distance_mm, range_errors))
    for i, d in enumerate(curves[refinements[0]][0].x):
        cells = [f"{ref} {det.mean[i]:5.1f} / {err.mean[i]:+6.2f} / {err.sd[i]:5.2f}"
                 for ref, (det, err) in curves.items()]
        print(f"  {d:6.1f}  " + "   ".join(cells))
