"""`hub plan INPUT -o PLAN`: make a plan from a mesh, point cloud, reference plan or built-in shape."""

from __future__ import annotations

import argparse

from swarical.errors import UserError

HELP = "plan a shape (mesh, point cloud, reference .txt or builtin:NAME) into a plan file"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("input", metavar="INPUT", help="mesh (.obj .stl .ply .off .glb), point cloud (.xyz .csv .ply), "
                        "reference plan (.txt with its two JSONs) or builtin:chess|sphere|torus|grid")
    parser.add_argument("-o", "--output", metavar="PLAN", required=True, help="plan file to write")
    parser.add_argument("--group", "-G", metavar="G", type=int, default=50, help="target swarm size (default 50)")
    parser.add_argument("--size", metavar="METRES", type=float, help="longest side of the shape (meshes 1.5 m, "
                        "built-ins 1 m by default)")
    parser.add_argument("--scale", metavar="FACTOR", type=float, help="metres per input unit (reference .txt: per "
                        "planner unit, default 0.034)")
    parser.add_argument("--axes", metavar="PERM", help="axis permutation applied first, e.g. zxy: (x,y,z) := (z,x,y)")
    parser.add_argument("--range", metavar=("TMIN", "TMAX"), type=float, nargs=2,
                        help="tracking sensor range in metres (default 0.06 0.08, or derived with --max-error-pct)")
    parser.add_argument("--max-error-pct", metavar="E", type=float, help="derive the range instead: where the lens "
                        "(--lens) sees a --marker-mm marker with at most E %% range error under --error-model")
    parser.add_argument("--marker-mm", metavar="MM", type=float, default=4.7, help="printed marker side for "
                        "--max-error-pct (default 4.7)")
    parser.add_argument("--error-model", metavar="MODEL", default="model", help="sensor model for --max-error-pct: "
                        "model (ours, default), paper (the authors' measured curve) or fitted:<file or name>")
    parser.add_argument("--seed", type=int, default=0, help="random seed, recorded in the plan (default 0)")
    parser.add_argument("--dark", choices=("sighted", "chain", "reference", "none"), default="sighted",
                        help="dark standby FLSs on links longer than TMAX; sighted (default) also detours every link "
                        "no camera type sees through one dark FLS with both legs seen (--lens)")
    parser.add_argument("--cameras", choices=("fov", "reference"), default="fov",
                        help="camera-type rule (default fov)")
    parser.add_argument("--lens", default="wide", help="lens preset for the fov rule (default wide)")
    parser.add_argument("--swarms", choices=("connected", "kmeans"), default="connected",
                        help="connected (default): k-means cells repaired so each swarm is linked within TMAX and the "
                        "swarm-tree joins adjacent swarms; kmeans: the paper's plain cells and centre MST")
    parser.add_argument("--trees", choices=("sighted", "mst"), default="sighted",
                        help="sighted (default): FLS-trees, primaries/anchors and swarm-tree prefer links within TMAX "
                        "that some camera type sees (--lens); mst: the paper's plain minimum spanning trees")
    parser.add_argument("--swarm-tree", choices=("shallow", "mst"), default="shallow",
                        help="with --swarms connected: shallow (default) the swarm-tree of fewest levels over adjacent "
                        "swarms, rooted at the central swarm; mst: their centre MST (before session 18)")
    parser.add_argument("--standbys", metavar="K", type=int, default=0,
                        help="hot standbys: K dark reserve FLSs per swarm, leaves of its FLS-tree, each taking a "
                        "failed FLS's role in the show (default 0)")
    parser.add_argument("--report", metavar="DIR", help="also write statistics (JSON) and PNG plots here")
    parser.add_argument("--export-reference", metavar="TXT", help="also write the plan in the reference's format "
                        "(TXT plus two JSON companions, planner units = metres / 0.034)")


def run(args: argparse.Namespace) -> int:
    from dataclasses import asdict

    from planner.pipeline import PlanRequest, plan_from_input
    from planner.plan_file import save_plan
    from planner.stats import plan_statistics, summary_line

    tmin_m, tmax_m = _tracking_range(args)
    outcome = plan_from_input(PlanRequest(
        input=args.input, group=args.group, size_m=args.size, scale=args.scale, axes=args.axes,
        tmin_m=tmin_m, tmax_m=tmax_m, seed=args.seed, dark=args.dark, cameras=args.cameras,
        lens=args.lens, connect_swarms=args.swarms == "connected", trees=args.trees,
        swarm_tree=args.swarm_tree,
        error_pct=args.max_error_pct, standbys=args.standbys))
    stats = plan_statistics(outcome.plan)
    if outcome.sampling is not None:
        stats["sampling"] = asdict(outcome.sampling)
    stats["dark_chains_crowded"] = outcome.dark_crowded
    save_plan(outcome.plan, args.output)
    if args.export_reference:
        from planner.pipeline import REFERENCE_PU_M
        from planner.reference_io import write_reference_plan

        write_reference_plan(outcome.plan, args.export_reference, REFERENCE_PU_M)
    if args.report:
        from planner.plots import write_report

        write_report(outcome.plan, stats, args.report)
    print(f"{args.output}: {summary_line(stats)}")
    if outcome.sampling is not None:
        report = outcome.sampling
        print(f"sampled {report.count} FLSs on {report.area_m2:.3g} m² ({density_verdict(report)}); "
              "nearest-neighbour spacing "
              f"{1000 * report.nn_min_m:.1f}/{1000 * report.nn_median_m:.1f}/{1000 * report.nn_max_m:.1f} mm "
              f"min/median/max, {100 * report.nn_in_range:.1f} % in [TMIN, TMAX], {report.iterations} relaxation steps")
    return 0


def _tracking_range(args: argparse.Namespace) -> tuple[float, float]:
    """The range given by --range, or the one the sensing model derives from --max-error-pct."""
    from planner.pipeline import DEFAULT_RANGE_M

    if args.max_error_pct is None:
        return tuple(args.range) if args.range else DEFAULT_RANGE_M
    if args.range:
        raise UserError("give either --range or --max-error-pct, not both")
    from sensing.ranges import derive_range

    tmin_m, tmax_m = derive_range(args.lens, args.marker_mm, args.max_error_pct, args.error_model)
    print(f"range from {args.error_model} model, {args.lens} lens, {args.marker_mm} mm marker, "
          f"≤ {args.max_error_pct} % error: {1000 * tmin_m:.1f}–{1000 * tmax_m:.1f} mm")
    return tmin_m, tmax_m



def density_verdict(report) -> str:
    """Where the count lies against the paper's density bounds, and whether that matters (docs/PLANNER.md step 1)."""
    bounds = f"paper's density bounds {report.count_min:.0f}–{report.count_max:.0f}"
    if report.count < report.count_min:
        return (f"under the {bounds}, as expected: the spacing limit binds first; what matters is that the spacings "
                "below lie in [TMIN, TMAX]")
    if report.count > report.count_max:
        return f"over the {bounds}: FLSs closer than the sensor's Tmin"
    return f"within the {bounds}"
