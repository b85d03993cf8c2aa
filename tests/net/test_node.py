"""The Zenoh node hosting several FLS cores on one session: routing by key, real-time flights, timers, drops."""

from __future__ import annotations

import threading
import time
from dataclasses import replace

import numpy as np
from net_helpers import endpoint, free_port

from agent import keys
from agent.body import IndependentDraws
from agent.camera_emulation import EmulatedCamera
from agent.events import (
    Measure,
    Measured,
    MessageReceived,
    Move,
    MoveFinished,
    Publish,
    Started,
    StartTimer,
    TimerFired,
)
from agent.node import FlsNode
from agent.protocol import HUB_ID, Assignment, Control, Flight, Pose, Role, World, decode, encode
from agent.zenoh_config import ZenohFlags, open_session
from sensing.error_models import ExactSensor

SHOW = "nodetest"
TARGETS = ((0.0, 0.0, 1.0), (0.05, 0.0, 1.0), (0.0, 0.05, 1.0))


def _assignment(fid: int) -> Assignment:
    return Assignment(src=HUB_ID, seq=0, fid=fid, sid=0, target=TARGETS[fid], dark=False, parent=-1 if fid == 0 else 0,
                      children=(1, 2) if fid == 0 else (), anchor=-1, anchor_target=None, anchored=(), camera="top",
                      members=(0, 1, 2), member_targets=TARGETS, member_parents=(-1, 0, 0),
                      dispatcher=(0.0, 0.0, 0.0), dispatch_index=fid)


class ToyCore:
    """A stand-in with the core's interface: fly to the target, then measure the parent and publish poses."""

    def __init__(self, assignment: Assignment, technique: str) -> None:
        self.a = assignment
        self.seq = 0
        self.config = None
        self.heard: list[int] = []

    def handle(self, event):
        if isinstance(event, Started):
            return [Move(np.array(self.a.target) - np.array(self.a.dispatcher))]
        if isinstance(event, MoveFinished | TimerFired):
            return [Measure(self.a.parent)] if self.a.parent >= 0 else [self._pose(None), StartTimer("tick", 0.2)]
        if isinstance(event, Measured):
            rel = None if event.vector is None else tuple(float(x) for x in event.vector)
            return [self._pose(rel), StartTimer("tick", 0.2)]
        if isinstance(event, MessageReceived):
            self.heard.append(event.message.src)
        return []

    def _pose(self, rel):
        self.seq += 1
        return Publish(Pose(src=self.a.fid, seq=self.seq, sid=0, parent=self.a.parent, rel=rel, epoch=0))


def test_node_flies_in_real_time_routes_by_swarm_and_stops_on_the_hubs_command():
    port = free_port()
    hub = open_session(ZenohFlags(mode="router", listen=(endpoint(port),)))
    seen: list[tuple[str, bytes, float]] = []
    hub.declare_subscriber(keys.everything(SHOW), lambda s: seen.append((str(s.key_expr), s.payload.to_bytes(),
                                                                         time.monotonic())))
    session = open_session(ZenohFlags(mode="client", connect=(endpoint(port),)))
    cores: dict[int, ToyCore] = {}

    def factory(a, technique, _trees):
        cores[a.fid] = ToyCore(a, technique)
        return cores[a.fid]

    node = FlsNode(session, SHOW, [_assignment(f) for f in range(3)], factory,
                   EmulatedCamera(ExactSensor(), seed=0), draws=IndependentDraws(7, 3))
    node.start()
    runner = threading.Thread(target=node.run, kwargs={"duration_s": 20.0})
    runner.start()
    try:
        time.sleep(0.3)
        deploy_at = time.monotonic()
        hub.put(keys.control(SHOW, "deploy"), encode(Control(src=HUB_ID, seq=1, cmd="deploy", technique="isr",
                                                             rate_hz=10.0)))
        for key in (keys.swarm_pose(SHOW, 0, 1), keys.notify(SHOW, 0), keys.control(SHOW, "stop"), f"swarical/{SHOW}/x",
                    keys.world(SHOW, 2), keys.swarm_pose(SHOW, 5, 9)):
            # malformed on the keys the node listens to (its swarm, its primary's notifies, control): counted and
            # dropped; on keys it has no reason to hear (its own FLS's truth, another swarm): never received
            hub.put(key, b"\x93garbage")
        hub.put(keys.swarm_pose(SHOW, 0, 2), encode(Pose(src=1, seq=1, sid=0, parent=0, rel=None, epoch=0)))
        # the hub's word on FLS 2's role (issue 11), garbage on FLS 1's, and a role for FLS 1 whose tree is a cycle
        hub.put(keys.role(SHOW, 2), encode(Role.of(_assignment(2), (1,))))
        hub.put(keys.role(SHOW, 1), b"\x93garbage")
        hub.put(keys.role(SHOW, 1), encode(replace(Role.of(_assignment(1), ()), member_parents=(1, 0, 0))))
        time.sleep(2.5)
        held = {m.fid: m for m in (decode(r.ok.payload.to_bytes()) for r in hub.get(keys.held(SHOW, "*"), timeout=2.0)
                                   if r.ok is not None)}
        hub.put(keys.control(SHOW, "stop"), encode(Control(src=HUB_ID, seq=2, cmd="stop", technique="isr",
                                                           rate_hz=10.0)))
        runner.join(timeout=5)
        assert not runner.is_alive(), "the stop command did not end the node"
    finally:
        node.stop()
        runner.join(timeout=5)
        node.close()
        session.close()
        hub.close()
    assert node.counts.dropped["undecodable"] == 4 and node.counts.dropped["invalid role"] == 1
    # its core got the Role, or (the Role came on another key than the deploy, so through another Zenoh thread, and
    # may be handled first) was made with it
    assert HUB_ID in cores[2].heard or isinstance(cores[2].a, Role)
    assert held == {0: Role.of(_assignment(0), ()), 1: Role.of(_assignment(1), ()), 2: Role.of(_assignment(2), (1,))}
    assert node.counts.dropped["key mismatch"] == 1  # a pose from FLS 1 on FLS 2's key
    sent_by_node = [(k, decode(p), t) for k, p, t in seen if _from_node(k, p)]
    truths = [(m, t) for k, m, t in sent_by_node if k == keys.world(SHOW, 1)]
    worlds = [(m, t) for m, t in truths if isinstance(m, World)]
    flights = [(m, t) for m, t in truths if isinstance(m, Flight)]
    # FLS 1: launched 1/rate_hz = 0.1 s after deploy: a World where it rests before the show and one Flight as it
    # leaves (start, destination, wall-clock start); no World as it leaves nor as it lands (readers take the end from
    # the flight's profile), though its body landed (~1 m takes 2*sqrt(1/2) = 1.41 s)
    assert [w.moving for w, _ in worlds] == [False] and len(flights) == 1
    (resting, t_joined), = worlds
    flight, t_flight = flights[0]
    assert t_joined <= t_flight and t_flight - deploy_at > 0.05
    body = node.kernel.bodies[1]
    assert body.moves == 1 and not body.moving and tuple(body.position) == flight.destination
    assert flight.start == resting.position
    assert abs(flight.started_unix_ns * 1e-9 - time.time() + (time.monotonic() - t_flight)) < 0.5
    final = np.array(flight.destination)
    assert np.linalg.norm(final - TARGETS[1]) <= 0.0873 * np.linalg.norm(TARGETS[1]) + 1e-9
    assert np.linalg.norm(final - TARGETS[1]) > 0  # dead reckoning erred
    # FLS 1 and 2 measured their parent and published poses; FLS 0 heard both, and 1 and 2 heard each other
    poses = [m for k, m, _ in sent_by_node if isinstance(m, Pose)]
    assert {p.src for p in poses if p.rel is not None} == {1, 2}
    rel = next(p.rel for p in poses if p.src == 1 and p.rel is not None)
    assert np.linalg.norm(np.array(rel) - (np.array(TARGETS[0]) - np.array(TARGETS[1]))) < 0.2
    assert set(cores[0].heard) >= {1, 2} and 2 in cores[1].heard and 1 in cores[2].heard
    assert node.counts.sent["pose"] == len(poses)
    assert node.counts.sent["world"] == len([m for _, m, _ in sent_by_node if isinstance(m, World)])


def _from_node(key: str, payload: bytes) -> bool:
    """What the node published (not the test's own garbage and forgery, which the hub session also hears)."""
    try:
        message = decode(payload)
    except Exception:
        return False
    return message.src in (0, 1, 2) and key == keys.key_for(SHOW, message)
