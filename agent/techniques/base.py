"""The interface of a localization technique: what the core asks it at the few points where techniques differ.

Everything else (intra-swarm localization by tree-path sums or neighbour averaging, the rules, broadcasting poses) is
the same for every technique and lives in the core. A technique decides when a primary localizes against its anchor,
what a primary does after it measured its anchor, who notifies whom, and (RSF) may take over a localization
altogether. It reaches the core's state through the `core` argument (agent.core.fls.FlsCore), never stores it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from agent.core.states import Look
from agent.events import Action
from agent.protocol import Notify

if TYPE_CHECKING:
    from agent.config import CoreConfig
    from agent.core.fls import FlsCore


class Technique:
    """Defaults are HC's and ISR's common behaviour; each technique overrides what it does differently."""

    name = ""
    follow_starts_round = True  # a FOLLOW moves me and then I localize in my swarm's new round (RSF: it only moves me)
    pings_invisible_anchor = False  # with `ping_invisible_anchor`: a primary that cannot see its anchor NOTIFYs it

    def relocalizes_on_pose(self, config: CoreConfig) -> bool:
        """With `relocalize_on_pose`: does a received pose make me localize? (RSF: its rounds do.)"""
        return True

    def round(self, core: FlsCore, now: float) -> list[Action] | None:
        """A localization is due: the actions that replace the core's intra-swarm localization, or None for it."""
        return None

    def waiting_round(self, core: FlsCore, now: float) -> list[Action]:
        """Reference waiting mode: a converged FLS's localization is the inter-swarm step only."""
        return []

    def inter_due(self, core: FlsCore, now: float) -> bool:
        """May this primary (settled, with an anchor) localize against its anchor now, as far as the technique goes?"""
        return True

    def anchor_fresh_since(self, core: FlsCore, now: float) -> float:
        """Since when a swarm-mate's sighting of my anchor describes where the anchor is (rule "seen by others")."""
        return now - core.config.tick_s

    def anchor_via_mates(self, core: FlsCore, now: float) -> np.ndarray | None:
        """(Primary, rule "seen by others") my vector to my anchor through a swarm-mate that saw it, or None."""
        return core.sightings.anchor_via_mates(core.layouts, core.me, core.view.rel, np.array(core.view.known),
                                               self.anchor_fresh_since(core, now))

    def after_anchor_measured(self, core: FlsCore) -> bool:
        """The primary measured its anchor (or found it through its swarm): update the technique's state; returns
        whether the FOLLOW it sends releases its swarm from waiting mode (`stop`)."""
        core.notified = False
        if core.config.stop_intra_when_converged:
            core.release()
        return True

    def stays_out_of_follow(self, core: FlsCore) -> bool:
        """A FOLLOW of my swarm came: does it leave me where I am? (RSF with `rsf_placed`: an astray member.)"""
        return False

    def after_follow_sent(self, core: FlsCore, now: float, moving: bool) -> list[Action] | None:
        """After the primary's FOLLOW went out: actions that end the step, or None to move the swarm as usual."""
        return None

    def on_settled(self, core: FlsCore, now: float) -> list[Action]:
        """A member's correction fell below the threshold (it is settled for this frame)."""
        return []

    def anchor_unseen(self, core: FlsCore, now: float) -> list[Action]:
        """The primary could not see its anchor, nor reach it through its swarm, and its swarm does not move to search
        for it: actions that go on without it (RSF: its swarm's round)."""
        return []

    def on_internal_notify(self, core: FlsCore, now: float, msg: Notify) -> list[Action]:
        """A `Notify` with scope internal reached me (only RSF sends them)."""
        return []

    def round_notice(self, core: FlsCore, child: int) -> Notify:
        """The `Notify` that passes my round on to FLS-tree child `child` (RSF)."""
        return Notify(core.fid, core._next_seq(), child, "internal")

    def on_own_frame(self, core: FlsCore, now: float, look: Look, vectors) -> list[Action]:
        """RSF: a frame for a look of its own (`Look.RSF_PARENT`: my parent first; `Look.RSF_SIGHT`: a primary's of its
        astray swarm-mates) came back as `vectors` (NaN rows: not seen)."""
        return []
