"""RSF, rounds down the FLS-tree (paper section 4): a swarm's primary starts a round by notifying its children; each
FLS localizes relative to its parent once the parent's round ended, then notifies its own children; a notified primary
localizes against its anchor first (and starts its swarm's round even when it cannot see its anchor).

A camera's field of view leaves many members unable to see their parent after deployment (on the skateboard G = 50,
only 516 of 1,384 at 60 s), and a member that cannot see its parent passes no round on, so its whole subtree stalls.
With `rsf_placed` (our rule, on by default; agent.techniques.rsf_placed) a member localizes relative to any swarm-mate
placed in this round that it sees, and every round passes on."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from agent.core.states import IN_SHOW, Look
from agent.events import Action
from agent.protocol import Notify
from agent.techniques.base import Technique
from agent.techniques.rsf_placed import PlacedRounds, sighted_in
from swarical.portable import length

if TYPE_CHECKING:
    from agent.config import CoreConfig
    from agent.core.fls import FlsCore


class RandomSwarmFollower(Technique):
    name = "rsf"
    follow_starts_round = False

    def relocalizes_on_pose(self, config: CoreConfig) -> bool:
        """With `rsf_placed` members send poses; they localize on their rounds, not on those poses."""
        return not config.rsf_placed

    def __init__(self) -> None:
        self.parent_round_pending = False  # my parent's round came while I was busy: take part when I can
        self.placed = PlacedRounds()  # rule `rsf_placed`

    def round(self, core: FlsCore, now: float) -> list[Action]:
        """A notified primary localizes against its anchor (with `rsf_placed`, once every member took its turn since
        the swarm last moved, as ISR's primaries wait for theirs); one searching for its anchor looks again, and moves
        its swarm to the search's next height, whenever the search has dwelt long enough (seconds apart, rounds left a
        swarm 21 cm off its anchor's height searching for a minute); an FLS-tree root starts a round down its tree (and
        notifies the primaries it anchors); an FLS whose parent's round came while it was busy takes part now."""
        placed = core.config.rsf_placed
        if core.is_primary:
            searching = placed and core.looking_for >= 0 and core.swarm_search.due(now)
            if core.has_anchor and (searching or (core.notified and (not placed or core._inter_due(now)))):
                return core.measure(Look.INTER, (core.assignment.anchor,))
            astray = self._astray_mates(core)
            if astray:  # `rsf_placed`: where I see them, before my round starts
                return core.measure(Look.RSF_SIGHT, astray)
            out = core._pose(now, None, force=True) if placed and core.looking_for >= 0 else []  # "look for my anchor"
            return out + core.notify_down(now, internal=True, force=True)
        if self.parent_round_pending:
            self.parent_round_pending = False
            return self._look_at_parent(core, now)
        return []

    def after_follow_sent(self, core: FlsCore, now: float, moving: bool) -> list[Action] | None:
        if not moving:
            return core.notify_down(now, internal=True, force=True)
        core.after_move_notify = True
        return None

    def stays_out_of_follow(self, core: FlsCore) -> bool:
        """`rsf_placed`: a FOLLOW moves the swarm as its members placed themselves; an astray member is not part of
        that (it sees none of them), and where its own flight put it is its best guess, nearer its target than the
        swarm is before its move. Flying it too left such members tens of centimetres from their swarm for good."""
        return core.config.rsf_placed and core.astray

    def anchor_unseen(self, core: FlsCore, now: float) -> list[Action]:
        """My anchor is out of sight: my swarm's round starts anyway, relative to me where I am (the reference's root
        notifies its children on every localization). Else a primary notified by an anchor it cannot see never starts
        a round again (it stays notified, so each tick it only looks for its anchor) and its whole swarm stalls."""
        return core.notify_down(now, internal=True, force=True)

    def anchor_via_mates(self, core: FlsCore, now: float) -> np.ndarray | None:
        if core.config.rsf_placed:  # members send no edges: the placed ones are where their targets say
            return self.placed.anchor_via_mates(core, self.anchor_fresh_since(core, now))
        return super().anchor_via_mates(core, now)

    def on_internal_notify(self, core: FlsCore, now: float, msg: Notify) -> list[Action]:
        """My FLS-tree parent finished its localization; localize relative to it."""
        if msg.src != core.assignment.parent:
            return []
        self.placed.took_notice(msg)
        if core.moving or core.looking is not None or core.phase not in IN_SHOW:
            self.parent_round_pending = True
            core.pending_localize = True
            return []
        return self._look_at_parent(core, now)

    def round_notice(self, core: FlsCore, child: int) -> Notify:
        return self.placed.notice(core, child) if core.config.rsf_placed else super().round_notice(core, child)

    def _look_at_parent(self, core: FlsCore, now: float) -> list[Action]:
        """My turn: a frame of my parent (the paper), or of the swarm-mates placed in this round (`rsf_placed`)."""
        if core.config.rsf_placed:
            return self.placed.look(core, now)
        return core.measure(Look.RSF_PARENT, (core.assignment.parent,))

    @staticmethod
    def _astray_mates(core: FlsCore) -> tuple[int, ...]:
        """With `rsf_placed` and rule "seen by others": the swarm-mates that say they are astray."""
        if not (core.config.rsf_placed and core.config.sight_astray_mates):
            return ()
        members = core.tree.members
        return tuple(members[k] for k in np.flatnonzero(core.view.astray_mates).tolist() if k != core.me)

    def on_own_frame(self, core: FlsCore, now: float, look: Look, vectors: np.ndarray) -> list[Action]:
        """My turn's frame, or (a primary) the frame of my astray swarm-mates."""
        if look is Look.RSF_SIGHT:
            sighted = sighted_in(core.measured_targets, vectors)
            out = core._pose(now, None, force=True, sighted=sighted) if sighted else []
            return out + core.notify_down(now, internal=True, force=True)
        if core.config.rsf_placed:
            return self.placed.on_frame(core, now, vectors)
        m = vectors[0]
        if math.isnan(m[0]):
            return []  # the paper's RSF (and the reference): an FLS that cannot see its parent does nothing
        v = m - core.parent_offset
        core.last_correction = length(v)
        core.after_move_notify = True
        return core.move(v, now)
