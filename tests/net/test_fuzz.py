"""20,000 random and truncated payloads on every key of a running show, over plain TCP and over the mutual TLS of
`hub secure init` (sent with hub-level credentials, so the router's access list lets them through): every process
lives on and counts each one it subscribes to (the hub: all; an agent: those on its `agent.node.subscription_keys`)
as dropped.

The fuzzer sends in paced bursts: a burst faster than a loaded receiver drains fills the router's queue towards it, and
Zenoh takes a link down whose BLOCK queue stays full past `wait_before_close` (5 s by default), losing what it held
(seen once in CI over TLS: 5,778 of 7,274 counted). What is measured here is counting, not throughput."""

from __future__ import annotations

import re
import time
from collections import Counter

import msgpack
import numpy as np
import pytest
import zenoh
from net_helpers import AGENT, HUB, endpoint, finish, read_report, reaped, spawn, wait_for_text
from secure_helpers import client, secure_init

from agent import keys
from agent.envelope import MOVE_REFUSED
from agent.id_ranges import parse_ids
from agent.node import subscription_keys
from agent.protocol import HUB_ID, Control, Follow, Notify, Pose, Status, World, encode
from agent.zenoh_config import ZenohFlags, open_session
from orchestrator.assignments import assignment_for
from planner.plan_file import load_plan

SHOW = "fuzz"
HOSTS = {"a": "0-12", "b": "13-24"}
MESSAGES = 20_000
BURST, PAUSE_S = 500, 0.15  # about 3,000 messages/s at most, a third of them to each agent


def _valid_messages() -> dict[str, bytes]:
    """A valid message for every key of the show (the fuzzer truncates and corrupts them)."""
    def control(cmd: str) -> Control:
        return Control(src=HUB_ID, seq=1, cmd=cmd, technique="isr", rate_hz=0.0)

    status = Status(src=3, seq=1, state="localizing", correction_m=0.0, moves=1, distance_m=1.0)
    messages = [Pose(src=3, seq=1, sid=0, parent=0, rel=(0.01, 0.0, 0.0), epoch=0),
                Follow(src=0, seq=1, sid=0, vector=(0.0, 0.0, 0.01), stop=False, epoch=1),
                Notify(src=0, seq=1, dest=4, scope="inter"), status,
                World(src=3, seq=1, position=(0.0, 0.0, 0.0), moving=False), control("deploy"), control("stop")]
    out = {keys.key_for(SHOW, m): encode(m) for m in messages}
    for key in (keys.plan_meta(SHOW), keys.plan_fls(SHOW, 3), keys.plan_file(SHOW), f"{keys.show_prefix(SHOW)}/zz"):
        out[key] = encode(status)
    return out


def _garbage(valid: bytes, rng: np.random.Generator) -> bytes:
    """One of: random bytes, a truncated valid message, a well-formed map missing fields, a wrong schema version."""
    kind = rng.integers(4)
    if kind == 0:
        return rng.bytes(int(rng.integers(0, 200)))
    if kind == 1:
        return valid[: int(rng.integers(0, len(valid)))]
    body = msgpack.unpackb(valid)
    if kind == 2:
        body.pop(sorted(k for k in body if k not in ("v", "k"))[int(rng.integers(len(body) - 2))])
    else:
        body["v"] = 99
    return msgpack.packb(body)


def _connectivity(tmp_path, grid25, port: int, transport: str) -> tuple[dict[str, list[str]], object]:
    """Each process's connectivity flags, and a function opening the fuzzer's session."""
    if transport == "tcp":
        flags = {"hub": ["--listen", endpoint(port)], **{h: ["--connect", endpoint(port)] for h in HOSTS}}
        return flags, lambda: open_session(ZenohFlags(mode="client", connect=(endpoint(port),)))
    creds = secure_init(tmp_path / "creds", grid25, port, *(f"{h}={ids}" for h, ids in HOSTS.items()))
    flags = {role: ["--config", str(creds / f"{role}.json5")] for role in ("hub", *HOSTS)}
    return flags, lambda: client(creds / "hub-client.json5")


@pytest.mark.parametrize("transport", ["tcp", "tls"])
def test_garbage_on_every_key_is_counted_and_dropped_by_every_process(tmp_path, port, grid25, transport):
    rng = np.random.default_rng(2024)
    valid = _valid_messages()
    targets = list(valid.items())
    flags, fuzzer = _connectivity(tmp_path, grid25, port, transport)
    with reaped() as procs:
        hub = spawn([*HUB, "serve", str(grid25), "--show", SHOW, "--duration", "20", "--join-timeout", "30",
                     "--record", str(tmp_path / "fuzz.mcap"), *flags["hub"]], tmp_path / "hub.log")
        agents = [spawn([*AGENT, "--ids", ids, "--show", SHOW, "--report", str(tmp_path / f"{h}.json"), *flags[h]],
                        tmp_path / f"{h}.log") for h, ids in HOSTS.items()]
        procs += [hub, *agents]
        wait_for_text(tmp_path / "hub.log", "launched 25", 30)
        session = fuzzer()
        sent = 0
        per_key: Counter[str] = Counter()
        started = time.monotonic()
        try:
            for k in range(MESSAGES - 1):
                key, payload = targets[k % len(targets)]
                session.put(key, _garbage(payload, rng), congestion_control=zenoh.CongestionControl.BLOCK)
                sent += 1
                per_key[key] += 1
                if sent % BURST == 0:
                    time.sleep(PAUSE_S)
            # a valid message on a key that disagrees with it: a forged pose from FLS 3 on FLS 4's key
            session.put(keys.swarm_pose(SHOW, 0, 4), valid[keys.swarm_pose(SHOW, 0, 3)],
                        congestion_control=zenoh.CongestionControl.BLOCK)
            sent += 1
            per_key[keys.swarm_pose(SHOW, 0, 4)] += 1
        finally:
            session.close()
        print(f"{transport}: {sent} garbage messages sent in {time.monotonic() - started:.2f} s")
        time.sleep(1.0)
        assert all(p.poll() is None for p in procs), "a process died under fuzzing"
        assert [finish(p, 60) for p in (hub, *agents)] == [0, 0, 0]
    assert sent == MESSAGES
    plan = load_plan(grid25)
    for h, ids in HOSTS.items():
        report = read_report(tmp_path / f"{h}.json")
        assert report["ended"] == "stopped by the hub"
        heard = [zenoh.KeyExpr(k) for k in subscription_keys(SHOW, [assignment_for(plan, f) for f in parse_ids(ids)])]
        expected = sum(n for key, n in per_key.items() if any(sub.intersects(zenoh.KeyExpr(key)) for sub in heard))
        assert expected >= MESSAGES // 3  # its swarm's keys and the control keys at least
        garbage = {r: n for r, n in report["dropped_by_reason"].items() if r != MOVE_REFUSED}
        assert sum(garbage.values()) == expected, (h, report["dropped_by_reason"])
    hub_text = (tmp_path / "hub.log").read_text()
    assert int(re.findall(r"malformed (\d+)", hub_text)[-1]) == sent
    assert "Traceback" not in hub_text
