"""The FLS core: one FLS's localization state machine, sans-IO (events in, actions out; ARCHITECTURE.md).

It knows its assignment (its target, its swarm's FLS-tree and targets, its anchor or the primaries it anchors) and
what its camera measures and its swarm-mates send. It never sees a clock, a socket or a true position, so the
simulator, the Zenoh node and replay host the very same object.

One localization: measure (one camera frame, `MeasureBatch`), compute a correction (`agent.tree_poses`), publish the
pose, move. The technique (HC, ISR, RSF) decides when a primary localizes against its anchor and moves its swarm
(`Follow`), and who notifies whom; `CoreConfig` (in `agent.config`) holds every reference-mode departure.
"""

from __future__ import annotations

import math

import numpy as np

from agent.body import flight_time
from agent.config import CoreConfig, WorldConfig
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
from agent.protocol import Assignment, Follow, Message, Notify, Pose, Status
from agent.tree_poses import derived_parent_edge, neighbour_correction, swarm_tree, tree_path_correction

__all__ = ["CoreConfig", "FlsCore", "WorldConfig"]

ROOT_SWARM = 0
TICK, DEBOUNCE = "tick", "debounce"
UNKNOWN_CORRECTION = -1.0
LANDING_MARGIN_S = 0.02


class FlsCore:
    """One FLS. `handle(event)` returns the actions the runtime must carry out, in order."""

    def __init__(self, assignment: Assignment, config: CoreConfig) -> None:
        a = assignment
        self.assignment = a
        self.config = config
        self.fid, self.sid = a.fid, a.sid
        self.tree = swarm_tree(a.members, a.member_parents, a.member_targets)
        self.me = self.tree.index[a.fid]
        self.target = np.array(a.target, dtype=float)
        self.deploy_length_m = float(np.linalg.norm(self.target - np.array(a.dispatcher, dtype=float)))
        self.is_primary = a.parent < 0
        self.in_root_swarm = a.sid == ROOT_SWARM
        self.has_anchor = a.anchor >= 0
        self.anchor_offset = (np.array(a.anchor_target, dtype=float) - self.target
                              if a.anchor_target is not None else None)
        self.parent_offset = (self.tree.targets[self.tree.index[a.parent]] - self.target if a.parent >= 0 else None)
        self.fallbacks = self._fallback_mates(config.fallback_mates)
        n = self.tree.size
        # Swarm-mates' latest poses in this epoch (paper) / the swarm-mates heard since the last clear (reference).
        self.rel = np.zeros((n, 3))  # each member's edge to its parent, as last reported (a row each, metres)
        self.known = [False] * n
        self.child_lists = [[int(c) for c in kids] for kids in self.tree.children]
        # Per-member state touched on every received pose: plain lists (cheaper to set one item than numpy arrays).
        self.heard = [k == self.me for k in range(n)]
        self.corrections = [0.0] * n
        self.landing = [0.0] * n  # when a swarm-mate that announced a move should have landed (virtual seconds)
        self.motion: list[tuple[float, float, float] | None] = [None] * n  # each member's announced move in flight
        # Rule "seen by others": members that said they are astray, what others saw of me, and whether I am astray.
        self.astray_mates = [False] * n
        self.astray = False
        self.derived = [False] * n  # whose edge, as last reported, was derived rather than measured
        # Rule "search": my own zigzag while astray; (primary) my swarm's while nobody in it sees my anchor.
        reach = config.search_reach * self.deploy_length_m
        self.search = HeightSearch(config.search_step_m, config.search_dwell_s, reach)
        self.swarm_search = HeightSearch(config.search_step_m, config.search_dwell_s, reach)
        self.looking_for = -1  # primary: the anchor it cannot see and asks its swarm to look for
        self.find_fid = -1  # member: what my primary asked us to look for
        self.anchor_sightings: dict[int, tuple[np.ndarray, float]] = {}  # member k -> (vector k->anchor, when)
        self.sightings: dict[int, np.ndarray] = {}  # member k -> vector from me to k, from k's camera frame
        self.landed_at = 0.0
        self.tree_rule = config.intra_rule == "tree_path"
        self.epoch = 0
        self.seq = 0
        self.state = "idle"
        self.moves = 0
        self.distance_m = 0.0
        self.last_correction = UNKNOWN_CORRECTION
        self.settled = False  # my last correction was below the threshold (a dead band holds me there)
        # Rule "dead band", for my own corrections and (primary) for my swarm's against its anchor.
        self.band = DeadBand(config.deadband_moves)
        self.inter_band = DeadBand(config.deadband_moves)
        self.inter_settled = False  # (primary) my swarm has been placed against its anchor at least once
        self.moving = False
        self.measuring: str | None = None
        self.measured_targets: tuple[int, ...] = ()
        self.pending_localize = False
        self.pending_follow: list[np.ndarray] = []
        self.after_move_notify = False
        self.parent_round_pending = False
        self.need_fallback = True
        self.frames: list[np.ndarray] = []  # corrections of the camera frames taken since my last move
        self.debounce_armed = False
        self.last_pose: tuple[float, float, float] | None = None
        self.last_pose_time = -math.inf
        self.last_pose_flags: tuple[bool, bool] | None = None  # (settled, astray) as last broadcast
        self.tick_delay = config.tick_s  # rule "quiet back-off": grows while frames repeat themselves exactly
        self.last_v: np.ndarray | None = None
        self.last_sighted: list[tuple[int, tuple[float, float, float]]] = []  # sightings as last broadcast
        self.find_asked = False  # my primary asked (again) for its anchor since I last reported it
        self.last_notify_time = -math.inf
        self.last_inter_time = -math.inf
        # Technique state.
        self.notified = False
        self.notified_at = -math.inf
        self.notify_pending = False
        self.waiting = False
        self.intra_moves = 0
        self.hc_count = 0

    # ---- dispatch ---------------------------------------------------------------------------------------------
    def handle(self, event: Event) -> list[Action]:
        kind = type(event)
        if kind is MessageReceived:
            msg = event.message
            if type(msg) is Pose:
                if not self.tree_rule:  # the reference only needs to know who was heard (the hot path)
                    return self._mark_heard(msg)
                return self._on_pose(event.now, msg)
            return self._on_message(event.now, msg)
        if kind is MeasuredBatch:
            return self._on_measured(event.now, event.vectors)
        if kind is TimerFired:
            return self._on_timer(event.now, event.name)
        if kind is MoveFinished:
            return self._on_move_finished(event.now)
        if kind is Started:
            return self._on_started(event.now)
        if kind is Measured:
            vectors = np.full((1, 3), np.nan) if event.vector is None else np.asarray(event.vector).reshape(1, 3)
            return self._on_measured(event.now, vectors)
        raise TypeError(f"not an FLS core event: {event!r}")

    # ---- lifecycle --------------------------------------------------------------------------------------------
    def _on_started(self, now: float) -> list[Action]:
        if self.state != "idle":
            return []
        self.state = "deploying"
        out: list[Action] = [self._status()]
        out += self._move(self.target - np.array(self.assignment.dispatcher, dtype=float))
        return out

    def _on_move_finished(self, now: float) -> list[Action]:
        self.moving = False
        self.landed_at = now
        self.motion[self.me] = None
        out: list[Action] = []
        if self.state == "deploying":
            self.state = "localizing"
            out.append(self._status())
            out.append(StartTimer(TICK, self.config.tick_s))
            self.pending_localize = True
        if self.pending_follow:
            v = np.sum(self.pending_follow, axis=0)
            self.pending_follow.clear()
            self.pending_localize = True
            return out + self._move(v)
        if self.after_move_notify:
            self.after_move_notify = False
            out += self._notify_down(now, internal=True, force=True)
        if self.pending_localize:
            self.pending_localize = False
            out += self._localize(now)
        return out

    def _on_timer(self, now: float, name: str) -> list[Action]:
        if name == DEBOUNCE:
            self.debounce_armed = False
            return self._localize(now)
        if name != TICK:
            return []
        out: list[Action] = []
        if self.config.periodic_tick:
            out.append(StartTimer(TICK, self.config.tick_s))
        return out + self._localize(now)

    # ---- messages ---------------------------------------------------------------------------------------------
    def _on_message(self, now: float, msg: Message) -> list[Action]:
        kind = type(msg)
        if kind is Pose:
            return self._on_pose(now, msg)
        if kind is Follow:
            if msg.sid == self.sid and msg.src != self.fid:
                return self._on_follow(now, msg)
            return []
        if kind is Notify and msg.dest == self.fid:
            if msg.scope == "internal":
                return self._on_internal_notify(now, msg)
            self.notified = True
            self.notified_at = now
            return self._localize(now)
        return []

    @staticmethod
    def deliver_pose(receivers: list[FlsCore], now: float, msg: Pose) -> list[tuple[int, list[Action]]]:
        """`handle(MessageReceived(now, msg))` on every receiver in turn, for a bus that hands one broadcast to all
        swarm-mates at once (the simulator): what depends on the message only (when the sender lands, its move as an
        array) is worked out once, not once per receiver. Returns (index in `receivers`, actions) for each receiver
        with actions, in order."""
        news = FlsCore._pose_news(now, msg)
        out: list[tuple[int, list[Action]]] = []
        for i, core in enumerate(receivers):
            actions = core._on_pose(now, msg, news) if core.tree_rule else core._mark_heard(msg)
            if actions:
                out.append((i, actions))
        return out

    @staticmethod
    def _pose_news(now: float, msg: Pose) -> tuple[float, np.ndarray | None]:
        """What a received pose means for every receiver alike: when its sender lands, and its move as an array."""
        if msg.motion is None:
            return 0.0, None
        mx, my, mz = msg.motion
        return now + flight_time(math.sqrt(mx * mx + my * my + mz * mz)) + LANDING_MARGIN_S, np.array(msg.motion)

    def _mark_heard(self, msg: Pose) -> list[Action]:
        k = self.tree.index.get(msg.src)
        if k is not None and msg.sid == self.sid and msg.epoch >= self.epoch:
            self.heard[k] = True
        return []

    def _on_pose(self, now: float, msg: Pose, news: tuple[float, np.ndarray | None] | None = None) -> list[Action]:
        k = self.tree.index.get(msg.src)
        if k is None or msg.sid != self.sid or k == self.me or msg.epoch < self.epoch:
            return []
        if msg.epoch > self.epoch:  # we missed our primary's FOLLOW; start this epoch's tree afresh
            self._clear_tree(msg.epoch)
        self.heard[k] = True
        self.corrections[k] = msg.correction_m
        self.astray_mates[k] = msg.astray
        self.derived[k] = msg.derived
        if k == self.tree.root:
            self.find_fid = msg.looking_for
            self.find_asked = self.find_asked or msg.looking_for >= 0
        if msg.sighted_fids:
            self._take_sightings(now, k, msg)
        if msg.rel is None:
            self.known[k] = False
        else:
            self.known[k] = True
            self._add_parent_flight(now, k, msg.rel)
        self.motion[k] = msg.motion
        if msg.motion is not None:
            landing, shift = news if news is not None else self._pose_news(now, msg)
            if k in self.sightings:  # k moves away from where its frame put me: follow it
                self.sightings[k] = self.sightings[k] + shift
            if k in self.anchor_sightings:
                vec, t = self.anchor_sightings[k]
                self.anchor_sightings[k] = (vec - shift, t)
            self._dead_reckon(k, shift)
            self.landing[k] = landing
        else:
            self.landing[k] = 0.0
        if self.config.relocalize_on_pose and not self.debounce_armed and self.state == "localizing":
            self.debounce_armed = True
            return [StartTimer(DEBOUNCE, self.config.debounce_s)]
        return []

    def _on_follow(self, now: float, msg: Follow) -> list[Action]:
        if msg.epoch <= self.epoch:
            self.notify_pending = True  # a round passed without a move (the paper's ISR cascade goes on)
            return []
        self._clear_tree(msg.epoch)
        out: list[Action] = []
        if self.config.technique != "rsf":
            self.notify_pending = True
            if self.config.stop_intra_when_converged and msg.stop:
                self.waiting = False
                self.intra_moves = 0
                out += self._notify_down(now, internal=False, force=True)
        v = np.array(msg.vector, dtype=float)
        if self.moving or self.state != "localizing":
            self.pending_follow.append(v)
            return out
        self.pending_localize = self.config.technique != "rsf"
        return out + self._move(v)

    def _on_internal_notify(self, now: float, msg: Notify) -> list[Action]:
        """RSF: my FLS-tree parent finished its localization; localize relative to it."""
        if msg.src != self.assignment.parent:
            return []
        if self.moving or self.measuring is not None or self.state != "localizing":
            self.parent_round_pending = True
            self.pending_localize = True
            return []
        return self._measure("rsf_parent", (self.assignment.parent,))

    # ---- localization -----------------------------------------------------------------------------------------
    def _localize(self, now: float) -> list[Action]:
        if self.state != "localizing" or self.moving:
            self.pending_localize = self.state in ("localizing", "deploying")
            return []
        if self.measuring is not None:
            return []
        c = self.config
        out: list[Action] = [] if c.periodic_tick else [StartTimer(TICK, self.tick_delay)]
        if c.technique == "rsf":
            return out + self._rsf_round(now)
        if c.stop_intra_when_converged and self.waiting:
            return out + self._reference_inter(now)
        if c.intra_rule == "visible_neighbours":
            members = self.tree.members
            targets = tuple(members[k] for k, h in enumerate(self.heard) if h and k != self.me)
            if not targets:
                return out + self._pose(now, None, force=True)
            return out + self._measure("intra_ref", targets)
        # Never measure a swarm-mate still on its way to the show or in flight: its edge would mix where it was
        # with where it is going.
        targets: tuple[int, ...] = ()
        if not self.is_primary:
            up = self.tree.parent[self.me]
            wait = self.landing[up] - now
            if wait > 0:
                self.debounce_armed = True
                return [*out, StartTimer(DEBOUNCE, wait)]
            if self.heard[up]:  # heard in this epoch: it has reached the show and flown its swarm's last FOLLOW
                targets = (self.assignment.parent,)
            else:
                self.known[self.me] = False
        if self.need_fallback:
            index = self.tree.index
            targets += tuple(f for f in self.fallbacks if self.heard[index[f]] and self.landing[index[f]] <= now)
        if self.config.sight_astray_mates:
            members = self.tree.members
            targets += tuple(members[k] for k, b in enumerate(self.astray_mates)
                             if b and k != self.me and self.landing[k] <= now and members[k] not in targets)
            if self.find_fid >= 0 and self.find_fid not in targets:
                targets += (self.find_fid,)
        if not targets:
            self.measured_targets = ()
            return out + self._intra_tree(now, np.empty((0, 3)))
        return out + self._measure("intra_tree", targets)

    def _measure(self, purpose: str, targets: tuple[int, ...]) -> list[Action]:
        self.measuring = purpose
        self.measured_targets = targets
        return [MeasureBatch(targets)]

    def _on_measured(self, now: float, vectors: np.ndarray) -> list[Action]:
        purpose, self.measuring = self.measuring, None
        if purpose is None or self.state != "localizing":
            return []
        if self.moving:  # a FOLLOW started a move meanwhile: this frame is stale
            self.pending_localize = True
            return []
        if purpose == "intra_tree":
            return self._intra_tree(now, vectors)
        if purpose == "intra_ref":
            return self._intra_reference(now, vectors)
        if purpose == "inter":
            return self._inter(now, vectors[0])
        if purpose == "rsf_parent":
            return self._rsf_parent(now, vectors[0])
        raise AssertionError(purpose)

    def _intra_tree(self, now: float, vectors: np.ndarray) -> list[Action]:
        """Paper: tree-path sums, then (primaries, anchors) the technique's inter-swarm step."""
        c = self.config
        me = self.me
        parent = self.assignment.parent
        rel_out: tuple[float, float, float] | None = None
        mates = []
        sighted: list[tuple[int, tuple[float, float, float]]] = []
        for target, m in zip(self.measured_targets, vectors, strict=True):
            seen = not math.isnan(m[0])
            if target == self.find_fid:  # my primary's anchor, not a swarm-mate
                if seen:
                    sighted.append((target, (float(m[0]), float(m[1]), float(m[2]))))
                continue
            k = self.tree.index[target]
            if target == parent:
                self.known[me] = seen
                if seen:
                    self.rel[me] = m
            elif seen and self.astray_mates[k]:  # astray: tell it where it is, but do not lean on it
                sighted.append((target, (float(m[0]), float(m[1]), float(m[2]))))
            elif seen:
                mates.append((k, m))
        mates += self.sightings.items()
        if len(mates) > 1:  # the nearest first: shortest, most accurate sight line
            found = np.array([m for _, m in mates])
            order = np.argsort(np.einsum("ij,ij->i", found, found), kind="stable")
            mates = [mates[i] for i in order]
        v, own_part, related, with_root = tree_path_correction(self.tree, me, self.rel, np.array(self.known), mates)
        self.need_fallback = own_part < self.tree.size
        # Astray: nothing I see relates me to my primary, so I (and whoever relates to me) cannot tell where the swarm
        # is (a primary: I relate myself to nobody, my children cannot see me and I see none of them).
        self.astray = related <= 1 if self.is_primary else not with_root
        whole = related >= c.inter_min_related * self.tree.size
        noise = 0.0
        if v is not None and c.average_frames > 1:
            self.frames.append(v)
            if len(self.frames) < c.average_frames:  # rule "average before moving": look again, do not move yet
                self.debounce_armed = True
                return [StartTimer(DEBOUNCE, c.debounce_s)]
            frames = np.array(self.frames)
            self.frames.clear()
            v = frames.mean(axis=0)
            # Rule "settle within the noise": the standard error of that mean, from the frames' own spread.
            noise = c.settle_sigmas * math.sqrt(float(frames.var(axis=0, ddof=1).sum()) / len(frames))
        length = float(np.linalg.norm(v)) if v is not None else UNKNOWN_CORRECTION
        self.last_correction = max(length - noise, 0.0) if v is not None else length
        settled = 0.0 <= self.last_correction < c.threshold_m or v is None
        # A primary that relates itself to only part of its swarm must not move the swarm: that part may be astray.
        if settled and whole and self._inter_due(now):
            return self._pose(now, None) + self._measure("inter", (self.assignment.anchor,))
        # Rule "dead band": once settled, a correction inside the dead band is flown only when the next frame confirms
        # it, so that measurement noise does not keep a converged swarm flying (each move costs a dead-reckoning error)
        # while a real offset, which every frame shows alike, is still corrected.
        in_band = self.settled and v is not None and length <= c.settled_deadband_m
        self.settled = settled and v is not None
        move = v is not None and length > c.min_move_m + noise
        if in_band and move:
            v, move = self.band.confirm(v)
        else:
            self.band.frame = None
            if not self.settled:
                self.band.moves = 0
        # Rule "quiet back-off": settled, and this frame gave exactly the last one's answer: look again later. Not for
        # primaries and anchors, whose ticks pace the inter-swarm rounds (ISR's root swarm notifies every 500 ms).
        same = v is not None and not move and self.last_v is not None and np.array_equal(v, self.last_v)
        quiet = settled and same and not self.is_primary and not self.assignment.anchored
        self.tick_delay = min(2.0 * self.tick_delay, c.quiet_tick_max_s) if quiet else c.tick_s
        self.last_v = v
        step = self.search.step(now) if self.astray and not self.moving else None
        if step is not None:
            v, move = step, True
        elif not self.astray:
            self.search.reset()
        derived = False
        if not self.is_primary and self.known[me]:
            edge = self.rel[me].tolist()  # as measured: a swarm-mate's path sums use measurements, never predictions
            rel_out = (edge[0], edge[1], edge[2])
        elif not self.is_primary and c.derive_edges and mates:
            measured = np.array(self.known) & ~np.array(self.derived)
            d = derived_parent_edge(self.tree, me, self.rel, measured, mates)
            if d is not None:  # before my move, like a measured edge (receivers dead-reckon it by `motion`)
                rel_out, derived = (float(d[0]), float(d[1]), float(d[2])), True
        motion = (float(v[0]), float(v[1]), float(v[2])) if move else None
        out = self._pose(now, rel_out, motion=motion, sighted=sighted, derived=derived)
        if settled and c.technique == "isr":
            out += self._notify_down(now, internal=False)
        self.motion[me] = motion
        if move:
            self._dead_reckon(me, v)
            out += self._move(v)
        return out

    def _add_parent_flight(self, now: float, k: int, edge: tuple[float, float, float]) -> None:
        """Rule "edge before the parent's flight": member k measured its parent before that parent's announced move
        ended (k never measures a parent it knows to be in flight, so the two started at the same moment and neither
        knew). The edge is therefore to where the parent was, and the parent's move, whose announcement this member
        has already applied to the edge it just overwrote, must be applied again. Without this, FLSs that localize
        in lockstep (as a FOLLOW leaves them) lose their parents' moves from the tree and amplify each other.
        Stores k's reported `edge` with that flight added (one row write: the hot path of every received pose)."""
        up = int(self.tree.parent[k])
        flight = (self.motion[up] if up >= 0 and ((up == self.me and self.moving) or now < self.landing[up])
                  else None)
        if flight is None:
            self.rel[k] = edge
        else:
            self.rel[k] = (edge[0] + flight[0], edge[1] + flight[1], edge[2] + flight[2])

    def _dead_reckon(self, k: int, motion: np.ndarray) -> None:
        """Member k starts moving by `motion` (3,): its edge to its parent shortens by it, its children's edges
        lengthen."""
        rel = self.rel
        edge = rel[k]
        edge -= motion
        for c in self.child_lists[k]:
            edge = rel[c]
            edge += motion

    def _inter_due(self, now: float) -> bool:
        """Paper HC/ISR: may this primary localize against its anchor now?"""
        c = self.config
        if not (self.is_primary and self.has_anchor):
            return False
        if c.technique == "isr" and not (self.notified and now - self.notified_at <= c.notify_valid_s):
            return False  # ISR: only right after my anchor said it is stationary
        if c.technique == "hc" and now - self.last_inter_time < c.tick_s:
            return False
        if not c.swarm_wide_convergence:
            return True
        threshold = c.threshold_m
        if c.blind_members_block:
            return all(self.heard) and all(0.0 <= x < threshold for x in self.corrections)
        # Rule "blind members do not block": a member that relates itself to nobody reports no correction
        # (UNKNOWN_CORRECTION); waiting for it would stall the swarm forever, so only the others are checked.
        return all(self.heard) and all(x < threshold for x in self.corrections)

    def _inter(self, now: float, m: np.ndarray) -> list[Action]:
        """A primary measured its anchor: move the whole swarm by the correction (paper HC/ISR, reference HC/ISR)."""
        c = self.config
        search = None
        if math.isnan(m[0]) and c.sight_astray_mates:
            via = self._anchor_via_mates(now)
            if via is not None:
                m = via
            else:  # nobody sees my anchor: ask my swarm to look, and move the swarm to the next height of a search
                self.looking_for = self.assignment.anchor
                search = self.swarm_search.step(now)
                if search is None:
                    return self._pose(now, None, force=True)
        elif c.sight_astray_mates:
            self.looking_for = -1
            self.swarm_search.reset()
        if search is None and math.isnan(m[0]):
            if c.ping_invisible_anchor and c.technique == "isr":
                return [self._publish(Notify(self.fid, self._next_seq(), self.assignment.anchor, "inter"))]
            return []
        v = search if search is not None else m - self.anchor_offset
        self.last_inter_time = now
        out: list[Action] = []
        stop = True
        if c.stop_intra_when_converged and c.technique == "hc":
            self.hc_count += 1
            stop = self.hc_count >= c.hc_inter_rounds
            if stop:
                self.hc_count = 0
                self.waiting = False
        if c.technique in ("isr", "rsf"):
            self.notified = False
            if c.stop_intra_when_converged:
                self.waiting = False
        length = float(np.linalg.norm(v))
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
        out.append(self._publish(Follow(self.fid, self._next_seq(), self.sid, vec, stop, epoch)))
        self.notify_pending = True
        if c.technique == "rsf":
            if not moving:
                return out + self._notify_down(now, internal=True, force=True)
            self.after_move_notify = True
        if moving:
            self._clear_tree(epoch)
            self.pending_localize = c.technique != "rsf"
            out += self._move(v)
        return out

    # ---- reference mode (visible-neighbour averaging, waiting mode) -------------------------------------------------
    def _intra_reference(self, now: float, vectors: np.ndarray) -> list[Action]:
        c = self.config
        mates = np.array([self.tree.index[k] for k in self.measured_targets], dtype=np.int64)
        v = neighbour_correction(self.tree, self.me, mates, vectors)
        out: list[Action] = []
        if v is not None:
            length = float(np.linalg.norm(v))
            self.last_correction = length
            converged = (self.intra_moves >= c.converge_moves if c.convergence == "count"
                         else length <= c.threshold_m)
            if converged:
                self.waiting = True
                self.intra_moves = 0
                out.append(self._status())
            else:
                self.intra_moves += 1
                out += self._move(v)
        return self._pose(now, None, force=True) + out

    def _reference_inter(self, now: float) -> list[Action]:
        c = self.config
        if c.technique == "hc":
            return self._measure("inter", (self.assignment.anchor,)) if self.has_anchor else []
        if not (self.notified or self.in_root_swarm):
            return []
        if self.has_anchor:
            return self._measure("inter", (self.assignment.anchor,)) + self._notify_down(now, False, force=True)
        return self._notify_down(now, internal=False, force=True)

    # ---- RSF ------------------------------------------------------------------------------------------------------
    def _rsf_round(self, now: float) -> list[Action]:
        """RSF: a notified primary localizes against its anchor; an FLS-tree root starts a round down its tree (and
        notifies the primaries it anchors); an FLS whose parent's round came while it was busy takes part now."""
        if self.is_primary:
            if self.notified and self.has_anchor:
                return self._measure("inter", (self.assignment.anchor,))
            return self._notify_down(now, internal=True, force=True)
        if self.parent_round_pending:
            self.parent_round_pending = False
            return self._measure("rsf_parent", (self.assignment.parent,))
        return []

    def _rsf_parent(self, now: float, m: np.ndarray) -> list[Action]:
        if math.isnan(m[0]):
            return []
        v = m - self.parent_offset
        self.last_correction = float(np.linalg.norm(v))
        self.after_move_notify = True
        return self._move(v)

    # ---- helpers --------------------------------------------------------------------------------------------------
    def _notify_down(self, now: float, internal: bool, force: bool = False) -> list[Action]:
        """Notify the primaries I anchor (inter) and, for RSF rounds, my FLS-tree children (internal)."""
        a = self.assignment
        out: list[Action] = []
        if internal:
            out += [self._publish(Notify(self.fid, self._next_seq(), child, "internal")) for child in a.children]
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
        return out + [self._publish(Notify(self.fid, self._next_seq(), p, "inter")) for p in a.anchored]

    def _pose(self, now: float, rel: tuple[float, float, float] | None, force: bool = False,
              motion: tuple[float, float, float] | None = None,
              sighted: list[tuple[int, tuple[float, float, float]]] | None = None,
              derived: bool = False) -> list[Action]:
        """Broadcast my pose to my swarm, unless it says nothing new (unchanged, not moving, heartbeat not due, no new
        sightings to pass on nor a request for them, still as settled or unsettled and as astray as last said: a
        primary waits for that). Every pose makes every swarm-mate localize, so silence is worth keeping."""
        c = self.config
        flags = (0.0 <= self.last_correction < c.threshold_m, self.astray)
        news = bool(sighted) and (self.find_asked or not _same_sightings(sighted, self.last_sighted, c.pose_change_m))
        if (not force and motion is None and not news and now - self.last_pose_time < c.heartbeat_s
                and flags == self.last_pose_flags and _close(rel, self.last_pose, c.pose_change_m)):
            return []
        self.last_pose, self.last_pose_time, self.last_pose_flags = rel, now, flags
        if sighted:
            self.last_sighted, self.find_asked = sighted, False
        fids = tuple(f for f, _ in sighted) if sighted else ()
        seen_at = tuple(m for _, m in sighted) if sighted else ()
        return [self._publish(Pose(self.fid, self._next_seq(), self.sid, self.assignment.parent, rel, self.epoch,
                                   self.last_correction, motion, derived, self.astray, self.looking_for, fids,
                                   seen_at))]

    def _take_sightings(self, now: float, k: int, msg: Pose) -> None:
        """Rule "seen by others": member k's camera saw me, or my anchor. The reverse of its vector to me relates me to
        k's part of the tree as if I had measured k (only a frame taken after I landed describes where I am); its
        vector to my anchor, added to where the tree puts k, is my vector to the anchor."""
        fids = msg.sighted_fids  # as of the frame: `_on_pose` then applies the move k announced with it, if any
        if self.fid in fids and not self.moving and now >= self.landed_at + LANDING_MARGIN_S:
            self.sightings[k] = -np.array(msg.sighted_vectors[fids.index(self.fid)])
        anchor = self.assignment.anchor
        if self.is_primary and anchor >= 0 and anchor in fids:
            self.anchor_sightings[k] = (np.array(msg.sighted_vectors[fids.index(anchor)]), now)

    def _anchor_via_mates(self, now: float) -> np.ndarray | None:
        """My vector to my anchor through the nearest swarm-mate that saw it since it became stationary (ISR: since
        its notification; HC: within a tick), or None."""
        since = self.notified_at if self.config.technique == "isr" else now - self.config.tick_s
        fresh = [(k, vec) for k, (vec, t) in self.anchor_sightings.items() if t >= since]
        if not fresh:
            return None
        part, p = self.tree.parts(self.rel, np.array(self.known))
        mine = [(k, vec) for k, vec in fresh if part[k] == part[self.me]]
        if not mine:
            return None
        k, vec = min(mine, key=lambda kv: float(kv[1] @ kv[1]))
        return p[k] - p[self.me] + vec

    def _move(self, v: np.ndarray) -> list[Action]:
        self.moving = True
        self.band.frame = None
        self.frames.clear()  # frames taken before a move no longer describe where I am
        self.sightings.clear()  # nor do others' frames of me
        self.moves += 1
        self.distance_m += float(np.linalg.norm(v))
        return [Move(np.asarray(v, dtype=float))]

    def _clear_tree(self, epoch: int) -> None:
        self.epoch = epoch
        self.known = [False] * self.tree.size
        n = self.tree.size
        self.heard = [k == self.me for k in range(n)]
        self.corrections = [0.0] * n
        self.astray_mates = [False] * n
        self.anchor_sightings.clear()
        self.settled = False
        self.need_fallback = True
        self.frames.clear()
        self.last_pose = None
        self.last_pose_time = -math.inf
        self.last_pose_flags = None

    def _status(self) -> Publish:
        state = "waiting" if self.waiting else self.state
        return self._publish(Status(self.fid, self._next_seq(), state, max(self.last_correction, 0.0), self.moves,
                                    self.distance_m))

    def _publish(self, message: Message) -> Publish:
        return Publish(message)

    def _next_seq(self) -> int:
        self.seq += 1
        return self.seq

    def _fallback_mates(self, count: int) -> tuple[int, ...]:
        """Whom I look for when I cannot relate myself to my whole swarm through my parent: up to `count` swarm-mates
        outside my subtree (and other than my parent), nearest in the ground truth first. Markers carry ids, so
        whoever the camera frame shows is known by name. With `descendant_fallbacks` my own subtree is included: a
        child that cannot see me cuts its subtree off mine, and a primary (whose subtree is the whole swarm) would
        otherwise have nobody to look for."""
        if count <= 0:
            return ()
        t = self.tree
        excluded = np.zeros(t.size, dtype=bool)
        excluded[self.me if self.config.descendant_fallbacks else t.subtree(self.me)] = True
        if t.parent[self.me] >= 0:
            excluded[t.parent[self.me]] = True
        d = np.linalg.norm(t.targets - t.targets[self.me], axis=1)
        d[excluded] = np.inf
        order = [k for k in np.argsort(d, kind="stable")[:count] if np.isfinite(d[k])]
        return tuple(t.members[k] for k in order)


class DeadBand:
    """Rule "dead band": a correction inside the band is flown only when the next one confirms it (they differ by less
    than half their mean; then their mean is flown), and at most `limit` times until a correction leaves the band.
    A real offset shows alike in every frame and goes away once flown; noise does not repeat, and the inconsistency
    of a distance-dependent bias around the tree's loops comes back however often it is flown."""

    def __init__(self, limit: int) -> None:
        self.limit = limit
        self.frame: np.ndarray | None = None  # the last in-band correction, awaiting confirmation
        self.moves = 0  # confirmed in-band moves since a correction last left the band

    def confirm(self, v: np.ndarray) -> tuple[np.ndarray, bool]:
        """(vector, fly it?) for an in-band correction `v`."""
        last, self.frame = self.frame, v
        if last is None or self.moves >= self.limit:
            return v, False
        mean = (v + last) / 2.0
        if float(np.linalg.norm(v - last)) < 0.5 * float(np.linalg.norm(mean)):
            self.frame = None
            self.moves += 1
            return mean, True
        return v, False


class HeightSearch:
    """Rule "search": while lost, fly a zigzag of heights around where I was when I got lost (+s, -s, +2s, -2s, ... as
    far as `reach`, then back), dwelling `dwell_s` at each height. The cameras' fields of view are bands of elevation,
    so a change of height brings FLSs into view (mine of them, or theirs of me). Each cycle that finds nothing doubles
    the dwell (up to 16×), so a search that cannot succeed from here (a small swarm whose anchor none of its members
    sees) does not keep flying. A step of 0 switches it off."""

    def __init__(self, step_m: float, dwell_s: float, reach_m: float) -> None:
        self.step_m, self.dwell_s, self.reach_m = step_m, dwell_s, reach_m
        self.reset()

    def reset(self) -> None:
        self.since: float | None = None  # lost since (the last step)
        self.k = 0
        self.z = 0.0
        self.cycles = 0  # full zigzags flown without success

    def step(self, now: float) -> np.ndarray | None:
        """The move to the next height if it is due, else None."""
        if self.step_m <= 0:
            return None
        if self.since is None:
            self.since = now
        if now - self.since < self.dwell_s * 2 ** min(self.cycles, 4):
            return None
        self.since = now
        self.k += 1
        z = self.step_m * ((self.k + 1) // 2) * (1 if self.k % 2 else -1)
        if abs(z) > self.reach_m:
            self.k, z = 0, 0.0
            self.cycles += 1
        dz, self.z = z - self.z, z
        return np.array([0.0, 0.0, dz])


def _same_sightings(a: list[tuple[int, tuple[float, float, float]]], b: list[tuple[int, tuple[float, float, float]]],
                    tol: float) -> bool:
    return len(a) == len(b) and all(fa == fb and _close(va, vb, tol) for (fa, va), (fb, vb) in zip(a, b, strict=True))


def _close(a: tuple[float, float, float] | None, b: tuple[float, float, float] | None, tol: float) -> bool:
    if a is None or b is None:
        return a is b
    return abs(a[0] - b[0]) <= tol and abs(a[1] - b[1]) <= tol and abs(a[2] - b[2]) <= tol
