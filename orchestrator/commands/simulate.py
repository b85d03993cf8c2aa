"""`hub simulate PLAN -o RUN.mcap`: run the FLS cores on a virtual clock and log everything in the one MCAP layout."""

from __future__ import annotations

import argparse

HELP = "simulate a show on a virtual clock (deterministic by seed) and write its MCAP log"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from agent.show_config import add_show_arguments  # numpy and the FLS core: only for this command

    parser.add_argument("plan", metavar="PLAN", help="plan file")
    parser.add_argument("-o", "--output", metavar="RUN.mcap", required=True, help="MCAP log to write")
    parser.add_argument("--duration", metavar="S", type=float, default=60.0, help="virtual seconds (default 60)")
    parser.add_argument("--loss", metavar="P", type=float, default=0.0, help="per-receiver message loss (default 0)")
    parser.add_argument("--fail", metavar="FRACTION@T",
                        help="this fraction of the FLSs (seeded choice) fails at virtual time T, e.g. 0.05@20")
    parser.add_argument("--fail-ids", metavar="LIST@T", help="these FLSs fail at virtual time T, e.g. 3,10-12@20")
    parser.add_argument("--back-ids", metavar="LIST@T",
                        help="these failed FLSs come back at virtual time T, as in a restarted agent process (with "
                        "standbys, one whose role a standby took stands down to a reserve's slot), e.g. 3@30")
    parser.add_argument("--latency", metavar="S", type=float, default=0.001,
                        help="one-way message latency, seconds (default 0.001); with --hosts, between processes only")
    parser.add_argument("--dispatch-rate", metavar="HZ", type=float, default=0.0,
                        help="FLSs each dispatcher launches a second, one after another, as hub serve --dispatch-rate "
                        "(default 0: all at once)")
    parser.add_argument("--hosts", metavar="N", type=int, default=1,
                        help="emulate N agent processes: messages inside one arrive at once, between two after "
                        "--latency (default 1: every message after --latency)")
    parser.add_argument("--placement", choices=("swarms", "ids"), default="swarms",
                        help="with --hosts: whole swarms per process (as agent --swarms) or contiguous id ranges "
                        "(as agent --ids, which splits swarms); default swarms")
    parser.add_argument("--host-cost", metavar="S", type=float, default=0.0,
                        help="emulate loaded agent processes (one, or --hosts): each kernel event costs S seconds of "
                        "its process's time and what falls due while it is busy waits, as on a wall-clock agent that "
                        "cannot keep up; the summary gains the timer lateness (default 0: every entry on time)")
    parser.add_argument("--flight-log", metavar="DIR",
                        help="also write every input of every FLS core, with its answer, to DIR/sim.mcap "
                        "(for `hub replay --redrive DIR`)")
    add_show_arguments(parser)
    parser.add_argument("--show", default="sim", help="show name, the key prefix (default sim)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    import dataclasses
    import json
    import sys
    from pathlib import Path

    from tqdm import tqdm

    from agent.runtime.flight_log import FlightLog
    from agent.runtime.kernel import lateness_ms
    from agent.show_config import from_args
    from orchestrator.fault_injection import fraction_failure, ids_failure
    from orchestrator.simulate import SimConfig, Simulation, manifest
    from planner.plan_file import load_plan, plan_digest, plan_to_bytes
    from swarical.errors import UserError
    from swarical.mcap_log import McapLog

    plan = load_plan(args.plan)
    config = from_args(args, plan.sensor.camera)
    failures = []
    if args.fail is not None:
        failures.append(fraction_failure(args.fail, plan.fls_count, config.seed))
    if args.fail_ids is not None:
        failures.append(ids_failure(args.fail_ids, plan.fls_count))
    returns = (ids_failure(args.back_ids, plan.fls_count, "--back-ids"),) if args.back_ids is not None else ()
    try:
        sim = SimConfig(duration_s=args.duration, seed=args.seed, latency_s=args.latency, loss=args.loss,
                        show=args.show, hosts=args.hosts, placement=args.placement, dispatch_rate_hz=args.dispatch_rate,
                        host_cost_s=args.host_cost, failures=tuple(failures), returns=returns)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    core, world = config.core_config(), config.world()
    if sim.host_cost_s > 0 and core.technique == "swarmer":
        raise UserError("--host-cost: not for --technique swarmer yet (its runner has a loop of its own)")
    if args.flight_log and core.technique == "swarmer":  # issue 9: `hub replay --redrive` re-drives FlsCore only
        raise UserError("--flight-log: not for --technique swarmer yet (hub replay --redrive re-drives FlsCore only)")
    flight_log = FlightLog(Path(args.flight_log) / "sim.mcap") if args.flight_log else None
    try:
        with McapLog(args.output) as log:
            log.attach_plan(plan_to_bytes(plan))
            log.add_manifest(manifest(plan_digest(plan), core, world, sim))
            simulation = Simulation(plan, core, world, sim, log, flight_log, lens=config.lens)
            with tqdm(total=round(sim.duration_s), unit="s", desc="simulate", file=sys.stderr,
                      disable=args.quiet) as bar:
                summary = simulation.run(lambda t: bar.update(round(t) - bar.n))
    except BaseException:
        if flight_log is not None:
            flight_log.abort()
        raise
    if flight_log is not None:
        flight_log.close()
    loaded = {} if simulation.load is None else {"timer_lateness_ms": lateness_ms(simulation.load.lateness_s)}
    print(json.dumps({"output": args.output, **dataclasses.asdict(summary), **loaded}))
    return 0
