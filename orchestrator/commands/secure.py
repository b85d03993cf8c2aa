"""hub secure init: a show's certificate authority, keys, certificates, access control list and Zenoh configurations."""

from __future__ import annotations

import argparse

HELP = "make a secure show's credentials: `hub secure init DIR --plan PLAN --host NAME=IDS ...` (docs/SECURITY.md)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="secure_command", required=True, metavar="ACTION")
    init = sub.add_parser("init", help="write DIR/ca.pem, a key and certificate per role and DIR/<role>.json5",
                          description="A certificate authority and, for the hub (router), the recorder, a read-only "
                                      "viewer and each agent host, a key (mode 0600), a certificate and a Zenoh "
                                      "configuration: mutual TLS only, and the hub's access control list from the "
                                      "plan and the hosts' FLS ids.")
    init.add_argument("directory", metavar="DIR", help="new (or empty) directory to write into")
    init.add_argument("--plan", required=True, help="the show's plan file, or a planner input such as builtin:chess")
    init.add_argument("--host", action="append", required=True, metavar="NAME=IDS",
                      help="an agent host and the FLS ids it runs, e.g. a=0-146 (repeatable)")
    init.add_argument("--show", default="*",
                      help="the show name the credentials are for (default *: any show with this plan)")
    init.add_argument("--listen", default="tls/127.0.0.1:7447", metavar="tls/HOST:PORT",
                      help="where the hub's router listens (default tls/127.0.0.1:7447)")
    init.add_argument("--connect", metavar="tls/HOST:PORT",
                      help="where the other roles reach the hub (default: the --listen endpoint)")


def run(args: argparse.Namespace) -> int:
    import sys
    from pathlib import Path

    from orchestrator.plan_source import load_plan_source
    from orchestrator.security.init import check_hosts, init, parse_host
    from swarical.errors import UserError

    if args.show != "*":
        from agent.keys import show_prefix

        try:
            show_prefix(args.show)
        except ValueError as exc:
            raise UserError(f"--show: {exc}") from None
    source = load_plan_source(args.plan)
    hosts = check_hosts([parse_host(text, source.plan.fls_count) for text in args.host])
    layout = init(Path(args.directory), source.plan, hosts, show=args.show, listen=args.listen,
                  connect=args.connect)
    hosted = sum(len(f) for f in hosts.values())
    print(f"hub: wrote {layout.directory}: CA, keys (mode 0600) and configs for "
          f"{', '.join(sorted(layout.configs))}; {hosted} of {source.plan.fls_count} FLSs hosted "
          f"(plan digest {source.digest})", file=sys.stderr)
    for role, path in sorted(layout.configs.items()):
        print(f"{role}\t{path}")
    return 0
