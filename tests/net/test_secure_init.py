"""`hub secure init`: what it writes (modes, certificates, configs, access list), what it refuses, and an agent host
that asks for another host's FLS."""

from __future__ import annotations

import signal
import stat
import subprocess

import pytest
import zenoh
from cryptography import x509
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.x509.oid import NameOID
from net_helpers import AGENT, HUB, REPO, finish, reaped, spawn
from secure_helpers import load_config, secure_init, tls_endpoint

from orchestrator.security.acl import host_publish_keys
from planner.plan_file import load_plan

ROLES = ("hub", "hub-client", "recorder", "viewer", "a", "b")


def _cn(path) -> str:
    cert = x509.load_pem_x509_certificate(path.read_bytes())
    return cert.subject.get_attributes_for_oid(NameOID.COMMON_NAME)[0].value


def _signed_by(path, ca_path) -> bool:
    cert, ca = (x509.load_pem_x509_certificate(p.read_bytes()) for p in (path, ca_path))
    try:
        ca.public_key().verify(cert.signature, cert.tbs_certificate_bytes, ec.ECDSA(cert.signature_hash_algorithm))
    except Exception:
        return False
    return cert.issuer == ca.subject


def _policy_keys(acl: dict, subject: str, message: str, flow: str) -> set[str]:
    rules = {r["id"]: r for r in acl["rules"]}
    names = next(p["rules"] for p in acl["policies"] if p["subjects"] == [subject])
    return {k for n in names for k in rules[n]["key_exprs"]
            if message in rules[n]["messages"] and flow in rules[n]["flows"]}


def test_init_writes_a_ca_keys_0600_and_configs_for_every_role(tmp_path, grid25, port):
    creds = secure_init(tmp_path / "creds", grid25, port, "a=0-12", "b=13-24")
    for stem in ("ca", "hub", "recorder", "viewer", "a", "b"):
        assert stat.S_IMODE((creds / f"{stem}.key").stat().st_mode) == 0o600, stem
        assert stat.S_IMODE((creds / f"{stem}.pem").stat().st_mode) == 0o644, stem
    for stem, cn in (("hub", "hub"), ("recorder", "recorder"), ("viewer", "viewer"), ("a", "host-a"), ("b", "host-b")):
        assert _cn(creds / f"{stem}.pem") == cn
        assert _signed_by(creds / f"{stem}.pem", creds / "ca.pem")
    for role in ROLES:
        conf = load_config(creds / f"{role}.json5")
        zenoh.Config.from_file(str(creds / f"{role}.json5"))  # Zenoh itself accepts the file
        assert conf["scouting"]["multicast"]["enabled"] is False
        assert conf["transport"]["link"]["protocols"] == ["tls"]
        tls = conf["transport"]["link"]["tls"]
        assert tls["enable_mtls"] is True
        paths = [v for k, v in tls.items() if k != "enable_mtls"]
        assert len(paths) == 3 and all(p.startswith("/") and (creds / p.rsplit("/", 1)[1]).is_file() for p in paths)
        endpoints = conf["listen" if role == "hub" else "connect"]["endpoints"]
        assert endpoints == [tls_endpoint(port)], role
    assert "access_control" not in load_config(creds / "a.json5")


def test_the_access_list_denies_by_default_and_lets_each_host_speak_only_for_its_own_flss(tmp_path, grid121, port):
    plan = load_plan(grid121)
    creds = secure_init(tmp_path / "creds", grid121, port, "a=0-59", "b=60-120")
    acl = load_config(creds / "hub.json5")["access_control"]
    assert acl["enabled"] is True and acl["default_permission"] == "deny"
    a_puts = _policy_keys(acl, "host-a", "put", "ingress")
    assert a_puts == set(host_publish_keys(plan, "swarical/*", range(60)))
    assert "swarical/*/world/3" in a_puts and "swarical/*/world/60" not in a_puts
    assert not any("/control/" in k or "/plan/" in k for k in a_puts)
    for fid in range(plan.fls_count):
        follow = f"swarical/*/swarm/{int(plan.swarm[fid])}/follow"
        if int(plan.parent[fid]) == -1 and fid < 60:
            assert follow in a_puts  # a primary hosted by A moves its swarm
        if int(plan.anchor[fid]) >= 0 and int(plan.anchor[fid]) < 60:
            assert f"swarical/*/fls/{fid}/notify" in a_puts  # A's anchor notifies the primary it anchors
    a_swarms = {int(plan.swarm[f]) for f in range(60)}
    assert _policy_keys(acl, "host-a", "query", "ingress") == {"swarical/*/plan/meta",
                                                               *(f"swarical/*/plan/swarm/{s}" for s in a_swarms),
                                                               *(f"swarical/*/plan/fls/{f}" for f in range(60))}
    assert _policy_keys(acl, "recorder", "put", "ingress") == set()  # readers publish nothing
    assert _policy_keys(acl, "recorder", "put", "egress") == {"swarical/*/**"}
    assert _policy_keys(acl, "hub", "put", "ingress") == {"swarical/*/**"}


@pytest.mark.parametrize(("args", "message"), [
    (["--host", "a=0-12", "--host", "b=12-24"], "--host b: FLS 12 is already hosted by 'a'"),
    (["--host", "a=0-25"], "--host 'a=0-25': FLS 25 is not in the plan (ids 0-24)"),
    (["--host", "hub=0-3"], "--host 'hub=0-3': name 'hub' must be"),
    (["--host", "a"], "--host 'a': expected NAME=IDS"),
    (["--host", "a=0-3", "--listen", "tcp/127.0.0.1:7447"], "--listen 'tcp/127.0.0.1:7447': expected tls/HOST:PORT"),
    (["--host", "a=0-3", "--listen", "tls/0.0.0.0:7447"], "clients cannot dial a wildcard"),
])
def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, grid25, args, message):
    out = subprocess.run([*HUB, "secure", "init", str(tmp_path / "creds"), "--plan", str(grid25), *args], cwd=REPO,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2, out.stderr
    assert message in out.stderr and len(out.stderr.strip().splitlines()) == 1, out.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # no directory, no temporary left behind


def test_an_existing_directory_with_files_is_never_overwritten(tmp_path, grid25):
    creds = tmp_path / "creds"
    creds.mkdir()
    (creds / "ca.key").write_text("precious")
    out = subprocess.run([*HUB, "secure", "init", str(creds), "--plan", str(grid25), "--host", "a=0-24"], cwd=REPO,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and "exists and is not an empty directory" in out.stderr
    assert [p.name for p in creds.iterdir()] == ["ca.key"] and (creds / "ca.key").read_text() == "precious"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["creds"]


def test_a_host_asking_for_another_hosts_fls_gets_no_assignment(tmp_path, grid25, port):
    creds = secure_init(tmp_path / "creds", grid25, port, "a=0-12", "b=13-24")
    with reaped() as procs:
        hub = spawn([*HUB, "serve", str(grid25), "--show", "s", "--config", str(creds / "hub.json5"),
                     "--join-timeout", "60"], tmp_path / "hub.log")
        procs.append(hub)
        agent = spawn([*AGENT, "--id", "20", "--show", "s", "--config", str(creds / "a.json5"), "--wait", "3"],
                      tmp_path / "a.log")
        procs.append(agent)
        assert finish(agent, 30) == 2
        hub.send_signal(signal.SIGTERM)
        assert finish(hub, 20) == 0
    text = (tmp_path / "a.log").read_text()
    assert "agent: error: no assignment for FLS(s) 20 within 3 s" in text and "Traceback" not in text
