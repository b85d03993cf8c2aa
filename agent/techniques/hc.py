"""HC, highest confidence (paper section 4): every primary localizes against its anchor whenever its swarm is settled,
at most once a tick, all swarms at once."""

from __future__ import annotations

from typing import TYPE_CHECKING

from agent.core.states import Look
from agent.events import Action
from agent.techniques.base import Technique

if TYPE_CHECKING:
    from agent.core.fls import FlsCore


class HighestConfidence(Technique):
    name = "hc"

    def __init__(self) -> None:
        self.rounds = 0  # reference waiting mode: consecutive inter-swarm localizations (`hc_inter_rounds`)

    def waiting_round(self, core: FlsCore, now: float) -> list[Action]:
        return core.measure(Look.INTER, (core.assignment.anchor,)) if core.has_anchor else []

    def inter_due(self, core: FlsCore, now: float) -> bool:
        return now - core.last_inter_time >= core.config.tick_s

    def after_anchor_measured(self, core: FlsCore) -> bool:
        if not core.config.stop_intra_when_converged:
            return True
        self.rounds += 1
        stop = self.rounds >= core.config.hc_inter_rounds
        if stop:
            self.rounds = 0
            core.release()
        return stop
