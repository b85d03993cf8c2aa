"""SwarMer's FLS core (docs/SWARMER.md): sans-IO like `agent.core.FlsCore`, so the same kernel hosts it with the same
bodies, dead reckoning, cameras, sensor models, fields of view and sensor range.

Every FLS starts as a swarm of one (sid = fid) and ignores the plan's swarms and trees; it uses only the targets. An
AVAILABLE FLS broadcasts a challenge (`init`) to FLSs planned within its range; an available FLS of another swarm
answers (`accept`); the challenger commits on the first answer (`ack`). The one with the larger swarm id localizes:
it measures its vector to the other (the anchor) with its camera, once, and it and its whole swarm move by the
correction that makes the vector the planned one (`merge`), taking the anchor's smaller id. Both swarms wait meanwhile
(`waiting`, then `available`), the anchor holding a lease its partner renews. The hub thaws everybody back into
swarms of one now and then (agent.swarmer.thaw), and merging repeats; each round shrinks the error.

Departures from the reference, each for a reason:
- the localizing FLS measures only a partner that has committed: when the responder is the localizing side it
  measures at once (the challenger's `ack` says it is anchored); when the challenger is, it waits for the
  responder's `grant` (the reference measures at once and may aim at a partner that is flying elsewhere);
- it measures with the camera, not by true distance: an anchor out of sight or range (the camera's field of view
  and range, the sensor model's visibility) gives no measurement, the merge is called off (`cancel` to the anchor,
  `available` to its own swarm) and that FLS is not paired with again until the next thaw (a challenge is answered,
  and an answer taken, only from FLSs planned within `reach_m`, the camera's range);
- crossed challenges (two FLSs answer each other's challenge and each takes the other's answer) agree on the roles
  (by swarm id), but the localizing one waits for a grant its anchor never sends: the anchor's `ack` counts as that
  grant (without it both gave up after the lease and, in step on the simulator's clock, crossed again for ever);
- a follower flies a `merge` in any state but busy (the reference drops one that arrives outside WAITING, splitting
  the swarm; a busy member still keeps its old id, as there), and re-enters AVAILABLE when it lands, not while flying;
- timers are the core's own timers on the runtime's clock; one draw per entry into AVAILABLE from `rng`.
"""

from __future__ import annotations

import math
from enum import Enum

import numpy as np

from agent.events import (
    Action,
    Event,
    Measure,
    Measured,
    MessageReceived,
    Move,
    MoveFinished,
    Publish,
    Started,
    StartTimer,
    TimerFired,
)
from agent.protocol import HUB_ID, Assignment, Status, SwarmerMessage
from agent.swarmer.config import SwarmerConfig
from agent.swarmer.members import SwarmMembers
from swarical.portable import length

TICK, RENEW, LEASE, GRANT = "swarmer_tick", "swarmer_renew", "swarmer_lease", "swarmer_grant"
ZERO = (0.0, 0.0, 0.0)


class State(Enum):
    IDLE = "idle"
    DEPLOYING = "deploying"
    AVAILABLE = "available"
    LOCALIZING = "localizing"  # reference BUSY_LOCALIZING
    ANCHOR = "anchor"  # reference BUSY_ANCHOR
    WAITING = "waiting"


class SwarmerCore:
    """One FLS of SwarMer. `handle(event)` returns the actions the runtime carries out, in order."""

    def __init__(self, assignment: Assignment, config: SwarmerConfig, rng: np.random.Generator,
                 members: SwarmMembers | None = None) -> None:
        """`members`: the runtime's registry of who is in which swarm (the subscriptions), kept up to date by `sid`."""
        self.members = members if members is not None else SwarmMembers()
        self._sid = assignment.fid
        self.members.join(assignment.fid, assignment.fid)
        self.assignment = assignment
        self.config = config
        self.rng = rng
        self.fid = assignment.fid
        self.target = np.array(assignment.target, dtype=float)
        self.target_tuple = tuple(float(x) for x in assignment.target)
        self.state = State.IDLE
        self.sid = self.fid
        self.range_m = config.initial_range_m
        self.prob = 1.0
        self.challenge: int | None = None
        self.challenges = 0
        self.acked = False
        self.potential: set[int] = set()  # challengers I answered since I last committed
        self.partner: SwarmerMessage | None = None  # (localizing) my anchor's last message
        self.awaiting: str | None = None  # (localizing) "grant" or "frame"
        self.leases: dict[int, float] = {}  # (anchor) localizing partner -> lease expiry
        self.last_accept = -math.inf
        self.thaw_round = 0
        self.unseen: set[int] = set()  # partners my camera did not see since the last thaw
        self.moving = False
        self.pending_moves: list[np.ndarray] = []
        self.on_landing: list[str] = []  # what to do when the body lands: "fin", "available"
        self.seq = 0
        self.moves = 0
        self.distance_m = 0.0
        self.merges = 0  # merges I localized (as the localizing FLS)
        self.follows = 0
        self.blind = 0  # merges called off: my anchor was out of my camera's sight
        self.lost = 0  # challenges lost: the partner had committed elsewhere or did not grant in time

    @property
    def sid(self) -> int:
        """My swarm id: whose swarm messages I hear."""
        return self._sid

    @sid.setter
    def sid(self, sid: int) -> None:
        self.members.move(self.fid, self._sid, sid)
        self._sid = sid

    # ---- dispatch -------------------------------------------------------------------------------------------------
    def handle(self, event: Event) -> list[Action]:
        kind = type(event)
        if kind is MessageReceived:
            m = event.message
            # The hot path: most challenges reach FLSs that are busy, or of the challenger's swarm (all of it, once the
            # show is one swarm); `_on_init` would refuse both, so they are refused before anything else is looked at.
            if type(m) is not SwarmerMessage or (m.what == "init" and (self.state is not State.AVAILABLE or self.moving
                                                                         or m.sid == self._sid)):
                return []
            return self._on_message(event.now, m)
        if kind is TimerFired:
            return self._on_timer(event.now, event.name)
        if kind is Measured:
            return self._on_measured(event.now, event.target, event.vector)
        if kind is MoveFinished:
            return self._on_landed(event.now)
        if kind is Started:
            return self._on_started()
        return []

    def _on_message(self, now: float, m: SwarmerMessage) -> list[Action]:
        what = m.what
        if m.src == self.fid or (m.dest >= 0 and m.dest != self.fid):
            return []
        if what == "thaw":
            return self._on_thaw(now, m) if m.src == HUB_ID else []
        if self.state in (State.IDLE, State.DEPLOYING):
            return []
        if m.dest_sid >= 0 and m.dest_sid != self.sid:
            return []
        handler = _HANDLERS.get(what)
        return handler(self, now, m) if handler is not None else []

    # ---- deployment, ticks, landing ------------------------------------------------------------------------------
    def _on_started(self) -> list[Action]:
        if self.state is not State.IDLE:
            return []
        self.state = State.DEPLOYING
        return [self._status(), *self._move(self.target - np.array(self.assignment.dispatcher, dtype=float))]

    def _on_landed(self, now: float) -> list[Action]:
        self.moving = False
        if self.pending_moves:  # a merge came in flight: fly it now
            v = np.sum(self.pending_moves, axis=0)
            self.pending_moves.clear()
            return self._move(v)
        out: list[Action] = []
        if self.state is State.DEPLOYING:
            out += [self._status(), StartTimer(TICK, self.config.tick_s)]
            self.on_landing.append("available")
        todo, self.on_landing = self.on_landing, []
        if "fin" in todo and self.partner is not None:
            out.append(self._send("fin", dest=self.partner.src))
            self.partner = None
        if "available" in todo or self.state is State.LOCALIZING:
            out += self._enter_available(now)
        return out

    def _on_timer(self, now: float, name: str) -> list[Action]:
        if name == TICK:
            out: list[Action] = [StartTimer(TICK, self.config.tick_s)]
            if self.state in (State.AVAILABLE, State.WAITING) and not self.moving and not self.on_landing:
                out += self._enter_available(now)
            return out
        if name == RENEW and self.state is State.LOCALIZING and self.partner is not None:
            return [self._send("renew", dest=self.partner.src), StartTimer(RENEW, self.config.renew_s)]
        if name == LEASE and self.state is State.ANCHOR:
            return self._purge_leases(now)
        if name == GRANT and self.state is State.LOCALIZING and self.awaiting == "grant":
            self.lost += 1
            return self._call_off(now)
        return []

    # ---- challenges ------------------------------------------------------------------------------------------------
    def _enter_available(self, now: float) -> list[Action]:
        """Reference AVAILABLE entry: with probability p, a new challenge, its range grown if the last went
        unanswered."""
        self.state = State.AVAILABLE
        self.challenge = None
        if self.rng.random() > self.prob:
            return []
        c = self.config
        if not self.acked and self.range_m < c.max_range_m:
            self.range_m = min(self.range_m + c.range_step_m, c.max_range_m)
        self.acked = False
        self.challenges += 1
        self.challenge = self.challenges
        return [self._send("init", challenge=self.challenge, range_m=self.range_m)]

    def _free(self) -> bool:
        return self.state is State.AVAILABLE and not self.moving and not self.on_landing

    def _reachable(self, m: SwarmerMessage, range_m: float) -> bool:
        """Planned within `range_m` and the camera's reach, and not a partner my camera failed to see."""
        if m.src in self.unseen:
            return False
        dx, dy, dz = (self.target_tuple[0] - m.target[0], self.target_tuple[1] - m.target[1],
                      self.target_tuple[2] - m.target[2])
        return dx * dx + dy * dy + dz * dz <= min(range_m, self.config.reach_m) ** 2

    def _on_init(self, now: float, m: SwarmerMessage) -> list[Action]:
        if not self._free() or m.sid == self.sid or now - self.last_accept < self.config.accept_gap_s:
            return []
        if not self._reachable(m, m.range_m):
            return []
        self.last_accept = now
        self.potential.add(m.src)
        return [self._send("accept", dest=m.src, dest_sid=m.sid, challenge=m.challenge)]

    def _on_accept(self, now: float, m: SwarmerMessage) -> list[Action]:
        if not self._free() or self.challenge is None or m.challenge != self.challenge or m.sid == self.sid:
            return []
        if not self._reachable(m, math.inf):
            return []
        self.acked = True
        self.challenge = None
        out = [self._send("ack", dest=m.src, dest_sid=m.sid, challenge=m.challenge), *self._refuse_others(m.src)]
        if m.sid < self.sid:  # I localize, once the responder has committed (its grant)
            return out + self._begin_localizing(now, m, awaiting="grant")
        return out + self._become_anchor(now, m.src, grant=False)

    def _on_ack(self, now: float, m: SwarmerMessage) -> list[Action]:
        if (self.state is State.LOCALIZING and self.awaiting == "grant" and self.partner is not None
                and m.src == self.partner.src):  # crossed challenges (each took the other's answer): its ack
            self.partner = m                     # commits it as my anchor, as its grant would
            return self._measure_partner()
        if m.src not in self.potential:
            return []
        if not self._free() or m.sid == self.sid:  # busy meanwhile, or one swarm now: the challenger loses it
            self.potential.discard(m.src)
            return [self._send("cancel", dest=m.src, dest_sid=m.sid)]
        out = self._refuse_others(m.src)
        if m.sid < self.sid:  # the challenger is committed as my anchor (it acked): measure it now
            return out + self._begin_localizing(now, m, awaiting="frame")
        return out + self._become_anchor(now, m.src, grant=True)

    def _refuse_others(self, chosen: int) -> list[Action]:
        others = sorted(self.potential - {chosen})
        self.potential.clear()
        return [self._send("cancel", dest=f) for f in others]

    # ---- the localizing side ---------------------------------------------------------------------------------------
    def _begin_localizing(self, now: float, partner: SwarmerMessage, awaiting: str) -> list[Action]:
        self.state = State.LOCALIZING
        self.partner = partner
        self.awaiting = awaiting
        out = [self._send("waiting", dest_sid=self.sid)]
        if awaiting == "grant":
            return [*out, StartTimer(GRANT, self.config.lease_s)]
        return out + self._measure_partner()

    def _measure_partner(self) -> list[Action]:
        self.awaiting = "frame"
        return [self._send("renew", dest=self.partner.src), StartTimer(RENEW, self.config.renew_s),
                Measure(self.partner.src)]

    def _on_grant(self, now: float, m: SwarmerMessage) -> list[Action]:
        if self.state is State.LOCALIZING and self.awaiting == "grant" and m.src == self.partner.src:
            self.partner = m
            return self._measure_partner()
        return []

    def _on_measured(self, now: float, target: int, vector: np.ndarray | None) -> list[Action]:
        """The localizing FLS's one measurement of its anchor: merge, or (out of sight) call it off."""
        p = self.partner
        if self.state is not State.LOCALIZING or self.awaiting != "frame" or p is None or target != p.src:
            return []
        self.awaiting = None
        if vector is None:
            self.blind += 1
            self.unseen.add(p.src)
            return self._call_off(now)
        v = (self.target - np.array(p.target)) + np.asarray(vector, dtype=float)
        old, self.sid = self.sid, p.sid
        self.prob /= self.config.prob_decay
        self.merges += 1
        out = [self._send("merge", dest_sid=old, challenge=p.sid, vector=_vec(v))]
        if length(v) > self.config.min_move_m:
            self.on_landing.append("fin")
            return out + self._move(v)
        out.append(self._send("fin", dest=p.src))
        self.partner = None
        return out + self._enter_available(now)

    def _call_off(self, now: float) -> list[Action]:
        """The merge will not happen: release my anchor and my swarm."""
        partner, self.partner, self.awaiting = self.partner, None, None
        out = [self._send("cancel", dest=partner.src)] if partner is not None else []
        out.append(self._send("available", dest_sid=self.sid))
        return out + self._enter_available(now)

    # ---- the anchor side -------------------------------------------------------------------------------------------
    def _become_anchor(self, now: float, partner: int, grant: bool) -> list[Action]:
        self.leases[partner] = now + self.config.lease_s
        out: list[Action] = [self._send("grant", dest=partner)] if grant else []
        if self.state is not State.ANCHOR:
            self.state = State.ANCHOR
            out += [self._send("waiting", dest_sid=self.sid), StartTimer(LEASE, self.config.lease_s)]
        return out

    def _on_renew(self, now: float, m: SwarmerMessage) -> list[Action]:
        if self.state is State.ANCHOR and m.src in self.leases:
            self.leases[m.src] = now + self.config.lease_s
        return []

    def _on_release(self, now: float, m: SwarmerMessage) -> list[Action]:
        """`fin` or `cancel` from my partner: its lease ends. A `cancel` to a challenger still waiting for the
        responder's grant means the challenge is lost."""
        if self.state is State.ANCHOR and self.leases.pop(m.src, None) is not None:
            self.lost += m.what == "cancel"
            return self._purge_leases(now)
        if (m.what == "cancel" and self.state is State.LOCALIZING and self.partner is not None
                and m.src == self.partner.src and self.awaiting == "grant"):
            self.lost += 1
            self.partner = None  # it refused: nothing to cancel back
            return self._call_off(now)
        return []

    def _purge_leases(self, now: float) -> list[Action]:
        self.leases = {f: t for f, t in self.leases.items() if t > now}
        if self.leases:
            return [StartTimer(LEASE, min(self.leases.values()) - now)]
        out = [self._send("available", dest_sid=self.sid)]
        return out + self._enter_available(now)

    # ---- the swarms ------------------------------------------------------------------------------------------------
    def _on_waiting(self, now: float, m: SwarmerMessage) -> list[Action]:
        if self.state is State.AVAILABLE:
            self.state = State.WAITING
            self.challenge = None
        return []

    def _on_available(self, now: float, m: SwarmerMessage) -> list[Action]:
        if self.state is State.WAITING and not self.moving and not self.on_landing:
            return self._enter_available(now)
        return []

    def _on_merge(self, now: float, m: SwarmerMessage) -> list[Action]:
        """My swarm's localizing FLS merged it into swarm `m.challenge`: fly its correction, take the new id."""
        if self.state in (State.LOCALIZING, State.ANCHOR):
            return []  # busy: keep the old id (the swarm splits; later merges mend it)
        self.sid = m.challenge
        self.prob /= self.config.prob_decay
        self.follows += 1
        self.state = State.WAITING
        self.challenge = None
        v = np.array(m.vector, dtype=float)
        if length(v) <= self.config.min_move_m:
            return [] if self.moving else self._enter_available(now)
        self.on_landing.append("available")
        if self.moving:
            self.pending_moves.append(v)
            return []
        return self._move(v)

    def _on_thaw(self, now: float, m: SwarmerMessage) -> list[Action]:
        """The hub's thaw: back to a swarm of one, a fresh range and probability."""
        if m.challenge <= self.thaw_round:
            return []
        self.thaw_round = m.challenge
        if self.state in (State.IDLE, State.DEPLOYING):
            return []
        self.sid, self.range_m, self.prob, self.acked = self.fid, self.config.initial_range_m, 1.0, False
        self.leases.clear()
        self.potential.clear()
        self.unseen.clear()
        self.partner, self.awaiting, self.challenge = None, None, None
        self.on_landing = [x for x in self.on_landing if x != "fin"]
        if self.moving:
            self.state = State.WAITING
            if "available" not in self.on_landing:
                self.on_landing.append("available")
            return []
        return self._enter_available(now)

    # ---- acting ----------------------------------------------------------------------------------------------------
    def _move(self, v: np.ndarray) -> list[Action]:
        self.moving = True
        self.moves += 1
        self.distance_m += length(v)
        return [Move(np.asarray(v, dtype=float))]

    def _send(self, what: str, dest: int = -1, dest_sid: int = -1, challenge: int = 0, range_m: float = 0.0,
              vector: tuple[float, float, float] = ZERO) -> Publish:
        self.seq += 1
        return Publish(SwarmerMessage(self.fid, self.seq, what, self.sid, dest, dest_sid, challenge, range_m,
                                      self.target_tuple, vector))

    def _status(self) -> Publish:
        self.seq += 1
        return Publish(Status(self.fid, self.seq, self.state.value, 0.0, self.moves, self.distance_m))


def _vec(v: np.ndarray) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


_HANDLERS = {
    "init": SwarmerCore._on_init,
    "accept": SwarmerCore._on_accept,
    "ack": SwarmerCore._on_ack,
    "grant": SwarmerCore._on_grant,
    "renew": SwarmerCore._on_renew,
    "fin": SwarmerCore._on_release,
    "cancel": SwarmerCore._on_release,
    "waiting": SwarmerCore._on_waiting,
    "available": SwarmerCore._on_available,
    "merge": SwarmerCore._on_merge,
}
