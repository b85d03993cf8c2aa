"""An agent host: open the session, fetch the plan summary and the assignments of its FLSs, run them on one node.

Everything a user can get wrong ends in a `UserError` worded for a person: no router at the endpoint, no hub serving
the show within the wait, an id the plan does not have.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from agent import keys
from agent.body import make_draws
from agent.camera_emulation import EmulatedCamera, sensor_for
from agent.config import CoreConfig, WorldConfig
from agent.core import FlsCore
from agent.id_ranges import format_ids
from agent.node import FlsNode, NodeCounts
from agent.protocol import Assignment, PlanMeta, ProtocolError, decode
from agent.zenoh_config import ZenohFlags, open_session
from swarical.errors import UserError

QUERY_TIMEOUT_S = 2.0


class AgentHost:
    """Context manager owning the session; `run()` returns why it ended ("stopped by the hub", ...)."""

    def __init__(self, flags: ZenohFlags, show: str, fids: Sequence[int], *, world: WorldConfig, reference: bool,
                 lens: str, seed: int, wait_s: float) -> None:
        try:
            keys.show_prefix(show)
        except ValueError as exc:
            raise UserError(f"--show: {exc}") from None
        self._world = world
        self._sensor = sensor_for(world, lens)
        self._reference = reference
        self._flags = flags
        self._show = show
        self._fids = tuple(fids)
        self._seed = seed
        self._wait_s = wait_s
        self._session = None
        self._node: FlsNode | None = None
        self._interrupted = False
        self.counts = NodeCounts()

    def __enter__(self) -> AgentHost:
        self._session = open_session(self._flags, wait_s=self._wait_s)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._node is not None:
            self._node.close()
        if self._session is not None:
            self._session.close()
            self._session = None

    def stop(self) -> None:
        """From a signal handler: end the run at the next loop turn."""
        self._interrupted = True
        if self._node is not None:
            self._node.stop()

    def run(self, duration_s: float | None = None) -> str:
        meta = self._fetch_meta()
        assignments = self._fetch_assignments()
        if self._interrupted:
            return "interrupted before deploy"
        # Dead reckoning draws from the same per-FLS streams as the simulator for this seed; the camera of this
        # process from its own stream (keyed by its first id, so two hosts never share one).
        camera = EmulatedCamera(self._sensor, np.random.default_rng([self._seed, min(self._fids)]),
                                self._world.visibility_m)
        self._node = FlsNode(self._session, self._show, assignments, self._make_core, camera,
                             draws=make_draws(self._world.dr_rng, self._seed, meta.fls))
        self.counts = self._node.counts
        self._node.start()
        if self._interrupted:
            self._node.stop()
        self._node.run(duration_s)
        if self._interrupted:
            return "ended by signal"
        return "stopped by the hub" if self._node.stopped else "ended after --duration"

    def _make_core(self, assignment: Assignment, technique: str) -> FlsCore:
        if self._reference:
            return FlsCore(assignment, CoreConfig.reference(technique, sensor_error=self._world.sensor != "none"))
        return FlsCore(assignment, CoreConfig(technique=technique))

    # ---- fetching the plan --------------------------------------------------------------------------------------
    def _fetch_meta(self) -> PlanMeta:
        deadline = time.monotonic() + self._wait_s
        key = keys.plan_meta(self._show)
        while not self._interrupted:
            for reply in self._session.get(key, timeout=QUERY_TIMEOUT_S):
                if reply.ok is not None:
                    message = _decode_reply(reply.ok.payload.to_bytes(), key)
                    if isinstance(message, PlanMeta):
                        return message
                    raise UserError(f"{key}: the hub answered with a {message.KIND}, expected the plan summary")
            if time.monotonic() >= deadline:
                raise UserError(f"no hub serves show {self._show!r} (nothing answered {key} within "
                                f"{self._wait_s:g} s); start `hub serve PLAN --show {self._show}`")
            time.sleep(0.2)
        raise UserError("interrupted while waiting for the hub")

    def _fetch_assignments(self) -> list[Assignment]:
        """All assignments, asked for at once and re-asked for the unanswered ones until the wait runs out."""
        missing = set(self._fids)
        found: dict[int, Assignment] = {}
        deadline = time.monotonic() + max(self._wait_s, QUERY_TIMEOUT_S)
        while missing and not self._interrupted:
            pending = [(fid, self._session.get(keys.plan_fls(self._show, fid), timeout=QUERY_TIMEOUT_S))
                       for fid in sorted(missing)]
            for fid, replies in pending:
                for reply in replies:
                    if reply.err is not None:
                        raise UserError(f"FLS {fid}: the hub refused its assignment: "
                                        f"{reply.err.payload.to_bytes().decode(errors='replace')}")
                    message = _decode_reply(reply.ok.payload.to_bytes(), keys.plan_fls(self._show, fid))
                    if not isinstance(message, Assignment) or message.fid != fid:
                        raise UserError(f"FLS {fid}: the hub's reply is not this FLS's assignment")
                    found[fid] = message
                    missing.discard(fid)
            if missing and time.monotonic() >= deadline:
                raise UserError(f"no assignment for FLS(s) {format_ids(missing)} within {self._wait_s:g} s")
        return [found[fid] for fid in self._fids if fid in found]


def _decode_reply(payload: bytes, key: str):
    try:
        return decode(payload)
    except ProtocolError as exc:
        raise UserError(f"{key}: the hub's reply is malformed ({exc})") from None
