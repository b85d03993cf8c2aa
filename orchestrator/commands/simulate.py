"""`hub simulate PLAN -o RUN.mcap`: run the FLS cores on a virtual clock and log everything in the one MCAP layout."""

from __future__ import annotations

import argparse

HELP = "simulate a show on a virtual clock (deterministic by seed) and write its MCAP log"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("plan", metavar="PLAN", help="plan file")
    parser.add_argument("-o", "--output", metavar="RUN.mcap", required=True, help="MCAP log to write")
    parser.add_argument("--technique", choices=("hc", "isr", "rsf"), default="isr", help="default isr")
    parser.add_argument("--duration", metavar="S", type=float, default=60.0, help="virtual seconds (default 60)")
    parser.add_argument("--seed", metavar="N", type=int, default=0, help="seed of every random draw (default 0)")
    parser.add_argument("--sensor", choices=("none", "reference", "model"), default="none",
                        help="camera error model (default none)")
    parser.add_argument("--reference-mode", action="store_true",
                        help="behave as the public reference implementation (SPEC.md 3.7-3.11): visible-neighbour "
                        "averaging within 8 cm, 5-move convergence, HC's 3 rounds, 0.5 s tick, shared dead-reckoning "
                        "draws per move index")
    parser.add_argument("--loss", metavar="P", type=float, default=0.0, help="per-receiver message loss (default 0)")
    parser.add_argument("--latency", metavar="S", type=float, default=0.001,
                        help="one-way message latency, seconds (default 0.001)")
    parser.add_argument("--dr-rng", choices=("independent", "shared_per_move_index"),
                        help="dead-reckoning draws (default: independent; shared in --reference-mode)")
    parser.add_argument("--sight", metavar="M", type=float,
                        help="see swarm-mates and anchors only within M metres (default: 0.08 in --reference-mode, "
                        "the reference's SWEET_RANGE[1]; 0.29, the wide camera's range, otherwise)")
    parser.add_argument("--core", metavar="NAME=VALUE", action="append", default=[],
                        help="set one option of the FLS core (agent/config.py CoreConfig), e.g. --core "
                        "quiet_tick_max_s=0.5 for the paper's 500 ms tick; repeatable")
    parser.add_argument("--show", default="sim", help="show name, the key prefix (default sim)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    import dataclasses
    import json
    import sys

    from tqdm import tqdm

    from agent.config import CoreConfig, WorldConfig, with_options
    from orchestrator.mcap_log import McapLog
    from orchestrator.simulate import SimConfig, Simulation, manifest
    from planner.plan_file import load_plan, plan_digest, plan_to_bytes
    from swarical.errors import UserError

    plan = load_plan(args.plan)
    try:
        sim = SimConfig(duration_s=args.duration, seed=args.seed, latency_s=args.latency, loss=args.loss,
                        show=args.show)
        if args.reference_mode:
            core = CoreConfig.reference(args.technique, sensor_error=args.sensor != "none")
            world = WorldConfig.reference(args.sensor)
        else:
            core, world = CoreConfig(technique=args.technique), WorldConfig(sensor=args.sensor)
        if args.dr_rng:
            world = dataclasses.replace(world, dr_rng=args.dr_rng)
        if args.sight is not None:
            if not args.sight > 0:
                raise ValueError(f"--sight {args.sight:g}: expected a positive number of metres")
            world = dataclasses.replace(world, visibility_m=args.sight)
        core = with_options(core, args.core)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    with McapLog(args.output) as log:
        log.attach_plan(plan_to_bytes(plan))
        log.add_manifest(manifest(plan_digest(plan), core, world, sim))
        simulation = Simulation(plan, core, world, sim, log)
        with tqdm(total=round(sim.duration_s), unit="s", desc="simulate", file=sys.stderr,
                  disable=args.quiet) as bar:
            summary = simulation.run(lambda t: bar.update(round(t) - bar.n))
    print(json.dumps({"output": args.output, **dataclasses.asdict(summary)}))
    return 0
