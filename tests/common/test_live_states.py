"""The hub's live view tells settled (converged), astray and failed FLSs apart from what crosses the bus; the failure
detector says who failed (a leave during the show, not before the deploy nor after the stop)."""

from __future__ import annotations

import numpy as np

from agent import keys
from agent.body import flight_time
from agent.protocol import Fault, Flight, Pose, Status, World, encode
from orchestrator.failures import FailureDetector, announce
from orchestrator.live import LiveView
from orchestrator.tap import ALIVE_DELETE, ALIVE_PUT, TapSample

SHOW = "s"


def _feed(view: LiveView, key: str, payload: bytes) -> None:
    view.on_sample(TapSample(key, payload, 0, 0))


def _status(view: LiveView, fid: int, state: str, correction_m: float) -> None:
    _feed(view, keys.status(SHOW, fid), encode(Status(src=fid, seq=1, state=state, correction_m=correction_m,
                                                      moves=1, distance_m=0.1)))


def _launch(view: LiveView, fid: int) -> None:
    _feed(view, keys.alive(SHOW, fid), ALIVE_PUT)
    _feed(view, keys.world(SHOW, fid), encode(World(src=fid, seq=1, position=(0.0, 0.0, fid * 0.1), moving=True)))


def _fault(view: LiveView, fid: int, failed: bool) -> None:
    _feed(view, keys.fault(SHOW, fid), encode(Fault(src=-1, seq=fid, fid=fid, failed=failed,
                                                    reason="left" if failed else "rejoined")))


def test_states_settled_astray_and_failed():
    view = LiveView(SHOW, np.zeros((5, 3)), np.zeros(5, dtype=bool))
    for fid in range(5):
        _launch(view, fid)
    _status(view, 0, "localizing", 0.0001)  # below the 0.5 mm threshold: converged
    _status(view, 1, "localizing", 0.004)
    _status(view, 2, "localizing", 0.0001)
    _feed(view, keys.swarm_pose(SHOW, 0, 2), encode(Pose(src=2, seq=2, sid=0, parent=0, rel=None, epoch=0,
                                                         astray=True)))
    _status(view, 3, "deploying", 0.0)
    _fault(view, 3, True)  # the hub's failure detector: left in the middle of the show
    assert view.display_states() == ["settled", "localizing", "astray", "failed", ""]
    snap = view.snapshot(5)
    assert snap.states == {"settled": 1, "localizing": 1, "astray": 1, "failed": 1}
    assert snap.failed == 1 and "failed 1, states:" in snap.line()
    _fault(view, 3, False)  # came back
    assert view.display_states()[3] == "deploying"
    _feed(view, keys.alive(SHOW, "x"), ALIVE_DELETE)
    assert view.malformed == 1
    forged = encode(Fault(src=4, seq=1, fid=1, failed=True, reason="left"))  # only the hub says who failed
    _feed(view, keys.fault(SHOW, 1), forged)
    assert view.malformed == 2 and view.display_states()[1] == "localizing"


def test_a_failed_fls_lights_nothing_in_the_live_hd():
    targets = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.2, 0.0, 0.0], [1.0, 0.0, 0.0]])
    view = LiveView(SHOW, targets, np.zeros(4, dtype=bool))
    for fid, p in enumerate(targets):
        _feed(view, keys.world(SHOW, fid), encode(World(src=fid, seq=1, position=tuple(p), moving=False)))
    assert view.snapshot(4).hd_m < 1e-9
    _fault(view, 3, True)
    assert view.snapshot(4).hd_m > 0.5  # the far target is a hole now


def test_detector_counts_leaves_between_deploy_and_stop_only():
    detector = FailureDetector(keys.alive(SHOW, ""))
    published: list[tuple[int, bool]] = []
    said: list[str] = []

    def leave(fid: int, payload: bytes = ALIVE_DELETE) -> None:
        detector.on_sample(TapSample(keys.alive(SHOW, fid), payload, 0, 0))

    for fid in range(4):
        leave(fid, ALIVE_PUT)
    leave(0)  # before the deploy: missing, not failed
    detector.arm()
    leave(1)
    leave(2)
    leave(2)  # told twice, failed once
    announce(detector, lambda fid, failed: published.append((fid, failed)), said.append)
    assert published == [(1, True), (2, True)] and said == ["failed: 2 FLS(s) left during the show: 1-2"]
    leave(1, ALIVE_PUT)  # its link came back
    detector.disarm()
    leave(3)  # after the stop: the normal end
    announce(detector, lambda fid, failed: published.append((fid, failed)), said.append)
    assert published[2:] == [(1, False)] and said[1:] == ["back: 1 failed FLS(s) re-joined: 1"]
    assert detector.failed() == {2} and detector.ever_failed() == {1, 2}


def test_progress_line_says_when_every_fls_settled():
    view = LiveView(SHOW, np.zeros((2, 3)), np.zeros(2, dtype=bool))
    _status(view, 0, "localizing", 0.0001)
    _status(view, 1, "localizing", 0.0)
    line = view.snapshot(2).line()
    assert "states: settled 2 (every FLS settled)" in line, line
    _status(view, 1, "localizing", 0.01)
    assert "every FLS" not in view.snapshot(2).line()


def test_a_flight_is_seen_where_it_left_until_its_profile_lands_it(monkeypatch):
    """An agent sends one `Flight` per move and no `World` as it lands: the live view moves the FLS to its
    destination once agent.body's profile says the flight is over."""
    clock = [100.0]
    monkeypatch.setattr("orchestrator.live.time.monotonic", lambda: clock[0])
    view = LiveView(SHOW, np.zeros((1, 3)), np.zeros(1, dtype=bool))
    _feed(view, keys.world(SHOW, 0), encode(Flight(src=0, seq=1, start=(0.0, 0.0, 0.0), destination=(0.0, 0.0, 1.0),
                                                   started_unix_ns=0)))
    assert view.positions()[0].tolist() == [0.0, 0.0, 0.0]
    clock[0] += flight_time(1.0) - 0.01
    assert view.positions()[0].tolist() == [0.0, 0.0, 0.0]
    clock[0] += 0.02
    assert view.positions()[0].tolist() == [0.0, 0.0, 1.0]
    assert view.snapshot(joined=1).launched == 1
