"""A chess show over mutual TLS with the configs of `hub secure init` (hub recording, `hub record`, 2 agent hosts),
attacked from outside while it runs, against the same show over plain TCP.

Claims: the secure show converges as the plain one does (its best Hausdorff distance within 1.5x + 5 mm of the plain
show's, which on 2 shared cores is the steadier figure: late timers make both wander up again); a session with no
certificate, one with a certificate of another CA, or plain TCP cannot connect; with host A's credentials, puts on
`control/stop` and on `world/<fid>` of one of host B's FLSs (and the read-only viewer's put) never reach either
recording (and the show runs to its duration), while a put on `world/<fid>` of one of A's own does; A's session gets no
answer for B's FLS's assignment and gets its own; a well-formed 10 m FOLLOW and poses carrying 10 m vectors, sent with
hub-level credentials, reach both agent hosts and are dropped by the safety envelope there (counted by reason, in the
reports), no FLS is ever outside the envelope's box (the show's box grown by the bound), and a NOTIFY (no vector)
passes; every process exits 0.
"""

from __future__ import annotations

import subprocess
import time
from collections import Counter

import numpy as np
import pytest
import zenoh
from net_helpers import AGENT, HUB, REPO, endpoint, finish, free_port, read_report, reaped, spawn, wait_for_text
from secure_helpers import client, load_config, secure_init, write_config

from agent import keys
from agent.envelope import MOVE_REFUSED, OUTSIDE, TOO_LONG, TREE_TOO_LONG, envelope_for
from agent.id_ranges import parse_ids
from agent.node import subscription_keys
from agent.protocol import HUB_ID, Control, Flight, Follow, Notify, Pose, World, decode, encode
from agent.zenoh_config import ZenohFlags, open_session
from orchestrator.assignments import assignment_for
from orchestrator.metrics import compute_metrics
from planner.plan_file import load_plan
from swarical.errors import UserError
from swarical.mcap_log import read_messages

SHOW = "securechess"
HOSTS = {"a": "0-146", "b": "147-294"}
DURATION_S = 25.0
SHOW_ARGS = ("--duration", str(DURATION_S), "--join-timeout", "60", "--sensor", "reference", "--seed", "0")
BLOCK = zenoh.CongestionControl.BLOCK


@pytest.fixture(scope="module")
def chess(tmp_path_factory: pytest.TempPathFactory):
    path = tmp_path_factory.mktemp("plans") / "chess.npz"
    subprocess.run([*HUB, "plan", "builtin:chess", "-o", str(path)], cwd=REPO, check=True, capture_output=True,
                   timeout=180)
    return path


def _run_show(tmp_path, plan, connectivity: dict[str, list[str]], during=None) -> dict:
    """Hub (recording), `hub record` and one agent process per host; `during(hub_log)` runs once all have launched.
    Returns the agents' reports and `during`'s result; asserts every process exits 0."""
    with reaped() as procs:
        hub = spawn([*HUB, "serve", str(plan), "--show", SHOW, "--record", str(tmp_path / "serve.mcap"), *SHOW_ARGS,
                     *connectivity["hub"]], tmp_path / "hub.log")
        procs.append(hub)
        wait_for_text(tmp_path / "hub.log", "joined 0", 30)
        recorder = spawn([*HUB, "record", "-o", str(tmp_path / "record.mcap"), "--show", SHOW,
                          *connectivity["recorder"]], tmp_path / "recorder.log")
        procs.append(recorder)
        wait_for_text(tmp_path / "recorder.log", "hub: recording", 30)
        agents = [spawn([*AGENT, "--ids", ids, "--show", SHOW, "--report", str(tmp_path / f"{name}.json"),
                         *connectivity[name]], tmp_path / f"{name}.log") for name, ids in HOSTS.items()]
        procs += agents
        wait_for_text(tmp_path / "hub.log", "launched 295", 90)
        outcome = during(tmp_path / "hub.log") if during is not None else None
        assert [finish(p, 150) for p in (hub, *agents, recorder)] == [0] * 4
    return {"reports": {name: read_report(tmp_path / f"{name}.json") for name in HOSTS}, "during": outcome}


def _best_hd_mm(path) -> float:
    """The best shape a show reached (the lowest HD once deployed): on 2 shared cores a networked chess show's timers
    can run seconds late and its HD wander up again after it, in the plain show as much as in the secure one."""
    return min(h for h in compute_metrics(str(path))[0].as_json()["series"]["hd_mm"] if h is not None)


def _refused(config) -> bool:
    try:
        session = client(config)
    except UserError:
        return True
    session.close()
    return False


def test_secure_chess_show_converges_and_keeps_out_whoever_has_no_business(tmp_path, chess):
    plan = load_plan(chess)
    port = free_port()
    creds = secure_init(tmp_path / "creds", chess, port, *(f"{n}={ids}" for n, ids in HOSTS.items()))
    other = secure_init(tmp_path / "other-ca", chess, port, *(f"{n}={ids}" for n, ids in HOSTS.items()))
    # a client trusting our CA but presenting none, or presenting one signed by the other CA
    no_cert = load_config(creds / "a.json5")
    for field in ("connect_certificate", "connect_private_key"):
        del no_cert["transport"]["link"]["tls"][field]
    foreign = load_config(other / "a.json5")
    foreign["transport"]["link"]["tls"]["root_ca_certificate"] = str(creds / "ca.pem")
    outsiders = [write_config(tmp_path / "no-cert.json5", no_cert), write_config(tmp_path / "foreign.json5", foreign)]

    a_fid, b_fid = 5, 200
    sid = 1
    primary = int(plan.primaries[sid])
    member = next(int(f) for f in plan.members(sid) if int(f) != primary)
    notify = encode(Notify(src=int(plan.anchor[primary]), seq=10**6, dest=primary, scope="inter"))
    viewed = encode(World(src=a_fid, seq=10**9 + 1, position=(0.0, 0.0, 0.0), moving=False))
    forged_stop = encode(Control(src=HUB_ID, seq=777_777, cmd="stop", technique="isr", rate_hz=0.0))

    def world(fid: int) -> bytes:
        return encode(World(src=fid, seq=10**9, position=tuple(map(float, plan.positions[fid])), moving=False))

    def attack(hub_log) -> dict:
        time.sleep(5.0)  # the swarms are localizing
        out: dict = {"t_ns": time.time_ns()}
        out["refused"] = [_refused(c) for c in outsiders]
        try:
            open_session(ZenohFlags(mode="client", connect=(endpoint(port),))).close()
            out["refused"].append(False)
        except UserError:
            out["refused"].append(True)
        host_a = client(creds / "a.json5")
        try:
            host_a.put(keys.control(SHOW, "stop"), forged_stop, congestion_control=BLOCK)
            host_a.put(keys.world(SHOW, b_fid), world(b_fid), congestion_control=BLOCK)
            host_a.put(keys.world(SHOW, a_fid), world(a_fid), congestion_control=BLOCK)
            out["replies"] = {fid: [r.ok is not None for r in host_a.get(keys.plan_fls(SHOW, fid), timeout=2.0)]
                              for fid in (a_fid, b_fid)}
        finally:
            host_a.close()
        viewer = client(creds / "viewer.json5")  # read-only: its put is dropped, as any publisher's but the hosts'
        try:
            viewer.put(keys.world(SHOW, a_fid), viewed, congestion_control=BLOCK)
        finally:
            viewer.close()
        hub_level = client(creds / "hub-client.json5")
        try:
            hub_level.put(keys.swarm_follow(SHOW, sid), encode(Follow(src=primary, seq=10**6, sid=sid,
                                                                      vector=(0.0, 0.0, 10.0), stop=False,
                                                                      epoch=10**6)), congestion_control=BLOCK)
            hub_level.put(keys.swarm_pose(SHOW, sid, member),
                          encode(Pose(src=member, seq=10**6, sid=sid, parent=int(plan.parent[member]),
                                      rel=(10.0, 0.0, 0.0), epoch=10**6)), congestion_control=BLOCK)
            hub_level.put(keys.swarm_pose(SHOW, sid, member),
                          encode(Pose(src=member, seq=10**6 + 1, sid=sid, parent=int(plan.parent[member]),
                                      rel=None, epoch=10**6, motion=(0.0, 0.0, 10.0))), congestion_control=BLOCK)
            hub_level.put(keys.notify(SHOW, primary), notify, congestion_control=BLOCK)
        finally:
            hub_level.close()
        return out

    tls = {"hub": ["--config", str(creds / "hub.json5")], "recorder": ["--config", str(creds / "recorder.json5")],
           **{name: ["--config", str(creds / f"{name}.json5")] for name in HOSTS}}
    (tmp_path / "secure").mkdir()
    secure = _run_show(tmp_path / "secure", chess, tls, during=attack)
    attack_ns = secure["during"]["t_ns"]
    assert secure["during"]["refused"] == [True, True, True]  # no certificate, another CA's, plain TCP
    assert secure["during"]["replies"] == {a_fid: [True], b_fid: []}  # B's assignment: dropped by the router

    envelope = envelope_for(assignment_for(plan, fid) for fid in range(plan.fls_count))
    honest = [(r.key, decode(r.payload)) for r in read_messages(tmp_path / "secure" / "serve.mcap")
              if "/alive/" not in r.key and decode(r.payload).seq < 10**6]
    for name, report in secure["reports"].items():
        assert report["ended"] == "stopped by the hub"
        # the follow and the two poses, plus exactly the honest messages this host heard that its envelope judges
        # too long (on a loaded machine late timers make some FLSs announce wild moves); a follow that would leave
        # the box and a core's move that would are refused and counted too; nothing else is dropped
        fids = parse_ids(HOSTS[name])
        assignments = [assignment_for(plan, f) for f in fids]
        heard = [zenoh.KeyExpr(k) for k in subscription_keys(SHOW, assignments)]
        own = envelope_for(assignments)
        judged = Counter(own.judge(m) for key, m in honest if isinstance(m, Pose | Follow) and m.src not in fids
                         and any(sub.intersects(zenoh.KeyExpr(key)) for sub in heard))
        dropped = report["dropped_by_reason"]
        assert dropped.pop(TOO_LONG) == 2 + judged[TOO_LONG], (name, dropped, judged)
        assert dropped.pop(TREE_TOO_LONG) == 1 + judged[TREE_TOO_LONG], (name, dropped, judged)
        assert set(dropped) <= {MOVE_REFUSED, OUTSIDE}, (name, dropped)
        judged.pop(None, None)
        print(f"host {name}: honest messages its envelope dropped {dict(judged)}, other drops {dropped}")
    for log in ("serve.mcap", "record.mcap"):
        records = [r for r in read_messages(tmp_path / "secure" / log) if "/alive/" not in r.key]
        payloads = {r.payload for r in records}
        assert forged_stop not in payloads and world(b_fid) not in payloads and viewed not in payloads, log
        assert world(a_fid) in payloads and notify in payloads, log  # (and the envelope let the notify pass)
        # The show went on after the forged stop: the only stop recorded is the hub's own at the show's end, and the
        # swarms were still talking in between (a count, not a rate: a quiet machine's show may have settled by then).
        stops = [r.publish_ns for r in records if isinstance(m := decode(r.payload), Control) and m.cmd == "stop"]
        assert stops and min(stops) > attack_ns + 5e9, (log, stops, attack_ns)
        assert len([r for r in records if attack_ns + 5e9 < r.publish_ns < min(stops)]) > 100, log
        # Where every honest body was last headed (a World's position, a Flight's destination): a 10 m follow obeyed
        # would have flown swarm 1 far above the box. Over the whole show, not only after the attack: on a quiet
        # machine the show may have settled before it, and then no body moves again.
        last: dict[int, tuple[float, float, float]] = {}
        for m in (decode(r.payload) for r in records):
            if isinstance(m, World | Flight) and m.seq < 10**9:  # honest bodies only
                last[m.src] = m.destination if isinstance(m, Flight) else m.position
        assert set(plan.members(sid)) <= set(last), log
        outside = {f: p for f, p in last.items() if envelope.judge_destination(np.array(p), (0.0, 0.0, 0.0))}
        assert not outside, (log, list(outside.items())[:3])
        top = max(p[2] for p in last.values())

    plain_port = free_port()
    plain = {"hub": ["--listen", endpoint(plain_port)],
             **{role: ["--connect", endpoint(plain_port)] for role in ("recorder", *HOSTS)}}
    (tmp_path / "plain").mkdir()
    _run_show(tmp_path / "plain", chess, plain)
    best_secure, best_plain = (_best_hd_mm(tmp_path / show / "serve.mcap") for show in ("secure", "plain"))
    print(f"best HD in {DURATION_S:g} s: secure {best_secure:.1f} mm, plain {best_plain:.1f} mm; highest FLS after the "
          f"attack {top:.2f} m (box top {envelope.high[2]:.2f} m); timer lateness p50 (ms) "
          f"{[r['timer_lateness_ms']['p50'] for r in secure['reports'].values()]}")
    assert best_secure <= 1.5 * best_plain + 5.0
