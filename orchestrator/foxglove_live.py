"""`hub serve --foxglove PORT`: the show live in Foxglove over its WebSocket protocol (foxglove-sdk), on 127.0.0.1.

Channels (frame `show`, metres; orchestrator.foxglove_scene builds the messages with the SDK's schemas):
- `/targets`, `/links/fls_tree`, `/links/swarm_tree` (foxglove.SceneUpdate): the plan's targets and tree links;
  re-sent every few seconds, because the WebSocket protocol keeps nothing for a viewer that subscribes later;
- `/fls/swarm`, `/fls/state` (foxglove.PointCloud): every FLS where it is, coloured by swarm or by state (failed,
  astray, settled, localizing, ...: orchestrator.live and foxglove_scene.STATE_COLORS);
- `/metrics` (JSON): HD and CD of the illuminating FLSs now, for a Plot panel (`/metrics.hd_mm`);
- `/hub/status` (JSON): the hub's phase and its progress line's numbers.
A message is built only for a channel somebody subscribes to (`has_sinks`), on one thread of its own: the FLS clouds
at `rate_hz`, the metrics and status once a second (the HD is the dear part), the static scene every few seconds. A
hub nobody watches pays nothing; bench/bench_live_view.py measures what a watched one pays.
"""

from __future__ import annotations

import threading
import time

import numpy as np

from orchestrator import foxglove_scene as scene
from orchestrator.live import LiveView
from planner.plan import Plan

DEFAULT_RATE_HZ = 5.0
STATIC_EVERY_S = 2.0
METRICS_EVERY_S = 1.0  # HD/CD cost more than the clouds (bench/bench_live_view.py): as often as the progress line
HOST = "127.0.0.1"
TOPIC_TARGETS = "/targets"
TOPIC_FLS_TREE = "/links/fls_tree"
TOPIC_SWARM_TREE = "/links/swarm_tree"
TOPIC_FLS_SWARM = "/fls/swarm"
TOPIC_FLS_STATE = "/fls/state"
TOPIC_METRICS = "/metrics"
TOPIC_STATUS = "/hub/status"
_NUMBER_OR_NULL = {"type": ["number", "null"]}
METRICS_SCHEMA = {"title": "swarical.LiveMetrics", "type": "object", "properties": {
    "t_s": {"type": "number"}, "hd_mm": _NUMBER_OR_NULL, "cd_mm2": _NUMBER_OR_NULL}}
STATUS_SCHEMA = {"title": "swarical.HubStatus", "type": "object", "properties": {
    "show": {"type": "string"}, "phase": {"type": "string"}, "t_s": {"type": "number"},
    "joined": {"type": "integer"}, "launched": {"type": "integer"},
    "states": {"type": "object", "additionalProperties": {"type": "integer"}},
    "messages_per_s": {"type": "number"}, "malformed": {"type": "integer"}}}


class FoxgloveLive:
    """Start/stop component: a Foxglove WebSocket server on 127.0.0.1:`port` fed from the hub's `LiveView`."""

    def __init__(self, show: str, plan: Plan, view: LiveView, joined, port: int,
                 rate_hz: float = DEFAULT_RATE_HZ) -> None:
        import foxglove
        from foxglove.channels import PointCloudChannel, SceneUpdateChannel

        self._show, self._plan, self._view, self._joined = show, plan, view, joined
        self._port, self._period_s = port, 1.0 / rate_hz
        self.phase = "waiting for agents"
        self._context = foxglove.Context()
        ctx = self._context
        self._targets = SceneUpdateChannel(TOPIC_TARGETS, context=ctx)
        self._fls_tree = SceneUpdateChannel(TOPIC_FLS_TREE, context=ctx)
        self._swarm_tree = SceneUpdateChannel(TOPIC_SWARM_TREE, context=ctx)
        self._by_swarm = PointCloudChannel(TOPIC_FLS_SWARM, context=ctx)
        self._by_state = PointCloudChannel(TOPIC_FLS_STATE, context=ctx)
        self._metrics = foxglove.Channel(TOPIC_METRICS, schema=METRICS_SCHEMA, context=ctx)
        self._status = foxglove.Channel(TOPIC_STATUS, schema=STATUS_SCHEMA, context=ctx)
        self._swarm_rgba = scene.swarm_colors(plan.swarm)
        fls_links, swarm_links = scene.tree_links(plan)
        self._static = ((self._targets, scene.targets_update(plan)),
                        (self._fls_tree, scene.lines_update("fls-tree", fls_links, scene.FLS_TREE_COLOR)),
                        (self._swarm_tree, scene.lines_update("swarm-tree", swarm_links, scene.SWARM_TREE_COLOR)))
        self._server = None
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self.ticks = 0
        self._next_metrics = 0.0

    @property
    def port(self) -> int:
        return self._server.port if self._server is not None else self._port

    def start(self) -> None:
        import foxglove

        from swarical.errors import UserError

        try:
            self._server = foxglove.start_server(name=f"swarical {self._show}", host=HOST, port=self._port,
                                                 context=self._context)
        except Exception as exc:  # the SDK raises its own error type when the port is taken
            raise UserError(f"--foxglove {self._port}: cannot serve on {HOST}:{self._port} ({exc})") from None
        self._thread = threading.Thread(target=self._run, name="foxglove-live", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5)
        if self._server is not None:
            self._server.stop()
            self._server = None

    def _run(self) -> None:
        next_static = 0.0
        while not self._stop.wait(self._period_s):
            now = time.monotonic()
            if now >= next_static:
                next_static = now + STATIC_EVERY_S
                for channel, message in self._static:
                    if channel.has_sinks():
                        channel.log(message)
            self.tick()

    def tick(self) -> None:
        """Send one round of the live channels that have subscribers (called by the server's thread)."""
        t_ns = time.time_ns()
        watched_fls = self._by_swarm.has_sinks() or self._by_state.has_sinks()
        if watched_fls:
            positions = self._view.positions()
            present = np.flatnonzero(~np.isnan(positions[:, 0]))
            swarm = self._plan.swarm[present]
            if self._by_swarm.has_sinks():
                self._by_swarm.log(scene.fls_cloud(t_ns, present, positions[present], swarm,
                                                   self._swarm_rgba[present]))
            if self._by_state.has_sinks():
                states = self._view.display_states()
                rgba = scene.state_colors([states[fid] for fid in present.tolist()])
                self._by_state.log(scene.fls_cloud(t_ns, present, positions[present], swarm, rgba))
        now = time.monotonic()
        if (self._metrics.has_sinks() or self._status.has_sinks()) and now >= self._next_metrics:
            self._next_metrics = now + METRICS_EVERY_S
            snap = self._view.snapshot(self._joined())
            self._metrics.log({"t_s": snap.elapsed_s, "hd_mm": None if snap.hd_m is None else snap.hd_m * 1e3,
                               "cd_mm2": None if snap.cd_m2 is None else snap.cd_m2 * 1e6})
            self._status.log({"show": self._show, "phase": self.phase, "t_s": snap.elapsed_s, "joined": snap.joined,
                              "launched": snap.launched, "states": snap.states,
                              "messages_per_s": snap.messages_per_s, "malformed": snap.malformed})
        self.ticks += 1
