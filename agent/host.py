"""An agent host: open the session, fetch the plan summary and the assignments of its FLSs, run them on one node.

Everything a user can get wrong ends in a `UserError` worded for a person: no router at the endpoint, no hub serving
the show within the wait, an id the plan does not have. The show's sensing and behaviour come from the hub's
`plan/meta` (agent.show_config); a summary that cannot be decoded or names a value nobody can fly with is counted and
dropped (and asked for again until the wait runs out, then named in the error).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

from agent import keys
from agent.body import make_draws
from agent.camera_emulation import camera_for
from agent.config import CAMERA_RANGE_M
from agent.core import FlsCore
from agent.envelope import envelope_for
from agent.id_ranges import format_ids
from agent.node import FlsNode, NodeCounts
from agent.protocol import Assignment, PlanMeta, ProtocolError, decode
from agent.receive_loss import ReceiveLoss
from agent.runtime.flight_log import FlightLog
from agent.show_config import InvalidShowConfig, ShowConfig, from_meta, with_overrides
from agent.swarmer import SwarmerCore
from agent.swarmer.config import SWARMER, config_for, swarmer_rng
from agent.swarmer.network import SwarmerPlug
from agent.tree_poses import SwarmTrees
from agent.zenoh_config import ZenohFlags, open_session
from swarical.errors import UserError

QUERY_TIMEOUT_S = 2.0


class AgentHost:
    """Context manager owning the session; `run()` returns why it ended ("stopped by the hub", ...)."""

    def __init__(self, flags: ZenohFlags, show: str, fids: Sequence[int] | None, *, overrides: dict[str, object],
                 wait_s: float, flight_log: str | None = None, swarms: Sequence[int] | None = None,
                 loss: float = 0.0) -> None:
        """`fids`, or (None) every FLS of `swarms`; `overrides`: the agent's own --sensor, --reference-mode, --lens,
        --seed (None: take the hub's); `flight_log`: a folder for this process's flight log
        (agent.runtime.flight_log); `loss`: injected loss of received samples (agent.receive_loss)."""
        self._swarms = tuple(swarms) if swarms is not None else None
        if not 0.0 <= loss < 1.0:
            raise UserError(f"--loss {loss:g}: expected a probability in [0, 1)")
        self._loss_p = loss
        self.loss: ReceiveLoss | None = None  # the injected loss, once the show's seed is known
        self._flight_log_dir = flight_log
        try:
            keys.show_prefix(show)
        except ValueError as exc:
            raise UserError(f"--show: {exc}") from None
        self._overrides = overrides
        self.config: ShowConfig | None = None  # what this host flies with, once the hub told it
        self.overridden: tuple[str, ...] = ()  # the fields the agent's flags changed
        self._flags = flags
        self._show = show
        self._fids = tuple(fids) if fids is not None else ()
        self._wait_s = wait_s
        self._session = None
        self._node: FlsNode | None = None
        self._swarmer: SwarmerPlug | None = None  # the show flies SwarMer (issue 9)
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
        meta, hub_config = self._fetch_meta()
        config, warnings = with_overrides(hub_config, self._overrides)
        for line in warnings:
            print(f"agent: {line}", file=sys.stderr)
        self.config = config
        self.overridden = tuple(n for n, v in self._overrides.items() if v is not None and v != getattr(hub_config, n))
        if self._swarms is not None:
            self._fids = self._fetch_swarm_members(meta)
        assignments = self._fetch_assignments()
        if self._interrupted:
            return "interrupted before deploy"
        # Dead reckoning draws from the same per-FLS streams as the simulator for the show's seed; each FLS's camera
        # from its own stream of that seed (agent.camera_emulation.camera_rng), whichever process hosts it.
        world = config.world()
        camera = camera_for(world, config.lens, config.seed)
        if config.technique == SWARMER:
            if self._flight_log_dir is not None:
                raise UserError("--flight-log: not for technique swarmer (hub replay --redrive re-drives FlsCore only)")
            self._swarmer = SwarmerPlug(assignments, config_for(world).reach_m)
        flight_log = None
        if self._flight_log_dir is not None:
            flight_log = FlightLog(Path(self._flight_log_dir) / f"agent-{min(self._fids)}.mcap")
        # [envelope hook, issue 10] the envelope knows the show's sight and search rule (agent/envelope.py); the sight
        # is the farthest any look reaches (a primary's look at its anchor may reach past the rest, `--anchor-sight`)
        sight_m = world.anchor_reach_m() or world.visibility_m or CAMERA_RANGE_M
        envelope = envelope_for(assignments, sight_m, config.core_config())
        if self._loss_p > 0.0:
            self.loss = ReceiveLoss(self._loss_p, config.seed, min(self._fids))
        self._node = FlsNode(self._session, self._show, assignments, self._make_core, camera,
                             draws=make_draws(world.dr_rng, config.seed, meta.fls), fls_count=meta.fls,
                             flight_log=flight_log, envelope=envelope, loss=self.loss, swarmer=self._swarmer)
        self._node.counts.dropped.update(self.counts.dropped)  # what fetching the plan already dropped
        self.counts = self._node.counts
        self._node.start()
        if self._interrupted:
            self._node.stop()
        self._node.run(duration_s)
        if self._interrupted:
            return "ended by signal"
        return "stopped by the hub" if self._node.stopped else "ended after --duration"

    def hearing_loss(self) -> int:
        """How many hosted FLSs hear their swarm-mates' poses go missing now (rule "heard loss": they send copies and
        fly half corrections)."""
        if self._node is None:
            return 0
        return sum(1 for core in self._node.kernel.cores if isinstance(core, FlsCore) and core.heard_loss.lossy)

    def _make_core(self, assignment: Assignment, technique: str, trees: SwarmTrees) -> FlsCore | SwarmerCore:
        """The show's core options (from `plan/meta`, with this agent's overrides), with the technique of the hub's
        deploy command; SwarMer's core with the show's seed and the node's registry of swarm ids."""
        assert self.config is not None
        if technique == SWARMER and self._swarmer is not None:
            world = self.config.world()
            return SwarmerCore(assignment, config_for(world), swarmer_rng(self.config.seed, assignment.fid),
                               self._swarmer.members)
        return FlsCore(assignment, replace(self.config.core_config(), technique=technique), trees)

    @property
    def fids(self) -> tuple[int, ...]:
        """The FLSs this host runs (for `--swarms`: known once the hub answered)."""
        return self._fids

    # ---- fetching the plan --------------------------------------------------------------------------------------
    def _fetch_swarm_members(self, meta: PlanMeta) -> tuple[int, ...]:
        """Every FLS of the swarms this host runs, from the hub's `plan/swarm/<sid>` answers."""
        unknown = [sid for sid in self._swarms if sid >= meta.swarms]
        if unknown:
            raise UserError(f"--swarms: swarm(s) {format_ids(unknown)} not in this show's plan (swarms 0-"
                            f"{meta.swarms - 1})")
        fids: list[int] = []
        for sid in self._swarms:
            key = keys.plan_swarm(self._show, sid)
            replies = [r for r in self._session.get(key, timeout=QUERY_TIMEOUT_S) if r.ok is not None]
            if not replies:
                raise UserError(f"{key}: the hub did not answer (is it older than --swarms?)")
            message = _decode_reply(replies[0].ok.payload.to_bytes(), key)
            if not isinstance(message, Assignment) or message.sid != sid:
                raise UserError(f"{key}: the hub's reply is not an assignment in swarm {sid}")
            fids += message.members
        return tuple(sorted(fids))

    def _fetch_meta(self) -> tuple[PlanMeta, ShowConfig]:
        deadline = time.monotonic() + self._wait_s
        key = keys.plan_meta(self._show)
        refused = None  # why the last summary was dropped
        while not self._interrupted:
            for reply in self._session.get(key, timeout=QUERY_TIMEOUT_S):
                if reply.ok is not None:
                    try:
                        message = decode(reply.ok.payload.to_bytes())
                        if not isinstance(message, PlanMeta):
                            raise UserError(f"{key}: the hub answered with a {message.KIND}, expected the plan summary")
                        return message, from_meta(message)
                    except ProtocolError as exc:
                        self.counts.dropped["undecodable"] += 1
                        refused = str(exc)
                    except InvalidShowConfig as exc:
                        self.counts.dropped["invalid show config"] += 1
                        refused = str(exc)
            if time.monotonic() >= deadline:
                if refused is not None:
                    n = sum(self.counts.dropped.values())
                    raise UserError(f"{key}: dropped {n} unusable repl{'y' if n == 1 else 'ies'} from the hub, the "
                                    f"last because {refused}")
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
                        why = reply.err.payload.to_bytes().decode(errors="replace")
                        if why == "Timeout":  # Zenoh's own reply when the hub was too busy to answer in time
                            continue  # still missing: asked again on the next pass
                        raise UserError(f"FLS {fid}: the hub refused its assignment: {why}")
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
