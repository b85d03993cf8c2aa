"""The planner end to end: an input (mesh, point cloud, reference plan or built-in shape) becomes a checked `Plan`.

Steps (paper section 3): shape → FLS cloud (sampling, meshes only) → k-means swarms → swarm-tree and FLS-trees →
dark FLSs → reserve standbys (`--standbys`, ours) → camera types. A reference `.txt` import replaces the first three
steps by the reference's own swarms and trees. Every option is recorded in the plan.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from planner import cameras, dark, sampling, shapes, swarms, trees
from planner.layout import Layout
from planner.plan import Plan, TrackingSensor
from planner.plan_checks import check_plan
from planner.reference_io import read_reference_plan
from planner.standbys import add_standbys
from swarical import __version__
from swarical.errors import UserError

DEFAULT_GROUP = 50
DEFAULT_RANGE_M = (0.06, 0.08)
DEFAULT_FLS_RADIUS_M = 0.0  # FLSs as points: the density is set by the sensor range alone (the paper needs R ≤ Tmax)
DEFAULT_LENS = "wide"
# The reference's standby slack is 0.1 planner units (pu). A reference plan's pu is its --scale (default: the paper's
# 3.4 cm); a cloud's pu is 1/100 of a cloud unit (SPEC 1.2), so --scale/100; meshes and built-ins use 3.4 cm.
REFERENCE_PU_M = 0.034
CLOUD_UNITS_PER_PU = 100.0


@dataclass(frozen=True)
class PlanRequest:
    """Everything `hub plan` takes; lengths in metres."""

    input: str
    group: int = DEFAULT_GROUP
    size_m: float | None = None
    scale: float | None = None
    axes: str | None = None
    tmin_m: float = DEFAULT_RANGE_M[0]
    tmax_m: float = DEFAULT_RANGE_M[1]
    seed: int = 0
    dark: str = "sighted"
    cameras: str = "fov"
    lens: str = DEFAULT_LENS
    fls_radius_m: float = DEFAULT_FLS_RADIUS_M
    error_pct: float | None = None  # the error the range was derived for (None: the range was given directly)
    # ours: swarms made Tmax-connected and the swarm-tree built over adjacent swarms (swarms.connect_swarms,
    # trees.swarm_tree_edges); False gives the paper's plain k-means cells and centre MST
    connect_swarms: bool = True
    # ours: "sighted" swarms and trees prefer links some camera type sees (trees.LineOfSight, and with connect_swarms
    # swarms.connect_swarms by seen links); "mst" the paper's plain MSTs
    trees: str = "sighted"
    # ours (session 18): with connect_swarms, "shallow" the swarm-tree of fewest levels over adjacent swarms
    # (planner.shallow_tree), "mst" their centre MST; without connect_swarms always the paper's centre MST
    swarm_tree: str = "shallow"
    # ours (issue 11): reserve standbys per swarm, dark leaves that take a failed FLS's role (planner.standbys)
    standbys: int = 0


@dataclass(frozen=True)
class PlanOutcome:
    """A plan and what the planner observed making it (not stored in the plan: it can be recomputed from it)."""

    plan: Plan
    unseen_links: np.ndarray  # ids of localizing FLSs whose target no camera type sees
    dark_crowded: int  # dark chains that could not be kept Tmin clear of every other FLS
    sampling: sampling.SamplingReport | None
    seconds: dict[str, float] = field(default_factory=dict)  # wall time per planner step


def check_request(request: PlanRequest) -> None:
    """Reject impossible options with a one-line `UserError`."""
    if request.group < 1:
        raise UserError(f"--group must be ≥ 1, got {request.group}")
    if not (np.isfinite(request.tmin_m) and np.isfinite(request.tmax_m)) or request.tmin_m <= 0:
        raise UserError(f"--range needs a positive TMIN, got {request.tmin_m} {request.tmax_m}")
    if request.tmin_m >= request.tmax_m:
        raise UserError(f"--range needs TMIN < TMAX, got {request.tmin_m} ≥ {request.tmax_m}")
    for name, value in (("--size", request.size_m), ("--scale", request.scale)):
        if value is not None and not (np.isfinite(value) and value > 0):
            raise UserError(f"{name} must be a positive number of metres, got {value}")
    if request.dark not in dark.DARK_RULES:
        raise UserError(f"--dark must be one of {', '.join(dark.DARK_RULES)}, got {request.dark!r}")
    if request.cameras not in cameras.CAMERA_RULES:
        raise UserError(f"--cameras must be one of {', '.join(cameras.CAMERA_RULES)}, got {request.cameras!r}")
    if request.trees not in trees.TREE_RULES:
        raise UserError(f"--trees must be one of {', '.join(trees.TREE_RULES)}, got {request.trees!r}")
    if request.swarm_tree not in trees.SWARM_TREE_RULES:
        raise UserError(f"--swarm-tree must be one of {', '.join(trees.SWARM_TREE_RULES)}, got {request.swarm_tree!r}")
    if request.standbys < 0:
        raise UserError(f"--standbys must be ≥ 0, got {request.standbys}")
    if not request.fls_radius_m >= 0:
        raise UserError(f"FLS radius must be ≥ 0, got {request.fls_radius_m}")


def plan_from_input(request: PlanRequest) -> PlanOutcome:
    """Plan `request.input` with the request's options (the entry point of `hub plan`)."""
    check_request(request)
    sensor = TrackingSensor(tmin_m=request.tmin_m, tmax_m=request.tmax_m, fls_radius_m=request.fls_radius_m,
                            camera=request.lens, error_pct=request.error_pct)
    clock = _StepClock()
    report = None
    if shapes.is_reference_plan(request.input):
        if request.axes is not None or request.size_m is not None:
            raise UserError(f"{request.input}: --axes and --size do not apply to a reference plan (use --scale)")
        scale = REFERENCE_PU_M if request.scale is None else request.scale
        layout = read_reference_plan(request.input, scale)
        source_kind = "reference-plan"
        clock.step("load")
    else:
        shape = shapes.load_shape(request.input, size_m=request.size_m, scale=request.scale, axes=request.axes,
                                  grid_spacing_m=(request.tmin_m + request.tmax_m) / 2)
        cloud_scale = request.scale is not None and shape.mesh is None
        scale = request.scale / CLOUD_UNITS_PER_PU if cloud_scale else REFERENCE_PU_M
        clock.step("load")
        if shape.mesh is not None:
            points, report = sampling.sample_mesh(shape.mesh, sensor, np.random.default_rng(request.seed))
            clock.step("sample")
        else:
            points = shape.points
        partition = swarms.kmeans_swarms(points, request.group, request.seed)
        if request.connect_swarms:
            partition = swarms.connect_swarms(points, partition, request.tmax_m)
            if request.trees == "sighted":  # then by seen links, then by range again (swarms.connect_swarms)
                partition = swarms.connect_swarms(points, partition, request.tmax_m, request.lens)
                partition = swarms.connect_swarms(points, partition, request.tmax_m)
        clock.step("swarms")
        sight = trees.LineOfSight(request.tmax_m, request.lens) if request.trees == "sighted" else None
        layout = trees.build_layout(points, partition, request.tmax_m if request.connect_swarms else None, sight,
                                    request.swarm_tree)
        clock.step("trees")
        source_kind = shape.kind
    layout, dark_report = dark.insert_dark(layout, request.dark, request.tmin_m, request.tmax_m,
                                           leg_slack_m=dark.REFERENCE_LEG_SLACK_PU * scale, lens=request.lens)
    clock.step("dark")
    layout, standby = add_standbys(layout, request.standbys, request.tmin_m, request.tmax_m, request.lens)
    camera, unseen = cameras.assign_cameras(layout, request.cameras, request.lens)
    clock.step("cameras")
    plan = _plan(layout, camera, standby, sensor, request, source_kind)
    check_plan(plan, f"plan of {request.input}")
    clock.step("check")
    return PlanOutcome(plan=plan, unseen_links=unseen, dark_crowded=dark_report.crowded, sampling=report,
                       seconds=clock.seconds)


class _StepClock:
    """Wall time of consecutive steps."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self._last = time.perf_counter()

    def step(self, name: str) -> None:
        now = time.perf_counter()
        self.seconds[name] = now - self._last
        self._last = now


def _plan(layout: Layout, camera: np.ndarray, standby: np.ndarray, sensor: TrackingSensor, request: PlanRequest,
          kind: str) -> Plan:
    options = {"dark": request.dark, "cameras": request.cameras, "input_kind": kind,
               "connect_swarms": str(request.connect_swarms and kind != "reference-plan").lower()}
    if kind != "reference-plan":
        options["trees"] = request.trees
        if request.connect_swarms:
            options["swarm_tree"] = request.swarm_tree
    if request.standbys:
        options["standbys"] = str(request.standbys)
    for key, value in (("size_m", request.size_m), ("scale", request.scale), ("axes", request.axes)):
        if value is not None:
            options[key] = str(value)
    return Plan(positions=layout.positions, dark=layout.dark, swarm=layout.swarm, parent=layout.parent,
                anchor=layout.anchor, camera=camera, swarm_parent=layout.swarm_parent, sensor=sensor,
                seed=request.seed, source=request.input, group_size=request.group, options=options,
                planner_version=__version__, standby=standby)
