"""RSF, rounds down the FLS-tree (paper section 4): a swarm's primary starts a round by notifying its children; each
FLS localizes relative to its parent once the parent's round ended, then notifies its own children; a notified primary
localizes against its anchor first (and starts its swarm's round even when it cannot see its anchor).

A camera's field of view leaves many members unable to see their parent after deployment (on the skateboard G = 50,
only 516 of 1,384 at 60 s), and a member that cannot see its parent passes no round on, so its whole subtree stalls.
With `rsf_blind_by_tree` such a member localizes as ISR's members do (agent.core.fls `_look_at_swarm`: tree-path sums
through the swarm-mates it sees, derived edges, "seen by others", "search") and passes its round on; for that, RSF
members broadcast the edge they measured to their parent, and those that take a frame (members of their parent, the
primary at the start of a round) also frame the astray swarm-mates and tell them where they are."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from agent.core.states import IN_SHOW, Look
from agent.events import Action
from agent.techniques.base import Technique
from swarical.portable import length

if TYPE_CHECKING:
    from agent.config import CoreConfig
    from agent.core.fls import FlsCore


class RandomSwarmFollower(Technique):
    name = "rsf"
    follow_starts_round = False

    def relocalizes_on_pose(self, config: CoreConfig) -> bool:
        """With `rsf_blind_by_tree` members send poses; they localize on their rounds, not on those poses."""
        return not config.rsf_blind_by_tree

    def __init__(self) -> None:
        self.parent_round_pending = False  # my parent's round came while I was busy: take part when I can
        self.blind_round = False  # `rsf_blind_by_tree`: this localization is through the swarm's tree

    def round(self, core: FlsCore, now: float) -> list[Action]:
        """A notified primary localizes against its anchor; an FLS-tree root starts a round down its tree (and
        notifies the primaries it anchors); an FLS whose parent's round came while it was busy takes part now."""
        if core.is_primary:
            if core.notified and core.has_anchor:
                return core.measure(Look.INTER, (core.assignment.anchor,))
            astray = self._astray_mates(core)
            if astray:  # `rsf_blind_by_tree`: where I see them, before my round starts
                return core.measure(Look.RSF_SIGHT, astray)
            return core.notify_down(now, internal=True, force=True)
        if self.parent_round_pending:
            self.parent_round_pending = False
            return self._look_at_parent(core)
        if self.blind_round:  # `rsf_blind_by_tree`: it waited for a swarm-mate to land
            return core._look_at_swarm(now)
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
        return self._look_at_parent(core)

    @staticmethod
    def _look_at_parent(core: FlsCore) -> list[Action]:
        """A frame of my parent; with `rsf_blind_by_tree` also of the swarm-mates that say they are astray and of
        my primary's anchor if it asked for it, to tell them where I see them (rule "seen by others")."""
        parent = core.assignment.parent
        targets = (parent, *(f for f in RandomSwarmFollower._astray_mates(core) if f != parent))
        if core.find_fid >= 0 and core.config.rsf_blind_by_tree and core.config.sight_astray_mates:
            targets += (core.find_fid,)
        return core.measure(Look.RSF_PARENT, targets)

    @staticmethod
    def _astray_mates(core: FlsCore) -> tuple[int, ...]:
        """With `rsf_blind_by_tree` and rule "seen by others": the swarm-mates that say they are astray."""
        if not (core.config.rsf_blind_by_tree and core.config.sight_astray_mates):
            return ()
        members = core.tree.members
        return tuple(members[k] for k in np.flatnonzero(core.view.astray_mates).tolist() if k != core.me)

    @staticmethod
    def _sighted(fids: tuple[int, ...], vectors: np.ndarray) -> list[tuple[int, tuple[float, float, float]]]:
        """The FLSs a frame of `fids` showed, with the vectors to them (rule "seen by others")."""
        return [(f, (float(x[0]), float(x[1]), float(x[2]))) for f, x in zip(fids, vectors, strict=True)
                if not math.isnan(x[0])]

    def on_own_frame(self, core: FlsCore, now: float, look: Look, vectors: np.ndarray) -> list[Action]:
        """My parent's frame (first row), or (a primary) the frame of my astray swarm-mates."""
        if look is Look.RSF_SIGHT:
            sighted = self._sighted(core.measured_targets, vectors)
            out = core._pose(now, None, force=True, sighted=sighted) if sighted else []
            return out + core.notify_down(now, internal=True, force=True)
        m = vectors[0]
        tree = core.config.rsf_blind_by_tree
        if math.isnan(m[0]):
            if not tree:
                return []  # the paper's RSF (and the reference): an FLS that cannot see its parent does nothing
            self.blind_round = True
            return core._look_at_swarm(now)
        v = m - core.parent_offset
        core.last_correction = length(v)
        core.after_move_notify = True
        out: list[Action] = []
        if tree:  # my edge, as ISR's members send theirs, so that a swarm-mate blind to its parent relates through me
            view = core.view
            view.known[core.me], view.rel[core.me], view.measured_at[core.me] = True, m, now
            motion = (float(v[0]), float(v[1]), float(v[2]))
            sighted = self._sighted(core.measured_targets[1:], vectors[1:])
            out = core._pose(now, (float(m[0]), float(m[1]), float(m[2])), motion=motion, sighted=sighted)
            view.set_motion(core.me, motion)
            view.dead_reckon(core.me, v)
        return out + core.move(v)

    def after_intra(self, core: FlsCore, now: float, moving: bool) -> list[Action]:
        """`rsf_blind_by_tree`: my localization through the swarm's tree is done; my round passes on."""
        if not self.blind_round:
            return []
        self.blind_round = False
        if moving:
            core.after_move_notify = True
            return []
        return core.notify_down(now, internal=True, force=True)
