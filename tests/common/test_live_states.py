"""The hub's live view tells settled (converged), astray and failed FLSs apart from what crosses the bus."""

from __future__ import annotations

import numpy as np

from agent import keys
from agent.protocol import Control, Pose, Status, World, encode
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


def test_states_settled_astray_failed_and_left_after_the_stop():
    view = LiveView(SHOW, np.zeros((5, 3)), np.zeros(5, dtype=bool))
    for fid in range(5):
        _launch(view, fid)
    _status(view, 0, "localizing", 0.0001)  # below the 0.5 mm threshold: converged
    _status(view, 1, "localizing", 0.004)
    _status(view, 2, "localizing", 0.0001)
    _feed(view, keys.swarm_pose(SHOW, 0, 2), encode(Pose(src=2, seq=2, sid=0, parent=0, rel=None, epoch=0,
                                                         astray=True)))
    _status(view, 3, "deploying", 0.0)
    _feed(view, keys.alive(SHOW, 3), ALIVE_DELETE)  # left in the middle of the show
    assert view.display_states() == ["settled", "localizing", "astray", "failed", ""]
    assert view.snapshot(5).states == {"settled": 1, "localizing": 1, "astray": 1, "failed": 1}
    _feed(view, keys.control(SHOW, "stop"), encode(Control(src=-1, seq=3, cmd="stop", technique="isr", rate_hz=0.0)))
    _feed(view, keys.alive(SHOW, 1), ALIVE_DELETE)  # leaving after the stop is no failure
    assert view.display_states()[1] == "localizing"
    _feed(view, keys.alive(SHOW, "x"), ALIVE_DELETE)
    assert view.malformed == 1


def test_progress_line_says_when_every_fls_settled():
    view = LiveView(SHOW, np.zeros((2, 3)), np.zeros(2, dtype=bool))
    _status(view, 0, "localizing", 0.0001)
    _status(view, 1, "localizing", 0.0)
    line = view.snapshot(2).line()
    assert "states: settled 2 (every FLS settled)" in line, line
    _status(view, 1, "localizing", 0.01)
    assert "every FLS" not in view.snapshot(2).line()
