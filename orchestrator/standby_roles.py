"""Who holds which slot after takeovers, as the hub tells it and learns it back (issue 11).

A takeover (orchestrator.standby) swaps ids in the swarm's FLS-tree, so `StandbyPool.in_slot` (plan slot -> the id
the cores have there) and `StandbyPool.role` (FLS -> the slot it holds) say every FLS's assignment as it stands:
`role_of` writes it as a `Role` record. Three uses:

- An FLS comes back (a restarted agent process, a repaired link) after a standby took its role: it stands down to
  the slot its id holds now in its swarm's tree, the standby's old one, so it becomes a reserve there (placed,
  localized and available as the others; a dark relay's detour spot when a relay stood in). When a reserve of another
  swarm took its role its id holds no slot; it takes the slot such a reserve left (`come_back`). The hub puts its
  `Role` on `role/<fid>`, and its mates', whose tree or vacant slots changed.
- An FLS that joins after takeovers got the plan's assignment from `plan/fls/<fid>`: its `Role` corrects it.
- A restarted hub knows no takeover. The agents do: each answers `held/<fid>` with its `Role`, and `learn` rebuilds
  the pool from those answers. The agents are asked, not a file of the hub's: they are what flies, a hub may restart
  elsewhere or without `--record`, and a takeover the hub published just before it died is held by the cores but
  would be missing from anything the hub wrote. A failed FLS answers nothing; its mates' trees say where its id sits.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Iterable, Sequence

import numpy as np

from agent.protocol import HUB_ID, Role, Vec3
from orchestrator.assignments import ORIGIN, assignment_for
from orchestrator.standby import StandbyPool
from planner.plan import NO_FLS, Plan


def role_of(pool: StandbyPool, fid: int, dispatchers: Sequence[Vec3] = ORIGIN, seq: int = 0) -> Role:
    """FLS `fid`'s assignment as its core holds it after every takeover so far (its slot's, with the ids the cores
    have in each slot), and the members of its swarm whose slots do not count (held by an FLS that holds another
    slot: a failed FLS in a standby's old slot, a reserve that crossed over; a reserve's slot whose holder failed).
    `fid` must hold a slot."""
    plan, held = pool.plan, pool.in_slot
    slot = int(pool.role[fid])
    base = assignment_for(plan, slot, dispatchers)
    own = assignment_for(plan, fid, dispatchers)

    def now(f: int) -> int:
        return int(held[f]) if f != NO_FLS else NO_FLS

    return Role(HUB_ID, seq, fid=fid, sid=base.sid, target=base.target, dark=own.dark, parent=now(base.parent),
                children=tuple(map(now, base.children)), anchor=now(base.anchor), anchor_target=base.anchor_target,
                anchored=tuple(map(now, base.anchored)), camera=base.camera, members=tuple(map(now, base.members)),
                member_targets=base.member_targets, member_parents=tuple(map(now, base.member_parents)),
                dispatcher=own.dispatcher, dispatch_index=own.dispatch_index, swarm_anchor=now(base.swarm_anchor),
                landmarks=base.landmarks, landmark_targets=base.landmark_targets,
                vacant=tuple(now(m) for m in base.members
                             if pool.role[held[m]] != m or (plan.standby[m] and held[m] in pool.failed)))


def holds_plan_role(pool: StandbyPool, fid: int, dispatchers: Sequence[Vec3] = ORIGIN) -> bool:
    """Whether FLS `fid`'s assignment is still the plan's, with no vacant slot in its swarm (no `Role` needed)."""
    role = role_of(pool, fid, dispatchers)
    return not role.vacant and role.assignment() == assignment_for(pool.plan, fid, dispatchers)


def come_back(pool: StandbyPool, fid: int) -> int | None:
    """FLS `fid` is here again: the slot it holds now (still its own, the one its id holds in its swarm's tree, or
    one a crossing reserve left); None when every slot is held. Bookkeeping as a takeover's: it is a reserve again
    if the slot is a reserve's, and a role left vacant is vacant no more."""
    plan = pool.plan
    pool.failed.discard(fid)
    slot = int(pool.role[fid])
    if slot == NO_FLS or pool.in_slot[slot] != fid:
        slot = _free_slot(pool, fid)
        if slot is None:
            return None
        pool.role[fid], pool.in_slot[slot], pool.swarm_of[fid] = slot, fid, plan.swarm[slot]
    if slot in pool.vacant:
        pool.vacant.remove(slot)
    if plan.standby[slot]:
        pool.reserves.add(fid)
    return slot


def _free_slot(pool: StandbyPool, fid: int) -> int | None:
    """The slot FLS `fid`'s id holds in its swarm's tree; else the slot nearest its planned spot that its holder
    left for another swarm (a reserve crossing over), which its swarm's cores keep, vacant."""
    plan, held = pool.plan, pool.in_slot
    mine = [int(q) for q in plan.members(int(pool.swarm_of[fid])) if held[q] == fid]
    if mine:
        return mine[0]
    left = [q for q in range(plan.fls_count)
            if pool.role[held[q]] != q and pool.swarm_of[held[q]] != plan.swarm[q]]
    if not left:
        return None
    return left[int(np.argmin(np.linalg.norm(plan.positions[left] - plan.positions[fid], axis=1)))]


def learn(pool: StandbyPool, held: Iterable[Role], here: Iterable[int] = ()) -> int:
    """A restarted hub's pool from the agents' answers to `held/*` (each FLS's `Role`): every answering FLS holds
    the slot its own record names; every other slot holds what most of its swarm-mates' records say, and an id they
    call vacant there holds no slot (a failed FLS whose role a standby took). Records that do not fit the plan (not
    its swarm's slots and targets) are dropped; returns how many were. `here`: the FLSs whose tokens are alive."""
    plan = pool.plan
    claims: dict[int, int] = {}
    views: dict[int, Counter[int]] = {}
    vacant: set[int] = set()
    dropped = 0
    for record in held:
        slot = slot_in_plan(plan, record)
        if slot is None:
            dropped += 1
            continue
        claims[record.fid] = slot
        for q, f in zip(plan.members(record.sid), record.members, strict=True):
            views.setdefault(int(q), Counter())[f] += 1
        vacant.update(record.vacant)
    for q, votes in views.items():
        pool.in_slot[q] = votes.most_common(1)[0][0]
    for q in views:
        f = int(pool.in_slot[q])
        if f not in claims:
            pool.role[f] = NO_FLS if f in vacant else q
            pool.swarm_of[f] = plan.swarm[q]
    for f, q in claims.items():
        pool.role[f], pool.in_slot[q], pool.swarm_of[f] = q, f, plan.swarm[q]
    # Only an FLS that is here can take a role (one here that did not answer holds what its mates say); one that is
    # not is as good as failed until it joins (`come_back`)
    present = set(claims) | set(here)
    pool.reserves = {f for f in present if holds_slot(pool, f) and plan.standby[pool.role[f]]}
    pool.failed = set(range(plan.fls_count)) - present
    return dropped


def slot_in_plan(plan: Plan, record: Role) -> int | None:
    """The plan slot `record`'s FLS holds, or None if the record does not describe a swarm of `plan`."""
    if not (0 <= record.fid < plan.fls_count and 0 <= record.sid < plan.swarm_count):
        return None
    slots = plan.members(record.sid)
    if len(record.members) != len(slots) or not all(0 <= f < plan.fls_count for f in record.members):
        return None
    if not np.allclose(np.array(record.member_targets), plan.positions[slots], atol=1e-9):
        return None
    return int(slots[record.members.index(record.fid)])


def stand_down(pool: StandbyPool, joined: Iterable[int], alive: frozenset[int], publish: Callable[[Role], None],
               next_seq: Callable[[], int], say: Callable[[str], None], dispatchers: Sequence[Vec3] = ORIGIN) -> None:
    """FLSs `joined` joined after the deploy (late, or back): each holds the slot `come_back` gives it. A `Role`
    tells each one whose assignment is not the plan's (it was given the plan's, or held another before it failed),
    and the mates (alive) of each whose slot changed (its slot counts again, or its id is new in the tree)."""
    told: set[int] = set()
    moved: list[str] = []
    for f in sorted(joined):
        before = int(pool.role[f])
        slot = come_back(pool, f)
        if slot is None:
            say(f"no slot: FLS {f} came back after a standby took its role and every slot is held")
            continue
        if not holds_plan_role(pool, f, dispatchers):
            told.add(f)
        if slot != before:
            moved.append(f"{f}->{slot}")
            told.update(int(m) for m in np.flatnonzero(pool.swarm_of == pool.plan.swarm[slot])
                        if m in alive and holds_slot(pool, int(m)))
    for f in sorted(told):
        publish(role_of(pool, f, dispatchers, next_seq()))
    if moved:
        say(f"stood down: {len(moved)} FLS(s) back after standbys took their roles hold these slots now: "
            + ", ".join(moved))


def holds_slot(pool: StandbyPool, fid: int) -> bool:
    """Whether FLS `fid` holds a slot (its id is in the slot it holds: not a failed FLS whose role was taken)."""
    slot = int(pool.role[fid])
    return slot != NO_FLS and pool.in_slot[slot] == fid
