"""The FLS core: one FLS's localization state machine, sans-IO (events in, actions out; docs/ARCHITECTURE.md).

It knows its assignment (its target, its swarm's FLS-tree and targets, its anchor or the primaries it anchors) and
what its camera measures and its swarm-mates send. It never sees a clock, a socket or a true position, so the
simulator, the Zenoh node and `hub replay --redrive` host the very same object (agent.runtime.kernel).

Read `states.py` first (phases and transitions), then `handle` below (which event goes where), then
`agent/techniques/base.py` (where techniques differ) and `agent/rules/` (the named rules, one file each).

One localization: measure (one camera frame, `MeasureBatch`), compute a correction (`agent.tree_poses`), publish the
pose, move. The technique decides when a primary localizes against its anchor and moves its swarm (`Follow`), and who
notifies whom; `CoreConfig` (agent.config) holds every option, reference-mode departures and rules alike.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from agent import techniques  # (the module: agent.techniques imports agent.core for its states)
from agent.body import DEAD_RECKONING_DEG, flight_time
from agent.compiled import frame_rows
from agent.config import CoreConfig
from agent.core.pose_delivery import DEBOUNCE, LANDING_MARGIN_S, PoseDelivery
from agent.core.states import IN_SHOW, UNKNOWN_CORRECTION, Look, Phase, transition
from agent.core.swarm_view import SwarmRows, SwarmView
from agent.events import (
    Action,
    Event,
    MeasureBatch,
    Measured,
    MeasuredBatch,
    MessageReceived,
    Move,
    MoveFinished,
    Publish,
    Started,
    StartTimer,
    TimerFired,
)
from agent.protocol import Assignment, Follow, Message, Notify, Pose, Role, Status, Takeover
from agent.rules.astray_excused import AstrayTimes
from agent.rules.blind_members import swarm_settled
from agent.rules.dead_band import DeadBand
from agent.rules.derived_edge import derived_parent_edge
from agent.rules.fallback_mates import fallback_mates
from agent.rules.frame_average import FrameAverager
from agent.rules.heard_loss import HeardLoss
from agent.rules.hold_at_parent import searches_on
from agent.rules.landmarks import landmark_correction
from agent.rules.latency_damping import latency_gain
from agent.rules.latency_debounce import LatencyWatch
from agent.rules.lateness_debounce import TimerLateness
from agent.rules.leash import leashed
from agent.rules.quiet_backoff import next_tick
from agent.rules.recentre import Recentre
from agent.rules.retries import Retry
from agent.rules.search import HeightSearch
from agent.rules.seen_by_others import Sighted, Sightings, same_sightings
from agent.standby_takeover import crosses, cut_off, forget_slots, reassigned
from agent.tree_poses import (
    NO_MATES,
    CorrectionMemo,
    Mates,
    SwarmTree,
    SwarmTrees,
    neighbour_correction,
    tree_path_correction,
)
from agent.vectors import Vec, close
from swarical.portable import length as vector_length

ROOT_SWARM = 0
TICK = "tick"
RETRY_POSE, RETRY_FOLLOW = "retry_pose", "retry_follow"


class FlsCore:
    """One FLS. `handle(event)` returns the actions the runtime must carry out, in order.

    `trees`: the runtime's registry of swarm trees (read-only trees and a shared layout memo per swarm); a core made
    without one builds its own.
    """

    def __init__(self, assignment: Assignment, config: CoreConfig, trees: SwarmTrees | None = None) -> None:
        """`assignment` may be a `Role` (an FLS that joined after takeovers): its vacant slots do not count."""
        vacant = assignment.vacant if isinstance(assignment, Role) else ()
        a = assignment.assignment() if isinstance(assignment, Role) else assignment
        self.config = config
        self.technique = techniques.make_technique(config.technique)
        self.trees = trees if trees is not None else SwarmTrees()
        self._adopt(a)
        self.deploy_length_m = vector_length(self.target - np.array(a.dispatcher, dtype=float))
        self.tree_rule = config.intra_rule == "tree_path"
        self.relocalizes = config.relocalize_on_pose and self.technique.relocalizes_on_pose(config)
        self.watches_latency = config.debounce_per_latency > 0.0 or config.latency_damping_s > 0.0
        # The phase and the two facets of the hardware (states.py).
        self.phase = Phase.IDLE
        self.moving = False
        self.flight_ends = 0.0  # when my last flight's body lands (`moving` ends only when I hear that it has)
        self.looking: Look | None = None
        self.measured_targets: tuple[int, ...] = ()
        # What I know of my swarm in this epoch, and what others' frames said of me (rule "seen by others").
        self.epoch = 0
        self.view = self._join_view()
        self._mark_block()
        self.view.anchored_on(a.anchor if self.is_primary else -1)
        self.sightings = Sightings()
        self.astray = False  # nothing I see relates me to my primary
        self.looking_for = -1  # primary: the anchor it cannot see and asks its swarm to look for
        self.find_fid = -1  # member: what my primary asked us to look for
        self.find_asked = False  # my primary asked (again) for its anchor since I last reported it
        # My own record.
        self.seq = 0
        self.moves = 0
        self.distance_m = 0.0
        self.landed_at = 0.0
        self.last_correction = UNKNOWN_CORRECTION
        self.settled = False  # my last correction was below the threshold (a dead band holds me there)
        self.intra_moves = 0  # reference: moves since I last converged (the 5-move count)
        # Intents: what to do once the body lands or the camera is free.
        self.pending_localize = False
        self.pending_follow: list[np.ndarray] = []
        self.after_move_notify = False
        self.need_fallback = True
        self.debounce_armed = False
        # Rules with state of their own.
        reach = config.search_reach * self.deploy_length_m
        self.search = HeightSearch(config.search_step_m, config.search_dwell_s, reach)
        self.swarm_search = HeightSearch(config.search_step_m, config.search_dwell_s, reach)  # primary: my swarm's
        self.own_moves = np.zeros(3)  # rules "recentre" and "leash": my own moves since I landed
        self.leash_m = config.leash_reach * math.tan(math.radians(DEAD_RECKONING_DEG)) * self.deploy_length_m
        self.recentre = Recentre()  # (a primary's)
        self.astray_times = AstrayTimes()  # (a primary's) rule "long astray excused"
        self.band = DeadBand(config.deadband_moves)
        self.inter_band = DeadBand(config.deadband_moves)
        self.inter_settled = False  # (primary) my swarm has been placed against its anchor at least once
        self.averager = FrameAverager(config.average_frames, config.settle_sigmas)
        self.tick_delay = config.tick_s  # rule "quiet back-off"
        # rules "debounce by latency" and "damp by latency"
        self.latency = LatencyWatch(self.tree.size, self.view.rows.latency, self.view.row)
        self.lateness = TimerLateness()  # rule "debounce by lateness"
        self.last_v: np.ndarray | None = None
        # What I last broadcast (a pose that says nothing new is not sent).
        self.last_pose: Vec | None = None
        self.last_pose_time = -math.inf
        self.last_pose_flags: tuple[bool, bool] | None = None  # (settled, astray) as last broadcast
        self.last_sighted: Sighted = []
        # Inter-swarm rounds.
        self.notified = False
        self.notified_at = -math.inf
        self.notify_pending = False
        self.last_notify_time = -math.inf
        self.last_inter_time = -math.inf
        # Rule "retries": my last pose and FOLLOW go out again; copies of others' are recognised and ignored.
        self.pose_retry = Retry(RETRY_POSE, config.retries, config.retry_s)
        self.follow_retry = Retry(RETRY_FOLLOW, config.retries, config.retry_s)
        self.heard_loss = HeardLoss(config.lossy_above)  # rule "heard loss": retries and damping while poses go missing
        self.poses_sent = 0
        self.followed_epoch = 0  # the epoch of the last FOLLOW I flew (a pose may tell me of a newer epoch first)
        self.vacated = self._slots(vacant)  # swarm slots of failed FLSs whose roles standbys took

    def _adopt(self, a: Assignment) -> None:
        """Take assignment `a`: at the start, and when a standby takes a failed FLS's role (`_on_takeover`)."""
        self.assignment = a
        self.fid, self.sid = a.fid, a.sid
        self.layouts = self.trees.get(a.members, a.member_parents, a.member_targets)
        self.tree = self.layouts.tree
        if hasattr(self, "view"):  # a takeover: my tree changed under my view (a new core's block waits for its view)
            self._mark_block()
        self.me = self.tree.index[a.fid]
        self.memo = CorrectionMemo()
        self.target = np.array(a.target, dtype=float)
        self.is_primary = a.parent < 0
        self.in_root_swarm = a.sid == ROOT_SWARM
        self.has_anchor = a.anchor >= 0
        self.anchor_offset = (np.array(a.anchor_target, dtype=float) - self.target
                              if a.anchor_target is not None else None)
        self.parent_offset = (self.tree.targets[self.tree.index[a.parent]] - self.target if a.parent >= 0 else None)
        self.fallbacks = fallback_mates(self.tree, self.me, self.config.fallback_mates,
                                        self.config.descendant_fallbacks)
        self.fallback_fids = np.array(self.fallbacks, dtype=np.int64)
        self.fallback_slots = np.array([self.tree.index[f] for f in self.fallbacks], dtype=np.int64)

    # ---- dispatch: which event goes where ---------------------------------------------------------------------
    def handle(self, event: Event) -> list[Action]:
        kind = type(event)
        if kind is MessageReceived:
            msg = event.message
            if type(msg) is Pose:
                return self._on_pose(event.now, msg)
            return self._on_message(event.now, msg)
        if kind is MeasuredBatch:
            return self._on_frame(event.now, event.vectors)
        if kind is TimerFired:
            return self._on_timer(event.now, event.name)
        if kind is MoveFinished:
            return self._on_move_finished(event.now)
        if kind is Started:
            return self._on_started(event.now)
        if kind is Measured:
            vectors = np.full((1, 3), np.nan) if event.vector is None else np.asarray(event.vector).reshape(1, 3)
            return self._on_frame(event.now, vectors)
        raise TypeError(f"not an FLS core event: {event!r}")

    def _on_message(self, now: float, msg: Message) -> list[Action]:
        kind = type(msg)
        if kind is Follow:
            if msg.sid == self.sid and msg.src != self.fid:
                return self._on_follow(now, msg)
            return []
        if kind is Takeover:
            return self._on_takeover(now, msg)
        if kind is Role:
            return self._on_role(now, msg)
        if isinstance(msg, Notify) and msg.dest == self.fid:  # (RSF's `RoundNotify` too)
            if msg.scope == "internal":
                return self.technique.on_internal_notify(self, now, msg)
            self.notified = True
            self.notified_at = now
            return self._localize(now)
        return []

    # ---- phases -------------------------------------------------------------------------------------------------
    def _on_started(self, now: float) -> list[Action]:
        if self.phase is not Phase.IDLE:
            return []
        self.phase = transition(self.phase, "started")
        out: list[Action] = [self._status()]
        out += self.move(self.target - np.array(self.assignment.dispatcher, dtype=float), now)
        return out

    def _on_move_finished(self, now: float) -> list[Action]:
        self.moving = False
        self.landed_at = now
        self.view.set_motion(self.me, None)
        out: list[Action] = []
        if self.phase is Phase.DEPLOYING:
            self.phase = transition(self.phase, "landed")
            out.append(self._status())
            out.append(StartTimer(TICK, self.config.tick_s))
            self.pending_localize = True
        if self.pending_follow:
            v = np.sum(self.pending_follow, axis=0)
            self.pending_follow.clear()
            self.pending_localize = True
            return out + self.move(v, now)
        if self.after_move_notify:
            self.after_move_notify = False
            out += self.notify_down(now, internal=True, force=True)
        if self.pending_localize:
            self.pending_localize = False
            out += self._localize(now)
        return out

    def release(self) -> None:
        """Leave reference waiting mode (the FOLLOW that ends it came, or I localized against my anchor)."""
        if self.phase is Phase.WAITING:
            self.phase = transition(self.phase, "released")

    def _on_timer(self, now: float, name: str) -> list[Action]:
        if name == DEBOUNCE:
            self.debounce_armed = False
            self.lateness.fired(now)
            return self._localize(now)
        if name == RETRY_POSE:
            return self.pose_retry.fire()
        if name == RETRY_FOLLOW:
            return self.follow_retry.fire()
        if name != TICK:
            return []
        out: list[Action] = []
        if self.config.periodic_tick:
            out.append(StartTimer(TICK, self.config.tick_s))
        return out + self._localize(now)

    # ---- what swarm-mates send ----------------------------------------------------------------------------------
    @staticmethod
    def deliver_pose(receivers: list[FlsCore], now: float, msg: Pose) -> list[tuple[int, list[Action]]]:
        """`handle(MessageReceived(now, msg))` on every receiver in turn, for a runtime that hands one broadcast to
        several swarm-mates at once: what depends on the message only is worked out once, and the receivers' rows of
        their swarm's `SwarmRows` are updated in one array operation each. Returns (index in `receivers`, actions)
        for each receiver with actions, in order."""
        if len(receivers) == 1:
            actions = receivers[0]._on_pose(now, msg)
            return [(0, actions)] if actions else []
        delivery = PoseDelivery(now, msg, FlsCore._pose_news(now, msg))
        if _one_block(receivers, receivers[0].block):
            return delivery.to(receivers, list(range(len(receivers))))  # one swarm's block (the usual case)
        # (a takeover gives the cores of a swarm their new tree one by one: meanwhile they look members up in two)
        blocks: dict[int, list[int]] = {}
        for i, core in enumerate(receivers):
            blocks.setdefault(id(core.block), []).append(i)
        out: list[tuple[int, list[Action]]] = []
        for which in blocks.values():
            out += delivery.to([receivers[i] for i in which], which)
        return sorted(out, key=lambda item: item[0])

    @staticmethod
    def _pose_news(now: float, msg: Pose) -> tuple[float, np.ndarray | None, float]:
        if msg.motion is None:
            return 0.0, None, 0.0
        mx, my, mz = msg.motion
        flight = flight_time(math.sqrt(mx * mx + my * my + mz * mz))
        at = now if msg.at is None else msg.at
        return now + flight + LANDING_MARGIN_S, np.array(msg.motion), at + flight

    def _mark_heard(self, msg: Pose) -> list[Action]:
        k = self.tree.index.get(msg.src)
        if k is not None and msg.sid == self.sid and msg.epoch >= self.epoch:
            self.view.heard[k] = True
        return []

    def _on_pose(self, now: float, msg: Pose) -> list[Action]:
        if not self.tree_rule:  # the reference only needs to know who was heard
            return self._mark_heard(msg)
        out = PoseDelivery(now, msg, self._pose_news(now, msg)).to([self], [0])
        return out[0][1] if out else []

    def _on_follow(self, now: float, msg: Follow) -> list[Action]:
        # Flown already (or a copy, rule "retries"), or a round that moved nothing. A pose of a newer epoch may have
        # told me of this FOLLOW before it came: then I still fly it.
        if msg.epoch < self.epoch or (msg.epoch == self.epoch and (self.followed_epoch >= msg.epoch
                                                                   or msg.vector == (0.0, 0.0, 0.0))):
            self.notify_pending = True  # a round passed without a move (the paper's ISR cascade goes on)
            return []
        if msg.epoch > self.epoch:
            self._new_epoch(msg.epoch)
        self.followed_epoch = msg.epoch
        out: list[Action] = []
        starts_round = self.technique.follow_starts_round
        if starts_round:
            self.notify_pending = True
            if self.config.stop_intra_when_converged and msg.stop:
                self.release()
                self.intra_moves = 0
                out += self.notify_down(now, internal=False, force=True)
        v = np.array(msg.vector, dtype=float)
        if self.technique.stays_out_of_follow(self):
            return out
        if self.moving or self.phase not in IN_SHOW:
            self.pending_follow.append(v)
            return out
        self.pending_localize = starts_round
        return out + self.move(v, now)

    def _on_takeover(self, now: float, msg: Takeover) -> list[Action]:
        """Hot standbys (agent.standby_takeover): a standby takes a failed FLS's role. Whoever's assignment
        names the failed FLS adopts the change and forgets what it knew of the two swarm slots; the standby itself
        flies the planned way from its reserve spot to its new target (once landed, if in flight), then localizes.
        A reserve of another swarm: the role's swarm forgets the failed FLS's slot only, the reserve's old swarm
        vacates its slot, and the reserve takes a view of its new swarm of its own."""
        if msg.standby < 0:  # a vacancy notice: a reserve of my swarm failed; its slot no longer counts
            if msg.sid == self.sid and msg.failed in self.tree.index and msg.failed != self.fid:
                self._vacate(msg.failed)
            return []
        changed = reassigned(self.assignment, msg)
        if changed is None:
            if crosses(msg) and msg.sid != self.sid and msg.standby in self.tree.index:  # my swarm's reserve left
                self._vacate(msg.standby)
            return []
        before = self.tree.index
        old_target, old_sid = self.target, self.sid
        self._adopt(changed)
        if msg.sid != self.sid:
            return []
        if old_sid != self.sid:  # I crossed over: nothing I knew of my old swarm holds here
            self._new_swarm()
        else:
            self.view.take_slot(self.me)
            if not crosses(msg):
                self.vacated |= {before[msg.standby]}  # where the failed FLS's id now sits
            self._forget((before[msg.failed],) if crosses(msg) else (before[msg.failed], before[msg.standby]))
        self.view.anchored_on(self.assignment.anchor if self.is_primary else -1)
        if self.fid != msg.standby:
            self.need_fallback = True
            return []
        return self._fly_to_new_target(now, old_target)

    def _vacate(self, fid: int) -> None:
        """FLS `fid`'s slot in my swarm stays empty: it no longer counts, and what I knew of it is forgotten."""
        k = self.tree.index[fid]
        self.vacated |= {k}
        self._forget((k,))

    def _on_role(self, now: float, msg: Role) -> list[Action]:
        """The hub's word on my assignment as it stands after takeovers (orchestrator.standby_roles): I came back
        after a standby took my role and stand down to the slot my id holds now (a reserve's: I fly there and
        localize as reserves do), or a mate came back and its slot counts again, or I joined after takeovers. The
        slots whose holders changed are forgotten, as a takeover's are."""
        if msg.fid != self.fid:
            return []
        new = replace(msg.assignment(), seq=self.assignment.seq)
        old, old_target = self.assignment, self.target
        if new != old:
            old_members = self.tree.members
            self._adopt(new)
            if new.sid != old.sid or len(new.members) != len(old_members):
                self._new_swarm()
            else:
                self.view.take_slot(self.me)
                self._forget(tuple(k for k, (f, g) in enumerate(zip(old_members, new.members, strict=True))
                                   if f != g or k == self.me))
            self.view.anchored_on(new.anchor if self.is_primary else -1)
            self.need_fallback = True
        self.vacated = self._slots(msg.vacant)
        if np.array_equal(self.target, old_target):
            return []
        return self._fly_to_new_target(now, old_target)

    def role(self) -> Role:
        """My assignment as it stands and my swarm's vacant members (what a restarted hub asks every FLS)."""
        members = self.tree.members
        return Role.of(self.assignment, tuple(members[k] for k in sorted(self.vacated)))

    def _slots(self, fids: tuple[int, ...]) -> frozenset[int]:
        return frozenset(self.tree.index[f] for f in fids)

    def _join_view(self) -> SwarmView:
        """My row in my swarm's block of views (`SwarmRows`), saying which of my rules a batched delivery applies."""
        return SwarmView(self.tree, self.me, SwarmRows.join(self.layouts), self.fid,
                         parent_flight=self.config.parent_flight, watches_latency=self.watches_latency)

    def _mark_block(self) -> None:
        """My token of (my view's rows, my tree, my rule): the cores that hold the same one take a broadcast pose in
        one batch (`deliver_pose`). Marked whenever my view or my tree changes."""
        self.block = self.view.rows.block(self.tree, self.tree_rule)

    def _new_swarm(self) -> None:
        """I crossed over to another swarm (or another slot of it): nothing I knew of my old one holds here."""
        self.view = self._join_view()
        self._mark_block()
        self.latency = LatencyWatch(self.tree.size, self.view.rows.latency, self.view.row)
        self.sightings = Sightings()
        self.vacated = frozenset()
        self.epoch = self.followed_epoch = 0  # its swarm's poses tell me its epoch

    def _fly_to_new_target(self, now: float, old_target: np.ndarray) -> list[Action]:
        """A standby (or an FLS standing down) flies the planned way from its old target to its new one (once
        landed, if in flight), then localizes; one not deployed yet deploys to its new target."""
        if self.phase is Phase.IDLE:
            return []
        self.settled = False
        self.last_pose = None
        self.last_pose_flags = None
        self.pending_localize = True
        v = self.target - old_target
        if self.moving or self.phase not in IN_SHOW:
            self.pending_follow.append(v)
            return []
        return self.move(v, now)

    def _forget(self, slots: tuple[int, ...]) -> None:
        """What my view held of swarm slots `slots` described FLSs that hold them no more."""
        forget_slots(self.view, slots)
        for k in slots:
            self.view.mate_seq[k] = -1
            self.view.rows.loss.forget(self.view.row, k)

    # ---- localization -----------------------------------------------------------------------------------------
    def _localize(self, now: float) -> list[Action]:
        if self.phase not in IN_SHOW or self.moving:
            self.pending_localize = self.phase is not Phase.IDLE
            return []
        if self.looking is not None:
            return []
        c = self.config
        out: list[Action] = [] if c.periodic_tick else [StartTimer(TICK, self.tick_delay)]
        taken = self.technique.round(self, now)
        if taken is not None:
            return out + taken
        if c.stop_intra_when_converged and self.phase is Phase.WAITING:
            return out + self.technique.waiting_round(self, now)
        if not self.tree_rule:
            members = self.tree.members
            targets = tuple(members[k] for k in np.flatnonzero(self.view.heard).tolist() if k != self.me)
            if not targets:
                return out + self._pose(now, None, force=True)
            return out + self.measure(Look.INTRA_REF, targets)
        return out + self._look_at_swarm(now)

    def _look_at_swarm(self, now: float) -> list[Action]:
        """Paper: a frame of my parent, plus (when my parent alone does not relate me to my whole swarm) the fallback
        mates, plus (rule "seen by others") astray mates and my primary's anchor. Never a swarm-mate still on its way
        or in flight: its edge would mix where it was with where it is going."""
        view = self.view
        targets: tuple[int, ...] = ()
        if not self.is_primary:
            up = self.tree.parent[self.me]
            wait = float(view.landing[up]) - now
            if wait > 0:
                return [self.arm_debounce(now, wait)]
            if view.heard[up]:  # heard in this epoch: it has reached the show and flown its swarm's last FOLLOW
                targets = (self.assignment.parent,)
            else:
                view.known[self.me] = False
        if self.need_fallback and self.fallbacks:
            slots = self.fallback_slots
            targets += tuple(self.fallback_fids[view.heard[slots] & (view.landing[slots] <= now)].tolist())
        if self.config.sight_astray_mates:
            if view.astray_mates.any():  # (a settled swarm has none)
                looked = view.astray_mates & (view.landing <= now)
                looked[self.me] = False
                targets += tuple(f for f in self.tree.member_fids[looked].tolist() if f not in targets)
            if self.find_fid >= 0 and self.find_fid not in targets:
                targets += (self.find_fid,)
        if not targets:
            self.measured_targets = ()
            return self._intra_tree(now, np.empty((0, 3)))
        return self.measure(Look.INTRA_TREE, targets)

    def measure(self, look: Look, targets: tuple[int, ...]) -> list[Action]:
        """Take one camera frame of `targets` for `look`."""
        self.looking = look
        self.measured_targets = targets
        return [MeasureBatch(targets)]

    def _on_frame(self, now: float, vectors: np.ndarray) -> list[Action]:
        look, self.looking = self.looking, None
        if look is None or self.phase not in IN_SHOW:
            return []
        if self.moving:  # a FOLLOW started a move meanwhile: this frame is stale
            self.pending_localize = True
            return []
        if look is Look.INTRA_TREE:
            return self._intra_tree(now, vectors)
        if look is Look.INTRA_REF:
            return self._intra_reference(now, vectors)
        if look is Look.INTER:
            return self._inter(now, vectors[0])
        if look is Look.LANDMARKS:  # rule "landmarks": my anchor, through the nearest landmark I see
            v = landmark_correction(vectors, np.array(self.assignment.landmark_targets), self.target)
            return self._inter(now, np.full(3, np.nan) if v is None else v + self.anchor_offset, looked_around=True)
        return self.technique.on_own_frame(self, now, look, vectors)

    def _sort_frame(self, now: float, vectors: np.ndarray) -> tuple[Mates, Sighted]:
        """A frame taken at `now`, its rows: my edge to my parent (into my view), the swarm-mates I relate myself
        through (nearest first, others' sightings of me included) and what I pass on to others (astray mates, my
        primary's anchor). One compiled call (`frame_rows`)."""
        me, view, tree, targets = self.me, self.view, self.tree, self.measured_targets
        of_me = self.sightings.of_me
        more_mates, more = of_me.stacked() if of_me else NO_MATES
        parent_state, parent_row, missing, passed, mates, found = frame_rows(
            np.array(targets, dtype=np.int64), vectors, tree.sorted_fids, tree.fid_slots, self.assignment.parent,
            self.find_fid, view.astray_mates, more_mates, more)
        if missing >= 0:
            raise KeyError(f"FLS {targets[missing]} is not of swarm {self.sid}")
        if parent_state >= 0:
            view.known[me] = parent_state == 1
        if parent_row >= 0:
            view.rel[me] = vectors[parent_row]
            view.measured_at[me] = now
        passed_on = [(targets[i], tuple(vectors[i].tolist())) for i in passed.tolist()] if len(passed) else []
        return (mates, found), passed_on

    def _intra_tree(self, now: float, vectors: np.ndarray) -> list[Action]:
        """Paper: tree-path sums, then (primaries, anchors) the technique's inter-swarm step."""
        c = self.config
        me, view = self.me, self.view
        mates, sighted = self._sort_frame(now, vectors)
        v, own_part, related, with_root = tree_path_correction(self.layouts, me, view.rel, np.array(view.known),
                                                               mates, self.memo)
        self.need_fallback = own_part < self.tree.size
        # Astray: nothing I see relates me to my primary, so I (and whoever relates to me) cannot tell where the swarm
        # is (a primary: I relate myself to nobody, my children cannot see me and I see none of them).
        size = self.tree.size - cut_off(self.tree, self.vacated)
        self.astray = related <= 1 < size if self.is_primary else not with_root  # (a swarm of one is never astray)
        if c.astray_excused_s > 0 and self.is_primary and 2 * related > size:  # rule "long astray excused"
            excused = self.astray_times.long_astray(view.astray_mates, now, c.astray_excused_s)
            size = self.tree.size - cut_off(self.tree, self.vacated | excused)
        whole = related >= c.inter_min_related * size
        noise = 0.0
        if v is not None and self.averager.active:
            averaged = self.averager.add(v)
            if averaged is None:  # rule "average before moving": look again, do not move yet
                return [self.arm_debounce(now, c.debounce_s)]
            v, noise = averaged
        length = vector_length(v) if v is not None else UNKNOWN_CORRECTION
        self.last_correction = max(length - noise, 0.0) if v is not None else length
        settled = 0.0 <= self.last_correction < c.threshold_m or v is None
        # A primary that relates itself to only part of its swarm must not move the swarm: that part may be astray.
        if settled and whole and self._inter_due(now):
            return self._pose(now, None) + self.measure(Look.INTER, (self.assignment.anchor,))
        v, move = self._dead_band(v, length, noise, settled)
        gain = self._gain_under_loss()
        if move and gain != 1.0:  # damped: fly part of it (under loss, stale edges overshoot)
            v = v * gain
        if move and (gain := latency_gain(self.latency.latest_s(), c.latency_damping_s, c.latency_gain)) != 1.0:
            v = v * gain  # rule "damp by latency"
        self._quiet_backoff(v, move, settled)
        searching = searches_on(self.astray, self.moving, bool(view.known[me]), c.search_holds_at_parent)
        up = int(self.tree.parent[me])
        if searching and up >= 0 and not view.astray_mates[up] and view.landing[up] <= now \
                and vector_length(view.rows.motion[view.row, up]) > c.search_step_m:
            self.search.restart_after(float(view.landing[up]), now)
        step = self.search.step(now) if searching else None
        if step is not None:
            v, move = step, True
        elif not self.astray:
            self.search.reset()
        if move and self.leash_m > 0.0 and self.astray and not self.is_primary:  # rule "leash"
            v = leashed(self.own_moves, v, self.leash_m)
        rel_out, derived = self._edge_to_report(mates)
        motion = (float(v[0]), float(v[1]), float(v[2])) if move else None
        if move and (c.recentre_swarm or self.leash_m > 0.0):
            self.own_moves = self.own_moves + v  # (the pose announcing the move says where it ends)
        out = self._pose(now, rel_out, motion=motion, sighted=sighted, derived=derived)
        if settled:
            out += self.technique.on_settled(self, now)
        view.set_motion(me, motion)
        if move:
            view.dead_reckon(me, v)
            out += self.move(v, now)
        return out

    def _gain_under_loss(self) -> float:
        """The fraction of a correction to fly, and (rule "heard loss") the copies to send, as the poses I miss say."""
        c = self.config
        was = self.heard_loss.lossy
        lossy = self.heard_loss.judge(self.view.rows.loss, self.view.row)
        if lossy != was:
            retries = max(c.retries, c.lossy_retries) if lossy else c.retries
            self.pose_retry.retries = self.follow_retry.retries = retries
        return min(c.correction_gain, c.lossy_gain) if lossy else c.correction_gain

    def _dead_band(self, v: np.ndarray | None, length: float, noise: float,
                   settled: bool) -> tuple[np.ndarray | None, bool]:
        """Whether to fly correction `v`. Rule "dead band": once settled, a correction inside the band is flown only
        when the next frame confirms it, so that measurement noise does not keep a converged swarm flying (each move
        costs a dead-reckoning error) while a real offset, which every frame shows alike, is still corrected."""
        c = self.config
        in_band = self.settled and v is not None and length <= c.settled_deadband_m
        self.settled = settled and v is not None
        move = v is not None and length > c.min_move_m + noise
        if in_band and move:
            v, move = self.band.confirm(v)
        else:
            self.band.frame = None
            if not self.settled:
                self.band.moves = 0
        return v, move

    def _quiet_backoff(self, v: np.ndarray | None, move: bool, settled: bool) -> None:
        """Rule "quiet back-off": settled, and this frame gave exactly the last one's answer: look again later. Not for
        primaries and anchors, whose ticks pace the inter-swarm rounds (ISR's root swarm notifies every 500 ms)."""
        same = v is not None and not move and self.last_v is not None and v.tolist() == self.last_v.tolist()  # (as
        # np.array_equal: -0.0 equals 0.0, NaN nothing; 10× cheaper for a 3-vector)
        quiet = settled and same and not self.is_primary and not self.assignment.anchored
        self.tick_delay = next_tick(self.config.tick_s, self.config.quiet_tick_max_s, self.tick_delay, quiet)
        self.last_v = v

    def _edge_to_report(self, mates: Mates) -> tuple[Vec | None, bool]:
        """My edge to my parent as I broadcast it: as measured (a swarm-mate's path sums use measurements, never
        predictions), or (rule "derived edge") derived through swarm-mates when I cannot see my parent; flagged."""
        view = self.view
        if self.is_primary:
            return None, False
        if view.known[self.me]:
            edge = view.rel[self.me].tolist()
            return (edge[0], edge[1], edge[2]), False
        if self.config.derive_edges and mates[0].size:
            measured = np.array(view.known) & ~np.array(view.derived)
            d = derived_parent_edge(self.layouts, self.me, view.rel, measured, zip(*mates, strict=True))
            if d is not None:  # before my move, like a measured edge (receivers dead-reckon it by `motion`)
                return (float(d[0]), float(d[1]), float(d[2])), True
        return None, False

    def _recentring(self) -> np.ndarray | None:
        """Rule "recentre": the move onto my swarm's mean dead-reckoned position, over the members heard and not
        astray, if it is longer than a search step."""
        view = self.view
        return self.recentre.shift(self.me, self.own_moves, view.heard & ~view.astray_mates, self.config.search_step_m)

    def _inter_due(self, now: float) -> bool:
        """Paper HC/ISR: may this primary localize against its anchor now?"""
        c = self.config
        if not (self.is_primary and self.has_anchor):
            return False
        if not self.technique.inter_due(self, now):
            return False
        if not c.swarm_wide_convergence:
            return True
        heard = self.view.heard
        if self.vacated:  # hot standbys: a failed FLS's slot is never heard again, and must not block the swarm
            heard = [h or k in self.vacated for k, h in enumerate(heard)]
        return swarm_settled(heard, self.view.corrections, c.threshold_m, c.blind_members_block)

    def _inter(self, now: float, m: np.ndarray, looked_around: bool = False) -> list[Action]:
        """A primary measured its anchor: move the whole swarm by the correction (paper HC/ISR, reference HC/ISR).
        `looked_around`: `m` came through my landmarks (NaN: I saw none of them either)."""
        c = self.config
        search = None
        if math.isnan(m[0]) and c.sight_astray_mates:
            via = self.technique.anchor_via_mates(self, now)
            if via is None and c.landmarks and self.assignment.landmarks and not looked_around:
                return self.measure(Look.LANDMARKS, self.assignment.landmarks)
            if via is not None:
                m = via
            else:  # nobody sees my anchor: ask my swarm to look, and move the swarm (onto its members' mean
                # dead-reckoned position first, rule "recentre") to the next height of a search
                self.looking_for = self.assignment.anchor
                search = self._recentring() if c.recentre_swarm else None
                if search is None:
                    search = self.swarm_search.step(now)
                if search is None:
                    return self._pose(now, None, force=True) + self.technique.anchor_unseen(self, now)
        elif c.sight_astray_mates:
            self.looking_for = -1
            self.swarm_search.reset()
        if search is None and math.isnan(m[0]):
            if c.ping_invisible_anchor and self.technique.pings_invisible_anchor:
                return [Publish(Notify(self.fid, self._next_seq(), self.assignment.anchor, "inter"))]
            return self.technique.anchor_unseen(self, now)
        v = search if search is not None else m - self.anchor_offset
        self.last_inter_time = now
        out: list[Action] = []
        stop = self.technique.after_anchor_measured(self)
        length = vector_length(v)
        moving = length > c.min_move_m
        if search is None and self.inter_settled and length <= c.inter_deadband_m:
            if moving:
                v, moving = self.inter_band.confirm(v)
        else:
            self.inter_band.frame = None
            if moving:
                self.inter_band.moves = 0
        self.inter_settled = self.inter_settled or search is None
        epoch = self.epoch + 1 if moving else self.epoch
        vec = (float(v[0]), float(v[1]), float(v[2])) if moving else (0.0, 0.0, 0.0)
        follow = Follow(self.fid, self._next_seq(), self.sid, vec, stop, epoch)
        out.append(Publish(follow))
        out += self.follow_retry.arm(follow)
        self.notify_pending = True
        ended = self.technique.after_follow_sent(self, now, moving)
        if ended is not None:
            return out + ended
        if moving:
            self._new_epoch(epoch)
            self.pending_localize = self.technique.follow_starts_round
            out += self.move(v, now)
        return out

    # ---- reference mode (visible-neighbour averaging, waiting mode) -------------------------------------------------
    def _intra_reference(self, now: float, vectors: np.ndarray) -> list[Action]:
        c = self.config
        mates = np.array([self.tree.index[k] for k in self.measured_targets], dtype=np.int64)
        v = neighbour_correction(self.tree, self.me, mates, vectors)
        out: list[Action] = []
        if v is not None:
            length = vector_length(v)
            self.last_correction = length
            converged = (self.intra_moves >= c.converge_moves if c.convergence == "count"
                         else length <= c.threshold_m)
            if converged:
                self.phase = transition(self.phase, "converged")
                self.intra_moves = 0
                out.append(self._status())
            else:
                self.intra_moves += 1
                out += self.move(v, now)
        return self._pose(now, None, force=True) + out

    # ---- acting -------------------------------------------------------------------------------------------------
    def notify_down(self, now: float, internal: bool, force: bool = False) -> list[Action]:
        """Notify the primaries I anchor (inter) and, for RSF rounds, my FLS-tree children (internal)."""
        a = self.assignment
        out: list[Action] = []
        if internal:
            out += [Publish(self.technique.round_notice(self, child)) for child in a.children]
        if not a.anchored:
            return out
        if not force and not internal:
            # Paper ISR: the root swarm's anchors notify whenever converged (at most once a tick), the others once
            # per round of their own swarm.
            if self.in_root_swarm:
                if now - self.last_notify_time < self.config.tick_s:
                    return out
            elif not self.notify_pending:
                return out
        self.notify_pending = False
        self.last_notify_time = now
        return out + [Publish(Notify(self.fid, self._next_seq(), p, "inter")) for p in a.anchored]

    def _pose(self, now: float, rel: Vec | None, force: bool = False, motion: Vec | None = None,
              sighted: Sighted | None = None, derived: bool = False) -> list[Action]:
        """Broadcast my pose to my swarm, unless it says nothing new (unchanged, not moving, heartbeat not due, no new
        sightings to pass on nor a request for them, still as settled or unsettled and as astray as last said: a
        primary waits for that). Every pose makes every swarm-mate localize, so silence is worth keeping."""
        c = self.config
        flags = (0.0 <= self.last_correction < c.threshold_m, self.astray)
        news = bool(sighted) and (self.find_asked or not same_sightings(sighted, self.last_sighted, c.pose_change_m))
        if (not force and motion is None and not news and now - self.last_pose_time < c.heartbeat_s
                and flags == self.last_pose_flags and close(rel, self.last_pose, c.pose_change_m)):
            return []
        self.last_pose, self.last_pose_time, self.last_pose_flags = rel, now, flags
        if sighted:
            self.last_sighted, self.find_asked = sighted, False
        fids = tuple(f for f, _ in sighted) if sighted else ()
        seen_at = tuple(m for _, m in sighted) if sighted else ()
        self.poses_sent += 1
        own = tuple(self.own_moves.tolist()) if c.recentre_swarm else None
        pose = Pose(self.fid, self._next_seq(), self.sid, self.assignment.parent, rel, self.epoch,
                    self.last_correction, motion, derived, self.astray, self.looking_for, fids, seen_at, now,
                    nth=self.poses_sent, own_moves=own)
        return [Publish(pose), *self.pose_retry.arm(pose)]

    def arm_debounce(self, now: float, wait: float) -> StartTimer:
        """My debounce timer, due `wait` from `now`: noted as armed, and when it is due (rule "debounce by lateness"
        measures how late it fires)."""
        self.debounce_armed = True
        self.lateness.armed(now, wait)
        return StartTimer(DEBOUNCE, wait)

    def move(self, v: np.ndarray, now: float) -> list[Action]:
        """Fly `v` from `now`: what was seen before no longer describes where I am."""
        self.moving = True
        self.flight_ends = now + flight_time(vector_length(v))  # my body lands then, whenever I hear of it
        self.band.frame = None
        self.averager.clear()
        self.sightings.of_me.clear()
        self.moves += 1
        self.distance_m += vector_length(v)
        return [Move(np.asarray(v, dtype=float))]

    def _new_epoch(self, epoch: int) -> None:
        """My swarm moved (a FOLLOW of epoch `epoch`): forget what described it where it was."""
        self.epoch = epoch
        self.view.new_epoch(epoch)
        self.sightings.of_anchor.clear()
        self.settled = False
        self.need_fallback = True
        self.averager.clear()
        self.last_pose = None
        self.last_pose_time = -math.inf
        self.last_pose_flags = None

    def _status(self) -> Publish:
        return Publish(Status(self.fid, self._next_seq(), self.phase.value, max(self.last_correction, 0.0),
                              self.moves, self.distance_m))

    def _next_seq(self) -> int:
        self.seq += 1
        return self.seq


def _one_block(receivers: list[FlsCore], block: tuple[SwarmTree, bool]) -> bool:
    """Every receiver holds `block` (`FlsCore._mark_block`). A loop over one attribute, not `all` over a generator of
    three: 0.5 µs instead of 3.0 for a swarm of 53, on every pose delivered."""
    for core in receivers:  # noqa: SIM110 (all() over a generator costs twice as much here)
        if core.block is not block:
            return False
    return True
