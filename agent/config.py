"""What a run is configured with: the core's options (`CoreConfig`) and the emulated world's (`WorldConfig`).

Defaults follow the paper; every place where the public reference implementation departs from it (SPEC.md 3.14 and
section 7, ARCHITECTURE "Reference mode") is one named option here, and `reference()` presets set them all.
The core reads only `CoreConfig`; the runtimes (simulator, Zenoh node) read `WorldConfig` for bodies and cameras.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

from agent.body import DEAD_RECKONING_DEG, DR_RNG_POLICIES

TECHNIQUES = ("hc", "isr", "rsf", "swarmer")  # swarmer: its own core (agent.swarmer, issue 9)
INTRA_RULES = ("tree_path", "visible_neighbours")
CONVERGENCE_TESTS = ("length", "count")
SENSORS = ("none", "reference", "model")
ASTRAY_EXCUSED_S = 10.0  # rule "long astray excused" with the model sensor: about one full zigzag of rule "search"
LEASH_REACH = 1.5  # rule "leash" with the model sensor: converged members' own moves end under 1.33 L tan 5°
NOISY_SENSORS = ("model",)  # a camera whose every frame differs: a settled FLS's measured pose wanders within the noise

REFERENCE_LENGTH_THRESHOLD_M = 1e-8  # the reference's 1e-6 cm, used without sensor error
REFERENCE_VISIBILITY_M = 0.08  # SWEET_RANGE[1]: the reference sees a swarm-mate iff its true distance is ≤ 8 cm
CAMERA_RANGE_M = 0.29  # wide lens (fx 837 px), 4.7 mm marker: 13.5 px, the detection limit of SENSING.md, at 0.29 m


@dataclass(frozen=True)
class CoreConfig:
    """Options of the FLS core (all lengths metres, times seconds).

    technique                 hc, isr or rsf (paper section 4)
    intra_rule                tree_path (paper: sums of broadcast relative poses along the FLS-tree) or
                              visible_neighbours (reference: average of direct measurements of every swarm-mate heard)
    convergence               length (a correction shorter than threshold_m is "converged") or count (reference with
                              sensor error: converged after converge_moves moves, whatever their length)
    stop_intra_when_converged reference "waiting mode": a converged FLS stops localizing (and broadcasting) until its
                              primary's FOLLOW with stop; the paper keeps localizing continuously
    swarm_wide_convergence    paper: a primary localizes against its anchor once every member's correction is below
                              the threshold; reference: once the primary itself is converged
    hc_inter_rounds           consecutive inter-swarm localizations of an HC primary (reference: 3)
    tick_s                    the re-localization period
    periodic_tick             reference: an unconditional tick; paper: localize when tick_s passed without doing so
    quiet_tick_max_s          rule "quiet back-off": a settled FLS whose frame gave exactly the same correction as the
                              last one doubles its tick, up to this (any received pose still makes it localize at
                              once); tick_s (the paper's 500 ms) switches it off. Only an exact camera repeats
                              itself, so it matters in simulations with the exact sensor (where it halves the time)
    relocalize_on_pose        paper: a received pose triggers a localization (after debounce_s, not on every message)
    debounce_per_latency      rule "debounce by latency": that debounce lasts at least this many times the latest
                              swarm-mate's pose delay (`Pose.at` to arrival of a first copy; 0: off, debounce_s
                              only). Within one process the delay is 0 and nothing changes (REPRODUCTION.md section 7)
    debounce_per_lateness     rule "debounce by lateness": an FLS whose last debounce fired late (its process is loaded)
                              waits at least this many times that lateness before its next frame (0: off; off with a
                              noisy camera, `for_sensor`). Timers of the simulator fire on time and nothing changes
                              (BENCHMARKS.md "A loaded process")
    latency_damping_s         rule "damp by latency": above this delay of the latest swarm-mate an FLS flies only
    latency_gain              latency_gain of its intra-swarm correction (0: off); with debounce_per_latency = 3 a
                              swarm split over two processes 0.4 s apart converges (REPRODUCTION.md section 7)
    min_move_m                corrections shorter than this are not flown (a move costs a dead-reckoning error)
    settled_deadband_m        rule "dead band": a member whose last correction was below the threshold flies a
                              correction shorter than this only when the next frame confirms it (the two differ by
                              less than half their mean; measurement noise summed along tree paths otherwise keeps a
                              converged swarm flying, while a real offset shows alike in every frame); reference: 0
    inter_deadband_m          the same for a primary whose swarm was placed against its anchor once, for the swarm's
                              correction against the anchor
    deadband_moves            at most this many confirmed in-band moves until a correction leaves the band again
    pose_change_m             re-broadcast one's pose only when it changed this much (or heartbeat_s passed); with a
                              noisy camera `for_sensor` widens it to settled_deadband_m (rule "quiet poses": every
                              pose makes all swarm-mates re-localize, and a settled FLS's pose otherwise keeps
                              changing by more than 0.1 mm from frame to frame, noise that nobody acts on)
    fallback_mates            paper mode: an FLS that cannot relate itself to its whole swarm through its parent
                              looks for up to this many other swarm-mates (nearest in the ground truth first)
    ping_invisible_anchor     reference ISR: a waiting primary that cannot see its anchor NOTIFYs it
    blind_members_block       True: the swarm-wide check also waits for members that relate themselves to nobody
                              (they see none of their swarm-mates, e.g. out of the camera's field of view) and so
                              report no correction, which stalls the swarm forever; False (default): they are left out
    descendant_fallbacks      rule "descendants are fallbacks too": the fallback mates include my own subtree (a
                              camera's field of view can cut me off from my children; a primary has no other mates)
    inter_min_related         a primary localizes against its anchor only when it relates itself to at least this
                              fraction of its swarm (paper: 1, the whole swarm); a camera's field of view cuts FLS-tree
                              edges (a child that cannot see its parent), so the tree falls into parts that its members
                              glue together by sight and the primary rarely sees them all at once
    average_frames            rule "average before moving": a member takes this many camera frames (debounce_s
                              apart, without moving) and acts on the mean of their corrections (paper: 1)
    settle_sigmas             rule "settle within the noise": with average_frames > 1 the settle threshold grows by
                              this many standard errors of that mean (the measurement spread the frames show), and
                              a member reports only the part of its correction beyond that noise floor (0: off)
    sight_astray_mates         rule "seen by others": a member that says it is astray (it sees neither its parent nor
                              any swarm-mate outside its own subtree) is looked for by the others, and whoever sees
                              it sends it the vector; it relates itself to the tree through that, as if it had
                              measured them (a camera's field of view leaves an FLS that deployment put far off
                              seeing nobody, though others see it)
    derive_edges              rule "derived edge": a member that cannot see its parent but relates itself to the
                              parent's part through other swarm-mates broadcasts the edge derived from them (flagged),
                              so that its primary still relates itself to the whole swarm
    search_step_m             rule "search": an FLS astray for search_dwell_s flies a zigzag of heights around where
    search_dwell_s            it believes it is (+step, -step, +2 step, ...), dwelling search_dwell_s at each, until
    search_reach              it relates itself to a swarm-mate again (step 0: off); the zigzag reaches search_reach
                              times the length of its deployment flight (tan 5°: as far as dead reckoning can err);
                              a member's zigzag starts again from the nearest heights when its parent, placed, comes
                              to rest after a move longer than a step (a primary's, for its swarm, on its own clock)
    astray_excused_s          rule "long astray excused": a primary that relates itself to more than half of its
                              swarm stops waiting, to move it against its anchor, for members astray this long or
                              longer, and for their FLS-subtrees (0: off, the default; 10 s with the model sensor,
                              `for_sensor`; agent.rules.astray_excused)
    recentre_swarm            rule "recentre": members say in their poses how far they flew on their own since they
                              landed, and a primary that cannot see its anchor first moves its swarm onto its
                              members' mean dead-reckoned position (agent.rules.recentre; on with the model sensor,
                              `for_sensor`)
    leash_reach               rule "leash": an astray member's own moves since it landed (corrections and search
                              steps, not FOLLOWs) may sum to at most this many times the dead-reckoning bound of its
                              deployment flight (L tan 5°); a move beyond is cut short (agent.rules.leash; 0: off, the
                              default; 1.5 with the model sensor, `for_sensor`)
    search_holds_at_parent    rule "hold at the parent": an astray member whose frame saw its parent flies the
                              correction that frame gives instead of its search's next step (the height it searched
                              to brought the parent into view; leaving it loses the parent again, and every search
                              step adds dead-reckoning drift sideways)
    landmarks                 rule "landmarks" (orchestrator.landmarks): a primary that cannot see its anchor, nor
                              reach it through its swarm, takes a frame of its landmarks (FLSs of the swarms above
                              its own in the swarm-tree, placed before its anchor notified it, near its target) and
                              localizes against the nearest it sees, through the planned vector from it to the anchor
    rsf_placed                RSF (agent.techniques.rsf_placed): on its turn a member localizes relative to the
                              swarm-mate placed in this round it sees along the shortest sight line (placed ancestors,
                              mates above it in the tree whose poses say they are placed, those that saw it), and the
                              round passes on whether or not it found one, naming who did not (`RoundNotify`); an
                              astray member searches by height and stays out of FOLLOWs; a settled member flies a
                              correction inside the dead band only when confirmed (rule "dead band", as ISR's); a
                              primary moves its swarm only once every member took its turn (as ISR's). False: the
                              paper's and the reference's RSF (a member blind to its parent does nothing, its subtree
                              stalls: 244 mm on the skateboard G = 50 with the model sensor, about 6 mm with the rule)
    parent_flight             rule "edge before the parent's flight": an edge a member measured while its parent's
                              announced move was still under way gets that move added again (agent.rules.parent_flight)
    notify_valid_s            paper ISR: a primary localizes against its anchor only this soon after the anchor's
                              notification (the anchor is stationary then); later it waits for the next round
    retries                   rule "retries" (agent.rules.retries): send the last pose and the last FOLLOW again
                              this many times, after retry_s, then doubling (0: off, the default)
    retry_s                   the first back-off of rule "retries"
    correction_gain           fly this fraction of an intra-swarm correction (1: all of it, the paper); below 1 damps
                              the swings that swarm-mates' stale edges cause under message loss
    lossy_above               rule "heard loss" (agent.rules.heard_loss): an FLS that misses more than this fraction
    lossy_retries             of its swarm-mates' poses sends lossy_retries copies (rule "retries", at least) and
    lossy_gain                flies lossy_gain of its intra-swarm corrections (at most correction_gain) until it
                              misses less than half that fraction (0: off; a lossless show misses nothing)
    """

    technique: str = "isr"
    intra_rule: str = "tree_path"
    convergence: str = "length"
    threshold_m: float = 5e-4
    converge_moves: int = 5
    stop_intra_when_converged: bool = False
    swarm_wide_convergence: bool = True
    hc_inter_rounds: int = 1
    tick_s: float = 0.5
    quiet_tick_max_s: float = 2.0
    periodic_tick: bool = False
    relocalize_on_pose: bool = True
    debounce_s: float = 0.1
    debounce_per_latency: float = 3.0
    debounce_per_lateness: float = 4.0
    min_move_m: float = 1e-4
    settled_deadband_m: float = 5e-4
    inter_deadband_m: float = 5e-4
    deadband_moves: int = 1
    pose_change_m: float = 1e-4
    heartbeat_s: float = 5.0
    fallback_mates: int = 64
    ping_invisible_anchor: bool = False
    notify_valid_s: float = 0.5
    blind_members_block: bool = False
    descendant_fallbacks: bool = False
    inter_min_related: float = 1.0
    average_frames: int = 1
    settle_sigmas: float = 0.0
    sight_astray_mates: bool = True
    derive_edges: bool = True
    search_step_m: float = 0.03
    search_dwell_s: float = 0.6
    search_reach: float = 0.0875
    search_holds_at_parent: bool = True
    recentre_swarm: bool = False
    astray_excused_s: float = 0.0
    leash_reach: float = 0.0
    landmarks: bool = True
    rsf_placed: bool = True
    parent_flight: bool = True
    retries: int = 0
    retry_s: float = 0.05
    correction_gain: float = 1.0
    lossy_above: float = 0.05
    lossy_retries: int = 3
    lossy_gain: float = 0.5
    latency_damping_s: float = 0.05
    latency_gain: float = 0.5

    def __post_init__(self) -> None:
        _one_of("technique", self.technique, TECHNIQUES)
        _one_of("intra_rule", self.intra_rule, INTRA_RULES)
        _one_of("convergence", self.convergence, CONVERGENCE_TESTS)
        if self.quiet_tick_max_s < self.tick_s:
            raise ValueError("quiet_tick_max_s must be ≥ tick_s")
        if min(self.debounce_per_latency, self.debounce_per_lateness, self.latency_damping_s,
               self.astray_excused_s, self.leash_reach) < 0 or not 0.0 < self.latency_gain <= 1.0:
            raise ValueError("debounce_per_latency, debounce_per_lateness, latency_damping_s, astray_excused_s and "
                             "leash_reach must be ≥ 0, latency_gain in (0, 1]")
        if self.tick_s <= 0 or self.debounce_s < 0 or self.hc_inter_rounds < 1 or self.converge_moves < 1:
            raise ValueError("tick_s must be > 0, debounce_s ≥ 0, hc_inter_rounds and converge_moves ≥ 1")
        if self.average_frames < 1 or self.settle_sigmas < 0 or not 0.0 < self.inter_min_related <= 1.0:
            raise ValueError("average_frames must be ≥ 1, settle_sigmas ≥ 0 and inter_min_related in (0, 1]")
        if not 0.0 <= self.lossy_above < 1.0 or self.lossy_retries < 0 or not 0.0 < self.lossy_gain <= 1.0:
            raise ValueError("lossy_above must be in [0, 1), lossy_retries ≥ 0 and lossy_gain in (0, 1]")

    @classmethod
    def for_sensor(cls, sensor: str, technique: str = "isr") -> CoreConfig:
        """Our rules for `technique` with cameras of `sensor` (agent.config.SENSORS): rule "quiet poses" where the
        camera is noisy (docs/BENCHMARKS.md "The model sensor's pose storm", docs/REPRODUCTION.md section 4), and
        rule "debounce by lateness" only where it is exact: with the model sensor a loaded show ended 1-5 mm worse with
        it (docs/BENCHMARKS.md "A loaded process"). With the noisy camera, whose field of view leaves small swarms
        apart after deployment, also rules "recentre" and "long astray excused" (docs/REPRODUCTION.md section 4,
        "Small swarms", session 20: skateboard G = 10 within twice the sensor floor for 6 of seeds 0-9 instead of 4,
        G = 50, 150 and 200 the same runs), and rule "leash" (session 21: 7 of seeds 0-9)."""
        config = cls(technique=technique)
        if sensor not in NOISY_SENSORS:
            return config
        return replace(config, pose_change_m=config.settled_deadband_m, debounce_per_lateness=0.0,
                       recentre_swarm=True, astray_excused_s=ASTRAY_EXCUSED_S, leash_reach=LEASH_REACH)

    @classmethod
    def reference(cls, technique: str, sensor_error: bool) -> CoreConfig:
        """The reference implementation's behaviour (SPEC.md 3.7–3.11) for `technique`.

        With sensor error the reference counts 5 moves instead of testing a length (SS_ERROR_MODEL = 1).
        """
        return cls(technique=technique, intra_rule="visible_neighbours",
                   convergence="count" if sensor_error else "length", threshold_m=REFERENCE_LENGTH_THRESHOLD_M,
                   converge_moves=5, stop_intra_when_converged=True, swarm_wide_convergence=False,
                   hc_inter_rounds=3, tick_s=0.5, periodic_tick=True, relocalize_on_pose=False, min_move_m=0.0,
                   settled_deadband_m=0.0, inter_deadband_m=0.0, quiet_tick_max_s=0.5,
                   pose_change_m=0.0, fallback_mates=0, ping_invisible_anchor=True, sight_astray_mates=False,
                   derive_edges=False, search_step_m=0.0, debounce_per_latency=0.0, debounce_per_lateness=0.0,
                   latency_damping_s=0.0,
                   lossy_above=0.0, rsf_placed=False, landmarks=False)


def with_options(config: CoreConfig, options: list[str]) -> CoreConfig:
    """`config` with `NAME=VALUE` options applied (the command lines' `--core`), each checked against the field's type;
    ValueError names what is wrong."""
    types = {f.name: str(f.type) for f in fields(CoreConfig)}
    changes: dict[str, object] = {}
    for option in options:
        name, sep, text = option.partition("=")
        if not sep or name not in types:
            raise ValueError(f"--core {option!r}: expected NAME=VALUE with NAME one of {', '.join(types)}")
        kind = types[name]
        try:
            if kind == "bool":
                if text.lower() not in ("true", "false", "1", "0"):
                    raise ValueError
                changes[name] = text.lower() in ("true", "1")
            else:
                changes[name] = {"int": int, "float": float, "str": str}[kind](text)
        except ValueError:
            raise ValueError(f"--core {option!r}: {name} takes a {kind}") from None
    return replace(config, **changes)


@dataclass(frozen=True)
class WorldConfig:
    """The emulated physics a runtime gives its bodies and cameras.

    sensor          none (exact), reference (every vector lengthened by e(7 cm) = 1.13537 %) or model (distance-
                    dependent error and the camera's own visibility, SENSING.md)
    visibility_m    nothing farther than this is seen, on top of the sensor's own visibility (None: no cap);
                    the reference sees within 8 cm, our default is the wide camera's detection range, 29 cm
    anchor_visibility_m  a primary sees its anchor within this, if farther than visibility_m (None: no exception).
                    Reference mode: 29 cm, a named departure from the reference's 8 cm: after the first inter-swarm
                    steps a primary-anchor link can stretch past 8 cm, and the whole subtree below it then never
                    localizes again (docs/REPRODUCTION.md section 2; `--anchor-sight 0.08` gives the literal rule)
    camera_fov      seen only what the observer's camera can see (its field of view for its mount, marker size
                    and focus: `sensing.visibility`); the reference ignores orientation (sees all around)
    dr_rng          independent (each FLS its own stream) or shared_per_move_index (the reference on Linux)
    dr_angle_deg    the dead-reckoning angle α
    """

    sensor: str = "none"
    visibility_m: float | None = CAMERA_RANGE_M
    anchor_visibility_m: float | None = None
    camera_fov: bool = False
    dr_rng: str = "independent"
    dr_angle_deg: float = DEAD_RECKONING_DEG

    def __post_init__(self) -> None:
        _one_of("sensor", self.sensor, SENSORS)
        _one_of("dr_rng", self.dr_rng, DR_RNG_POLICIES)

    def anchor_reach_m(self) -> float | None:
        """How far a primary's look at its anchor reaches where that is farther than every other look (else None)."""
        anchor_m, sight_m = self.anchor_visibility_m, self.visibility_m
        return anchor_m if anchor_m is not None and sight_m is not None and anchor_m > sight_m else None

    @classmethod
    def reference(cls, sensor: str) -> WorldConfig:
        return cls(sensor=sensor, visibility_m=REFERENCE_VISIBILITY_M, anchor_visibility_m=CAMERA_RANGE_M,
                   camera_fov=False, dr_rng="shared_per_move_index")


def _one_of(name: str, value: str, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        raise ValueError(f"{name} {value!r}: expected one of {', '.join(allowed)}")
