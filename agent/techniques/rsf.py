"""RSF, rounds down the FLS-tree (paper section 4): a swarm's primary starts a round by notifying its children; each
FLS localizes relative to its parent once the parent's round ended, then notifies its own children; a notified primary
localizes against its anchor first (and starts its swarm's round even when it cannot see its anchor)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from agent.core.states import IN_SHOW, Look
from agent.events import Action
from agent.techniques.base import Technique
from swarical.portable import length

if TYPE_CHECKING:
    from agent.core.fls import FlsCore


class RandomSwarmFollower(Technique):
    name = "rsf"
    follow_starts_round = False

    def __init__(self) -> None:
        self.parent_round_pending = False  # my parent's round came while I was busy: take part when I can

    def round(self, core: FlsCore, now: float) -> list[Action]:
        """A notified primary localizes against its anchor; an FLS-tree root starts a round down its tree (and
        notifies the primaries it anchors); an FLS whose parent's round came while it was busy takes part now."""
        if core.is_primary:
            if core.notified and core.has_anchor:
                return core.measure(Look.INTER, (core.assignment.anchor,))
            return core.notify_down(now, internal=True, force=True)
        if self.parent_round_pending:
            self.parent_round_pending = False
            return core.measure(Look.RSF_PARENT, (core.assignment.parent,))
        return []

    def after_follow_sent(self, core: FlsCore, now: float, moving: bool) -> list[Action] | None:
        if not moving:
            return core.notify_down(now, internal=True, force=True)
        core.after_move_notify = True
        return None

    def anchor_unseen(self, core: FlsCore, now: float) -> list[Action]:
        """My anchor is out of sight: my swarm's round starts anyway, relative to me where I am (the reference's root
        notifies its children on every localization). Else a primary notified by an anchor it cannot see never starts
        a round again (it stays notified, so each tick it only looks for its anchor) and its whole swarm stalls."""
        return core.notify_down(now, internal=True, force=True)

    def on_internal_notify(self, core: FlsCore, now: float, src: int) -> list[Action]:
        """My FLS-tree parent finished its localization; localize relative to it."""
        if src != core.assignment.parent:
            return []
        if core.moving or core.looking is not None or core.phase not in IN_SHOW:
            self.parent_round_pending = True
            core.pending_localize = True
            return []
        return core.measure(Look.RSF_PARENT, (core.assignment.parent,))

    def on_parent_frame(self, core: FlsCore, now: float, m: np.ndarray) -> list[Action]:
        if math.isnan(m[0]):
            return []
        v = m - core.parent_offset
        core.last_correction = length(v)
        core.after_move_notify = True
        return core.move(v)
