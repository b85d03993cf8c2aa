"""`hub demo`: the whole show on one machine on a built-in shape: plan, serve, agents, recording, metrics, plots."""

from __future__ import annotations

import argparse

HELP = "run a whole show on this machine (hub, agents and recorder on loopback) and measure it"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("-o", "--output", default="out/demo", help="directory for the plan, recording, metrics and "
                        "plots (default out/demo)")
    parser.add_argument("--shape", default="builtin:chess", help="what to plan: builtin:NAME or a shape file "
                        "(default builtin:chess)")
    parser.add_argument("--group", "-G", type=int, default=50, help="target swarm size (default 50)")
    parser.add_argument("--technique", choices=("hc", "isr", "rsf"), default="isr", help="default isr")
    parser.add_argument("--duration", type=float, default=30.0, help="seconds of show after deploy (default 30)")
    parser.add_argument("--agents", type=int, default=2, help="agent processes sharing the FLSs (default 2)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the plan and of the agents' draws (default 0)")


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from orchestrator.demo import DemoOptions, run_demo
    from swarical.errors import UserError

    if args.agents < 1:
        raise UserError(f"--agents {args.agents}: expected at least 1")
    if not args.duration > 0:
        raise UserError(f"--duration {args.duration}: expected a positive number of seconds")
    run_demo(DemoOptions(output=Path(args.output), shape=args.shape, group=args.group, technique=args.technique,
                         duration_s=args.duration, agent_processes=args.agents, seed=args.seed))
    return 0
