"""ISR, inter-swarm rounds (paper section 4): the root swarm's anchors, once settled, notify the primaries they anchor;
a notified primary localizes against its anchor right after (while the anchor is stationary), and its swarm's
anchors notify in turn, so rounds cascade down the swarm-tree."""

from __future__ import annotations

from typing import TYPE_CHECKING

from agent.core.states import Look
from agent.events import Action
from agent.techniques.base import Technique

if TYPE_CHECKING:
    from agent.core.fls import FlsCore


class InterSwarmRounds(Technique):
    name = "isr"
    pings_invisible_anchor = True

    def waiting_round(self, core: FlsCore, now: float) -> list[Action]:
        if not (core.notified or core.in_root_swarm):
            return []
        if core.has_anchor:
            return core.measure(Look.INTER, (core.assignment.anchor,)) + core.notify_down(now, False, force=True)
        return core.notify_down(now, internal=False, force=True)

    def inter_due(self, core: FlsCore, now: float) -> bool:
        return core.notified and now - core.notified_at <= core.config.notify_valid_s

    def anchor_fresh_since(self, core: FlsCore, now: float) -> float:
        return core.notified_at

    def on_settled(self, core: FlsCore, now: float) -> list[Action]:
        return core.notify_down(now, internal=False)
