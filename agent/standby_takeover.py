"""Hot standbys (issue 11): how an FLS's assignment changes when a reserve standby takes a failed FLS's role.

A `Takeover` (the hub's, orchestrator.standby) says standby s takes failed f's role. In swarm-local indices nothing
moves: s goes to f's slot k_f (f's target, f's parent, f's children) and the dead f to s's old slot k_s (a leaf, heard
by nobody again), so every member's tree has the very same shape and targets, only the two member ids swap. Outside
the swarm, a primary anchored on f is anchored on s now, and f's own anchor names s among the primaries it anchors.
A reserve of another swarm (the takeover carries the role's swarm's tree): in the role's swarm s replaces f in k_f and
f is gone; s takes that tree for its own; in s's old swarm its slot stays, vacated, like a dead FLS's. A dark relay
that stands in (no reserve left) leaves its children under the dead id in its old slot: they localize through the
mates they see (rule "fallback mates"), and their primary does not wait to relate itself to them (`cut_off`).
Pure functions: the core (agent.core.fls `_on_takeover`) applies them and forgets what it knew of the slots.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import TYPE_CHECKING

from agent.protocol import Assignment, Takeover

if TYPE_CHECKING:  # agent.core imports this module
    from agent.core.swarm_view import SwarmView
    from agent.tree_poses import SwarmTree


def reassigned(a: Assignment, t: Takeover) -> Assignment | None:
    """`a` with `t.standby` in `t.failed`'s role; None when `a` does not change (or is the failed FLS's own)."""
    f, s = t.failed, t.standby
    if a.fid == f:
        return None

    def swap(fid: int) -> int:
        return s if fid == f else f if fid == s else fid

    changes: dict = {}
    if crosses(t) and a.fid == s:  # from my swarm to the role's: its tree, as the takeover gives it
        k = t.members.index(s)
        changes.update(sid=t.sid, members=t.members, member_targets=t.member_targets, member_parents=t.member_parents,
                       target=t.member_targets[k], parent=t.member_parents[k],
                       children=tuple(m for m, p in zip(t.members, t.member_parents, strict=True) if p == s),
                       anchor=t.anchor, anchor_target=t.anchor_target, anchored=t.anchored, camera=t.camera,
                       swarm_anchor=t.swarm_anchor, landmarks=t.landmarks, landmark_targets=t.landmark_targets)
    elif a.sid == t.sid and f in a.members and (s in a.members or crosses(t)):
        members = tuple(swap(m) for m in a.members)
        parents = tuple(swap(p) for p in a.member_parents)  # (a relay standing in leaves its children to the dead)
        changes.update(members=members, member_parents=parents, parent=swap(a.parent),
                       children=tuple(swap(c) for c in a.children))
        if a.fid == s:
            k = members.index(s)
            changes.update(target=a.member_targets[k], parent=parents[k],
                           children=tuple(m for m, p in zip(members, parents, strict=True) if p == s),
                           anchor=t.anchor, anchor_target=t.anchor_target, anchored=t.anchored, camera=t.camera,
                           landmarks=t.landmarks, landmark_targets=t.landmark_targets)
    if a.anchor == f:
        changes["anchor"] = s
    if f in a.anchored:
        changes["anchored"] = tuple(swap(p) for p in a.anchored)
    if a.swarm_anchor == f:
        changes["swarm_anchor"] = s
    return replace(a, **changes) if changes else None


def crosses(t: Takeover) -> bool:
    """Whether the standby comes from another swarm than the role's."""
    return bool(t.members)


def cut_off(tree: SwarmTree, vacated: frozenset[int]) -> int:
    """How many slots of `tree` its primary cannot relate itself to through the tree: the vacated ones (a failed FLS
    relates none) and every slot below one. A dark relay standing in for a lit role leaves its children under the dead
    id in its old slot, so their edges up are never known again; were they counted, the primary would never find its
    swarm whole and would stop placing it against its anchor for the rest of the show (docs/REPRODUCTION.md)."""
    if not vacated:
        return 0
    return int(tree.ancestor[:, sorted(vacated)].any(axis=1).sum())


def forget_slots(view: SwarmView, slots: tuple[int, ...]) -> None:
    """What `view` held of swarm slots `slots` described their old holders: unknown, unheard, not moving."""
    for k in slots:
        view.known[k] = False
        view.heard[k] = k == view.me
        view.corrections[k] = 0.0
        view.astray_mates[k] = False
        view.derived[k] = False
        view.set_motion(k, None)
        view.landing[k] = view.landed[k] = 0.0
        view.measured_at[k] = -math.inf
        view.rel[k] = 0.0
