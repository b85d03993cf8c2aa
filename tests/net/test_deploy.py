"""deploy/: the compose file is valid and starts real commands of ours; the router configs load; the scripts parse."""

from __future__ import annotations

import json
import re
import shlex
import subprocess
import tomllib

import zenoh
from net_helpers import REPO

from agent.cli import build_parser as agent_parser
from agent.id_ranges import parse_ids
from orchestrator.cli import build_parser as hub_parser
from orchestrator.plan_source import load_plan_source

DEPLOY = REPO / "deploy"


def load_compose_subset(text: str) -> dict:
    """Parse the YAML subset compose.yaml keeps to (no PyYAML in the venv): block mappings and `- item` lists by
    indentation, full-line comments, scalars (plain or double-quoted) and JSON flow lists. Anything else is an error,
    so the file cannot drift into YAML this checker would misread."""
    lines = [(len(raw) - len(raw.lstrip(" ")), raw.strip()) for raw in text.splitlines()
             if raw.strip() and not raw.lstrip().startswith("#")]

    def scalar(value: str):
        if value.startswith("["):
            return json.loads(value)
        if value.startswith('"'):
            return json.loads(value)
        assert not value.startswith(("{", "'", "&", "*", "|", ">")), f"outside the subset: {value!r}"
        return value

    def block(i: int, indent: int):
        if lines[i][1].startswith("- "):
            items = []
            while i < len(lines) and lines[i][0] == indent and lines[i][1].startswith("- "):
                items.append(scalar(lines[i][1][2:]))
                i += 1
            return items, i
        mapping = {}
        while i < len(lines) and lines[i][0] == indent:
            key, sep, rest = lines[i][1].partition(":")
            assert sep and re.fullmatch(r"[A-Za-z0-9_.-]+", key), f"not a mapping entry: {lines[i][1]!r}"
            assert key not in mapping, f"duplicate key {key!r}"
            rest = rest.strip()
            if rest:
                mapping[key], i = scalar(rest), i + 1
            else:
                assert i + 1 < len(lines) and lines[i + 1][0] > indent, f"{key!r} has no value"
                mapping[key], i = block(i + 1, lines[i + 1][0])
        assert i == len(lines) or lines[i][0] < indent, f"bad indentation at {lines[i][1]!r}"
        return mapping, i

    value, end = block(0, 0)
    assert end == len(lines)
    return value


def test_compose_file_is_valid_and_starts_only_real_commands_of_ours():
    compose = load_compose_subset((DEPLOY / "compose.yaml").read_text())
    assert set(compose) == {"services", "volumes"}, "compose 1.29 rejects a top-level name: (use -p)"
    services = compose["services"]
    scripts = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["scripts"]
    agent_ids: list[int] = []
    expect = None
    for name, service in services.items():
        assert set(service) <= {"image", "build", "command", "volumes", "ports", "depends_on"}, name
        assert service["image"] == "swarical", f"{name}: every role runs the project's own image"
        for dependency in service.get("depends_on", []):
            assert dependency in services, f"{name} depends on unknown service {dependency}"
        for volume in service.get("volumes", []):
            source = volume.split(":")[0]
            assert source in compose["volumes"] or (DEPLOY / source).is_file(), f"{name} mounts unknown {source}"
        command = service["command"]
        assert command[0] in scripts, f"{name} runs {command[0]!r}, not one of our console scripts"
        parser = hub_parser() if scripts[command[0]].startswith("orchestrator.") else agent_parser()
        args = parser.parse_args(command[1:])  # exits (fails the test) on anything our CLI would reject
        if getattr(args, "command", None) == "router":
            mount = next(v for v in service["volumes"] if v.endswith(f":{args.zenoh_config}:ro"))
            zenoh.Config.from_file(str(DEPLOY / mount.split(":")[0]))  # a valid Zenoh configuration
            continue
        assert args.connect == ["tcp/router:7447"], f"{name} must reach the router service"
        if command[0] == "agent":
            agent_ids += parse_ids(args.ids)
        else:
            assert args.wait > 0, f"{name} must wait for the router (compose starts them together)"
            if args.command == "serve":
                expect = args.expect
                assert load_plan_source(args.plan).plan.fls_count == expect, "the hub must expect the whole plan"
    assert sorted(agent_ids) == list(range(expect)), "the agent hosts must run exactly the FLSs the hub expects"
    built = [service["build"] for service in services.values() if "build" in service]
    assert len(built) == 1 and built[0]["dockerfile"] == "deploy/Dockerfile" and "BASE" in built[0]["args"]
    published = [p for service in services.values() for p in service.get("ports", [])]
    assert published == ["${SWARICAL_PUBLISH:-127.0.0.1}:7447:7447"], "only the router, on loopback by default"


def test_dockerignore_keeps_the_build_context_to_the_package_sources():
    lines = [line for line in (REPO / ".dockerignore").read_text().splitlines() if line and not line.startswith("#")]
    assert lines[0] == "*", "ignore everything, then allow what the Dockerfile copies"
    allowed = {line[1:] for line in lines if line.startswith("!")}
    copied = set(re.findall(r"^COPY (.+) \./", (DEPLOY / "Dockerfile").read_text(), re.MULTILINE))
    assert {word for entry in copied for word in entry.split()} == allowed


def test_dockerfile_copies_every_package_the_distribution_installs():
    include = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]["find"]["include"]
    copied = set(re.findall(r"^COPY (\S+) \./\1$", (DEPLOY / "Dockerfile").read_text(), re.MULTILINE))
    assert {pattern.rstrip("*") for pattern in include} <= copied


def test_router_configs_load_and_scripts_parse():
    host = (DEPLOY / "zenoh" / "host-router.json5").read_text().replace("HUB_HOST", "10.0.0.1")
    conf = zenoh.Config.from_json5(host)
    assert json.loads(conf.get_json("connect/endpoints")) == ["tcp/10.0.0.1:7447"]
    assert json.loads(conf.get_json("scouting/multicast/enabled")) is False
    samples = {"PLAN": "builtin:chess", "SHOW": "demo", "EXPECT": "400", "DURATION": "60", "HUB_HOST": "10.0.0.1",
               "FIRST": "0-199", "IDS": "200-399"}
    commands = 0
    for script in sorted(DEPLOY.glob("*.sh")):
        shell = "bash" if script.read_text().startswith("#!/usr/bin/env bash") else "sh"
        subprocess.run([shell, "-n", str(script)], check=True)
        text = script.read_text().replace("\\\n", " ")
        for line in re.findall(r"^\s*(?:exec )?((?:hub|agent) [^&\n]*)", text, re.MULTILINE):
            words = shlex.split(re.sub(r"\$(\w+)", lambda m: samples[m.group(1)], line))
            parser = hub_parser() if words[0] == "hub" else agent_parser()
            parser.parse_args(words[1:])
            commands += 1
    assert commands == 3  # hub-host.sh: hub serve; agent-host.sh: the router agent and the client agents
