"""Hot standbys at the hub (issue 11): which reserve takes a failed FLS's role, and who must hear of it.

The plan's reserve standbys (planner.standbys) wait, dark, as leaves of their swarms' FLS-trees. When an FLS that holds
a role fails (an illuminating FLS, a dark relay, a primary, an anchor, or a standby that took a role before), the
reserve of its swarm whose planned spot is nearest the role's target (ties: the lower id) takes it, announced by one
`Takeover` (agent.protocol) to the swarm, the role's anchor and the primaries anchored on it. A failed reserve leaves
the pool, and its swarm hears a vacancy notice (a `Takeover` without a standby) so that it stops waiting for it: a
reserve is a leaf, so no part of the tree hangs under its slot. When a swarm has no reserve left, the reserve of another
swarm nearest the role's target crosses over (the takeover then carries the role's swarm's tree, and the reserve's old
swarm hears it too, to vacate its slot). With no reserve left anywhere a dark relay stands in for an illuminating role
(its own detour spot is then left vacant); only with neither does the role stay vacant (`vacant` lists them): the failed
FLS's children fall back on the swarm-mates they see (rule "fallback mates"), and its swarm's primary, which never hears
it again, stops placing the swarm against its anchor after the next FOLLOW. A failed FLS whose role was taken holds no
slot (`role` NO_FLS) until it comes back to the one its id holds now; that, a starting hub learning the pool from the
agents, and every FLS's assignment as it stands are orchestrator.standby_roles. Telling the swarm to stop waiting for a
vacant role was tried and made it worse (a cut chain's lower part then drifts while the primary moves the swarm:
docs/REPRODUCTION.md section 6).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import numpy as np

from agent.protocol import HUB_ID, Takeover
from orchestrator.assignments import assignment_for
from planner.plan import CAMERA_TYPES, NO_FLS, Plan


class StandbyPool:
    """The roles (plan ids) and who holds each, the reserves left, and the takeovers so far."""

    def __init__(self, plan: Plan) -> None:
        self.plan = plan
        n = plan.fls_count
        # FLS -> the plan slot it holds (a reserve holds its own, empty one; NO_FLS: a failed FLS whose role a standby
        # took, until it comes back to the slot its id holds now, orchestrator.standby_roles)
        self.role = np.arange(n)
        self.reserves = {int(f) for f in np.flatnonzero(plan.standby)}
        self.vacant: list[int] = []  # roles left without anybody (no reserve left in any swarm)
        # What the cores have in each plan slot: in a role's, the FLS holding it; in a reserve's, the reserve or,
        # once it took a role of its swarm, the dead FLS whose id swapped with its own (agent.standby_takeover). And
        # the swarm each FLS flies in now (a reserve may cross over).
        self.in_slot = np.arange(n)
        self.swarm_of = np.asarray(plan.swarm, dtype=np.int64).copy()
        self.left: dict[int, int] = {}  # a reserve that crossed over -> the swarm it left
        self.failed: set[int] = set()

    def fail(self, fids: Iterable[int], next_seq: Callable[[], int]) -> list[Takeover]:
        """FLSs `fids` failed at the same instant: the takeovers that follow, and a vacancy notice for each failed
        reserve that held nothing, in id order (seq from `next_seq`)."""
        fids = sorted(set(int(f) for f in fids))
        self.failed.update(fids)
        self.reserves.difference_update(fids)  # a reserve failing with others cannot replace them
        out = []
        for f in fids:
            role = int(self.role[f])
            if role == NO_FLS:
                continue  # an FLS that came back to no slot
            if self.plan.standby[role]:  # a reserve that held nothing: its swarm must not wait for it
                out.append(Takeover(HUB_ID, next_seq(), f, NO_FLS, int(self.plan.swarm[role]), NO_FLS, None, (),
                                    CAMERA_TYPES[int(self.plan.camera[role])]))
                continue
            standby = self._nearest_reserve(role)
            if standby is None:
                standby = self._nearest_relay(role)
                if standby is None:
                    self.vacant.append(role)
                    continue
                self.vacant.append(standby)  # the relay's own dark role is left without anybody
            self.reserves.discard(standby)
            out.append(self._takeover(next_seq(), f, standby, role))
            if self.swarm_of[standby] == self.plan.swarm[role]:
                self.in_slot[self.role[standby]] = f  # the dead one's id goes to the reserve's old slot
            else:
                self.left[standby] = int(self.swarm_of[standby])
            self.role[standby], self.role[f] = role, NO_FLS
            self.in_slot[role] = standby
            self.swarm_of[standby] = self.plan.swarm[role]
        return out

    def receivers(self, takeover: Takeover) -> tuple[int, ...]:
        """Whose assignment names the failed FLS: its swarm, its anchor and the primaries it anchors."""
        members = self.swarm_of == takeover.sid
        if takeover.members:  # a reserve that crossed over: its old swarm vacates its slot
            members |= self.swarm_of == self.left[takeover.standby]
        who = set(int(f) for f in np.flatnonzero(members)) | set(takeover.anchored)
        if takeover.anchor != NO_FLS:
            who.add(takeover.anchor)
        who.discard(takeover.failed)
        return tuple(sorted(who))

    def _nearest_reserve(self, role: int) -> int | None:
        """The reserve of the role's swarm nearest its target; with none left there, the nearest of any swarm."""
        plan = self.plan
        mine = sorted(s for s in self.reserves if self.swarm_of[s] == plan.swarm[role]) or sorted(self.reserves)
        if not mine:
            return None
        d = np.linalg.norm(plan.positions[self.role[mine]] - plan.positions[role], axis=1)  # (a reserve's spot)
        return mine[int(np.argmin(d))]

    def _nearest_relay(self, role: int) -> int | None:
        """With no reserve left anywhere, a dark relay stands in (an illuminating role matters more than a detour):
        of the role's swarm if it has one, else of any swarm, the nearest to the role's target. Only one that holds
        its own role and is neither a primary nor an anchor (their swarms would lose their place), nor failing."""
        plan = self.plan
        if plan.dark[role]:
            return None  # a relay's role is not worth another relay's
        relays = [int(d) for d in np.flatnonzero(plan.dark & ~plan.standby)
                  if self.role[d] == d and self.in_slot[d] == d and plan.parent[d] != NO_FLS
                  and not len(plan.anchored(int(d))) and int(d) not in self.failed]
        mine = [d for d in relays if self.swarm_of[d] == plan.swarm[role]] or relays
        if not mine:
            return None
        d = np.linalg.norm(plan.positions[mine] - plan.positions[role], axis=1)
        return mine[int(np.argmin(d))]

    def _takeover(self, seq: int, failed: int, standby: int, role: int) -> Takeover:
        """`standby` takes `role` (held by `failed`); before the bookkeeping moves it there."""
        plan = self.plan
        sid = int(plan.swarm[role])
        anchor = int(plan.anchor[role])
        base = assignment_for(plan, role)
        tree: dict = {}
        if self.swarm_of[standby] != sid:  # crossing over: the role's swarm's tree, the standby in its slot
            slots = plan.members(sid)
            now = self.in_slot.copy()
            now[role] = standby
            primary = int(slots[np.flatnonzero(plan.parent[slots] == NO_FLS)[0]])
            tree = {"members": tuple(int(now[m]) for m in slots),
                    "member_targets": tuple(tuple(float(x) for x in plan.positions[m]) for m in slots),
                    "member_parents": tuple(int(now[p]) if p != NO_FLS else NO_FLS for p in plan.parent[slots]),
                    "swarm_anchor": int(self.in_slot[plan.anchor[primary]]) if plan.anchor[primary] != NO_FLS
                    else NO_FLS}
        return Takeover(
            HUB_ID, seq, failed, standby, sid,
            anchor=int(self.in_slot[anchor]) if anchor != NO_FLS else NO_FLS,
            anchor_target=tuple(float(x) for x in plan.positions[anchor]) if anchor != NO_FLS else None,
            anchored=tuple(int(self.in_slot[p]) for p in plan.anchored(role)),
            camera=CAMERA_TYPES[int(plan.camera[role])], landmarks=base.landmarks,
            landmark_targets=base.landmark_targets, **tree)


def hand_over(pool: StandbyPool, failed: list[int], publish: Callable[[Takeover], None],
              next_seq: Callable[[], int], say: Callable[[str], None]) -> None:
    """The hub's part: FLSs `failed` were just found failed; publish the takeovers and say them in one line."""
    vacant = len(pool.vacant)
    notices = pool.fail(failed, next_seq)
    for notice in notices:
        publish(notice)
    takeovers = [t for t in notices if t.standby >= 0]
    if takeovers:
        say(f"replaced: {len(takeovers)} failed FLS(s) by standbys: "
            + ", ".join(f"{t.failed}->{t.standby}" for t in takeovers))
    if len(takeovers) < len(notices):
        say("reserves lost: " + ", ".join(str(t.failed) for t in notices if t.standby < 0))
    if len(pool.vacant) > vacant:
        say(f"vacant: no standby left for {len(pool.vacant) - vacant} role(s): "
            + ", ".join(map(str, pool.vacant[vacant:])))
