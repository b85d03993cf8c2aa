"""The best HD the reference's rules can reach after K localization steps per FLS (issue 3, reference mode).

An idealised bound, not a simulation. It starts from the real post-deployment positions of the simulator's reference
mode: every FLS flies from its dispatcher to its target with the shared dead-reckoning draws of move index 0
(`WorldConfig.reference`, `agent.body`). It then applies K steps of the reference's intra-swarm averaging
(SPEC.md 3.7), with no dead-reckoning error on the corrections (which can only add error):

    x_i += 1/(n_i + 1) * sum over swarm-mates j with |x_i - x_j| <= sight of [(g_i - g_j) - (1 + e)(x_i - x_j)]

either to all FLSs at once (`sync`) or one FLS after another in a random order (`sequential`, Gauss-Seidel). The
root swarm stops after `--root-steps` steps (default 5: the reference's waiting mode, which only a FOLLOW(stop)
ends and the root swarm never gets), or never (`all`). Finally each swarm is translated, parents first, so that its
primary p and anchor a satisfy the reference's inter-swarm rule exactly: (1 + e)(x_p - x_a) = g_p - g_a
(SPEC.md 3.8/3.9). e is the reference's bias e(7 cm) = 1.13537 %, or 0 with `--no-error`.

It prints, for each K, the HD (mm) against the plan's positions as `hub metrics` computes it (centroid alignment,
dark FLSs included). It shows what level the reference's own rules lead to after K moves per FLS, to compare with a
reference-mode run that makes that many moves (an idealised best case: the HD is not monotone in K, so one run can
land a little below it).

    .venv/bin/hub plan ../shared/data/reference-plans/skateboard_1372_50_spanning_2.txt -o /tmp/bound/sk.plan \\
        --scale 0.034 --range 0.0612 0.0782 --dark reference --cameras reference
    .venv/bin/python bench/bench_reference_bound.py /tmp/bound/sk.plan [--steps 5,30,60,120,240,1000] [--seed 0]
        [--sight 0.08] [--root-steps 5|all] [--order sync|sequential] [--no-error]

`--seed` seeds the deployment draws (as `hub simulate --seed`); the sequential order is drawn from seed + 1, a
stream of its own.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from scipy.spatial import cKDTree

from agent.body import Body, make_draws
from agent.config import REFERENCE_VISIBILITY_M, WorldConfig
from orchestrator.assignments import assignment_for
from orchestrator.metrics import hausdorff_chamfer
from orchestrator.simulate import SimConfig
from planner.plan import Plan
from planner.plan_file import load_plan
from sensing.error_models import reference_error_fraction
from swarical.cli import run_main

DEFAULT_STEPS = "5,30,60,120,240,1000"
REFERENCE_ROOT_STEPS = 5  # the reference's count mode: waiting after 5 moves (SPEC.md 3.7)
ROOT_SWARM = 0


def deployed_positions(plan: Plan, seed: int) -> np.ndarray:
    """(N, 3) where the simulator's reference mode lands every FLS after its deployment flight (move index 0)."""
    world = WorldConfig.reference("reference")
    draws = make_draws(world.dr_rng, seed, plan.fls_count)
    dispatchers = SimConfig(seed=seed).dispatchers
    out = np.empty((plan.fls_count, 3))
    for fid in range(plan.fls_count):
        a = assignment_for(plan, fid, dispatchers)
        body = Body(fid, a.dispatcher, draws, world.dr_angle_deg)
        body.start_move(tuple(float(t - d) for t, d in zip(a.target, a.dispatcher, strict=True)))
        out[fid] = body.finish_move()
    return out


def sync_step(x: np.ndarray, g: np.ndarray, swarm: np.ndarray, moving: np.ndarray, sight: float, e: float) -> None:
    """One averaging step of every FLS of the swarms flagged in `moving` (by swarm id), all at once, in place."""
    pairs = cKDTree(x).query_pairs(sight, output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    keep = (swarm[i] == swarm[j]) & moving[swarm[i]]
    i, j = i[keep], j[keep]
    term = (g[i] - g[j]) - (1.0 + e) * (x[i] - x[j])
    corr = np.zeros_like(x)
    np.add.at(corr, i, term)
    np.add.at(corr, j, -term)
    seen = np.bincount(i, minlength=len(x)) + np.bincount(j, minlength=len(x))
    x += corr / (seen + 1)[:, None]


def sequential_step(x: np.ndarray, g: np.ndarray, members: list[np.ndarray], moving: np.ndarray, sight: float,
                    e: float, rng: np.random.Generator) -> None:
    """One averaging step of every FLS of the moving swarms, one after another in a random order, in place."""
    for sid, idx in enumerate(members):
        if not moving[sid]:
            continue
        xs, gs = x[idx], g[idx]
        for k in rng.permutation(len(idx)):
            near = np.einsum("ij,ij->i", xs - xs[k], xs - xs[k]) <= sight * sight
            near[k] = False
            if near.any():
                xs[k] += ((gs[k] - gs[near]) - (1.0 + e) * (xs[k] - xs[near])).sum(axis=0) / (near.sum() + 1)
        x[idx] = xs


def place_swarms(x: np.ndarray, plan: Plan, e: float) -> np.ndarray:
    """`x` with every non-root swarm translated, parents first, so that (1 + e)(x_p - x_a) = g_p - g_a exactly."""
    y = x.copy()
    g = plan.positions
    for sid in range(1, plan.swarm_count):  # a parent swarm has a smaller id than its children (planner.plan)
        p = int(plan.primaries[sid])
        a = int(plan.anchor[p])
        y[plan.swarm == sid] += y[a] + (g[p] - g[a]) / (1.0 + e) - y[p]
    return y


def parse_steps(text: str) -> list[int]:
    try:
        steps = sorted({int(k) for k in text.split(",")})
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected step counts, e.g. {DEFAULT_STEPS}") from None
    if steps[0] < 0:
        raise argparse.ArgumentTypeError(f"{text!r}: step counts must be ≥ 0")
    return steps


def parse_root_steps(text: str) -> int | None:
    if text == "all":
        return None
    if not text.isdigit():
        raise argparse.ArgumentTypeError(f"{text!r}: expected a number of steps ≥ 0, or 'all'")
    return int(text)


def positive(text: str) -> float:
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a positive number of metres")
    return value


def run(args: argparse.Namespace) -> int:
    started = time.perf_counter()
    plan = load_plan(args.plan)
    g = plan.positions
    e = 0.0 if args.no_error else reference_error_fraction()
    x = deployed_positions(plan, args.seed)
    members = [plan.members(sid) for sid in range(plan.swarm_count)]
    rng = np.random.default_rng(args.seed + 1)
    root = "never frozen" if args.root_steps is None else f"frozen after {args.root_steps} steps"
    print(f"# {args.plan}: {plan.fls_count} FLSs, {plan.swarm_count} swarms; seed {args.seed}, e = {e:.7f}, "
          f"sight {args.sight:g} m, {args.order}, root swarm {root}; "
          f"deployment HD {hausdorff_chamfer(x, g)[0] * 1e3:.2f} mm")
    moving = np.ones(plan.swarm_count, dtype=bool)
    done = 0
    for k in args.steps:
        while done < k:
            moving[ROOT_SWARM] = args.root_steps is None or done < args.root_steps
            if args.order == "sync":
                sync_step(x, g, plan.swarm, moving, args.sight, e)
            else:
                sequential_step(x, g, members, moving, args.sight, e, rng)
            done += 1
        hd, _, _ = hausdorff_chamfer(place_swarms(x, plan, e), g)
        print(f"K={k:5d}  HD {hd * 1e3:8.3f} mm", flush=True)
    print(f"# {time.perf_counter() - started:.1f} s")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("plan", help="plan file (hub plan)")
    parser.add_argument("--steps", type=parse_steps, default=parse_steps(DEFAULT_STEPS),
                        help=f"localization steps per FLS to report (default {DEFAULT_STEPS})")
    parser.add_argument("--seed", type=int, default=0, help="seed of the deployment draws (default 0)")
    parser.add_argument("--sight", type=positive, default=REFERENCE_VISIBILITY_M,
                        help=f"a swarm-mate is seen within this true distance (default {REFERENCE_VISIBILITY_M} m)")
    parser.add_argument("--root-steps", type=parse_root_steps, default=REFERENCE_ROOT_STEPS,
                        help=f"steps of the root swarm before it freezes, or 'all' (default {REFERENCE_ROOT_STEPS})")
    parser.add_argument("--order", choices=("sync", "sequential"), default="sync",
                        help="all FLSs at once (default) or one after another in a random order")
    parser.add_argument("--no-error", action="store_true", help="e = 0 instead of the reference's bias")
    return run_main(parser.prog, parser, run, argv)


if __name__ == "__main__":
    sys.exit(main())
