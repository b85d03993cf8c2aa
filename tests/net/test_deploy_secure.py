"""deploy/compose.secure.yaml: the same show as compose.yaml, each service with the configuration `hub secure init`
makes for its role and only its own key mounted (the init line in the file's header is run for real)."""

from __future__ import annotations

import re
import shlex
import subprocess
import tomllib

import zenoh
from net_helpers import HUB, REPO
from secure_helpers import load_config
from test_deploy import DEPLOY, load_compose_subset

from agent.cli import build_parser as agent_parser
from agent.id_ranges import parse_ids
from orchestrator.cli import build_parser as hub_parser

CONNECTIVITY = ("--connect", "--config", "--mode")


def _without_connectivity(command: list[str]) -> list[str]:
    out, skip = [], False
    for word in command:
        if skip:
            skip = False
        elif word in CONNECTIVITY:
            skip = True
        else:
            out.append(word)
    return out


def test_secure_compose_runs_the_plain_show_with_each_roles_generated_config_and_only_its_key(tmp_path):
    text = (DEPLOY / "compose.secure.yaml").read_text()
    creds = tmp_path / "secure"
    init = shlex.split(re.search(r"^#\s+init: (hub secure init .+)$", text, re.MULTILINE).group(1)
                       .replace("$SWARICAL_SECURE", str(creds)))
    subprocess.run([*HUB, *init[1:]], cwd=REPO, check=True, capture_output=True, timeout=180)
    hosts = dict(h.split("=") for h in init[init.index("--host") + 1::2] if "=" in h)
    text = re.sub(r"\$\{SWARICAL_SECURE(:\?[^}]*)?\}", str(creds), text)
    secure = load_compose_subset(text)["services"]
    plain = load_compose_subset((DEPLOY / "compose.yaml").read_text())["services"]
    assert set(secure) == set(plain)
    scripts = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["scripts"]
    covered: list[int] = []
    for name, service in secure.items():
        command = service["command"]
        config = command[command.index("--config") + 1]
        zenoh.Config.from_file(config)
        conf = load_config(creds / config.rsplit("/", 1)[1])
        assert conf["transport"]["link"]["protocols"] == ["tls"]
        needed = {config, *(v for k, v in conf["transport"]["link"]["tls"].items() if k != "enable_mtls")}
        mounted = {v.split(":")[0] for v in service["volumes"] if v.startswith(str(creds))}
        assert mounted == needed, name  # its own key, certificate and config and the CA's certificate; nothing else
        assert all(v.endswith(":ro") and v.split(":")[0] == v.split(":")[1] for v in service["volumes"]
                   if v.startswith(str(creds)))
        if name == "router":
            assert config.endswith("/hub.json5") and conf["access_control"]["default_permission"] == "deny"
            continue
        assert _without_connectivity(command) == _without_connectivity(plain[name]["command"]), name
        assert command[0] in scripts
        args = (hub_parser() if command[0] == "hub" else agent_parser()).parse_args(command[1:])
        assert args.mode == "client" and conf["connect"]["endpoints"] == ["tls/router:7447"], name
        if command[0] == "agent":
            role = config.rsplit("/", 1)[1].removesuffix(".json5")
            assert parse_ids(args.ids) == parse_ids(hosts[role]), name  # the FLSs its certificate may speak for
            covered += parse_ids(args.ids)
        else:
            assert config.endswith({"serve": "/hub-client.json5", "record": "/recorder.json5"}[args.command])
    assert sorted(covered) == list(range(225))
