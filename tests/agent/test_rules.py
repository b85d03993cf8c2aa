"""The named rules of agent/rules, each as a unit, and (where a scripted core shows it) what switching one off via
its `CoreConfig` option changes in what the core emits. Core-level tests of "seen by others", "derived edge", "dead
band" (on), "blind members do not block", "fallback mates" (descendants) and "average before moving" live in
test_seen_by_others.py and test_noisy_sensor_rules.py; those here add the other side.
Chains along X, 7 cm apart: swarm 0 is FLS 0-1-2-3, swarm 1 is 4-5-6-7 anchored to FLS 3."""

from dataclasses import fields, replace
from pathlib import Path

import numpy as np
import pytest
from tiny_plans import answer, batches, landed, published, two_swarm_plan

import agent.rules
from agent.body import flight_time
from agent.config import CoreConfig
from agent.events import MessageReceived, Move, MoveFinished, StartTimer, TimerFired
from agent.protocol import Pose
from agent.rules import RULES
from agent.rules.blind_members import swarm_settled
from agent.rules.dead_band import DeadBand
from agent.rules.derived_edge import derived_parent_edge
from agent.rules.fallback_mates import fallback_mates
from agent.rules.frame_average import FrameAverager
from agent.rules.latency_damping import latency_gain
from agent.rules.latency_debounce import RISE_S_PER_S, LatencyWatch
from agent.rules.parent_flight import take_edge
from agent.rules.quiet_backoff import next_tick
from agent.rules.search import HeightSearch
from agent.rules.seen_by_others import SightedIn, Sightings, VectorsOfMates, same_sightings
from agent.tree_poses import SwarmTree, TreeLayouts

PLAN = two_swarm_plan(4)
EDGE = (-0.07, 0.0, 0.0)  # a child's vector to its parent, as planned
X = np.array([1.0, 0.0, 0.0])
Y = np.array([0.0, 1.0, 0.0])


def _x_tree(xs: list[float], parents: list[int]) -> SwarmTree:
    """A swarm with members 100, 101, ... at these X positions and these parents (local indices, -1: the primary)."""
    members = tuple(100 + k for k in range(len(xs)))
    targets = np.column_stack([xs, np.zeros(len(xs)), np.zeros(len(xs))])
    return SwarmTree(members, tuple(-1 if p < 0 else 100 + p for p in parents), targets)


# ---- the registry ---------------------------------------------------------------------------------------------------
def test_every_option_the_rules_name_is_a_core_option_and_every_off_value_is_accepted():
    names = {f.name for f in fields(CoreConfig)}
    rule_files = [p for p in Path(agent.rules.__file__).parent.glob("*.py") if p.name != "__init__.py"]
    assert len(RULES) == len(rule_files)  # one per file of agent/rules
    for rule, (options, off) in RULES.items():
        assert set(options) <= names, rule
        assert off and set(off) <= set(options), rule  # switched off by its own options
        for base in (CoreConfig(), CoreConfig(average_frames=3, settle_sigmas=2.0)):  # averaging is off by default
            config = replace(base, **off)  # CoreConfig checks its values (__post_init__)
            assert all(getattr(config, k) == v and type(v) is type(getattr(base, k)) for k, v in off.items()), rule


# ---- dead band ------------------------------------------------------------------------------------------------------
def test_dead_band_flies_the_mean_of_two_agreeing_in_band_corrections_at_most_limit_times():
    band = DeadBand(limit=2)
    assert band.confirm(1e-4 * X) == (pytest.approx(1e-4 * X), False)  # nothing to confirm it yet
    v, fly = band.confirm(1.6e-4 * X)  # differs by 0.6e-4 < half their mean (0.65e-4): confirmed
    assert fly and np.allclose(v, 1.3e-4 * X) and band.frame is None and band.moves == 1
    band.confirm(1e-4 * X)
    v, fly = band.confirm(1.7e-4 * X)  # differs by 0.7e-4 > 0.675e-4: noise, kept for the next one
    assert not fly and np.allclose(v, 1.7e-4 * X) and np.allclose(band.frame, 1.7e-4 * X)
    assert band.confirm(1.7e-4 * X)[1] and band.moves == 2
    band.confirm(1e-4 * X)
    assert band.confirm(1e-4 * X) == (pytest.approx(1e-4 * X), False)  # the limit: no third in-band move


def test_dead_band_does_not_confirm_a_correction_that_turned_around():
    band = DeadBand(limit=5)
    band.confirm(1e-4 * X)
    assert not band.confirm(-1e-4 * X)[1]  # the same length the other way: pure noise
    assert not band.confirm(1e-4 * Y)[1]  # at right angles: |v - last| = √2·1e-4 > half of |mean| = 0.35e-4


def test_switched_off_dead_band_flies_an_in_band_correction_at_once():
    def moves(config: CoreConfig) -> list[int]:
        member, _ = landed(PLAN, 1, config)
        member.handle(MessageReceived(1.1, Pose(0, 1, 0, -1, None, 0, 0.0)))
        counts = []
        for k, x in enumerate((-0.0706, -0.0703, -0.0703)):  # 0.3 mm (settles it), then 0.15 mm twice (in band)
            now = 1.2 + 0.4 * k
            out = answer(member, now, member.handle(TimerFired(now, "debounce")), {0: (x, 0.0, 0.0)})
            counts.append(sum(isinstance(a, Move) for a in out))
            if counts[-1]:
                member.handle(MoveFinished(now + 0.1))
        return counts

    assert moves(CoreConfig()) == [1, 0, 1]  # the in-band one waits for the next frame to confirm it
    assert moves(replace(CoreConfig(), **RULES["dead band"][1])) == [1, 1, 1]


# ---- search ---------------------------------------------------------------------------------------------------------
def test_height_search_moves_are_relative_and_the_dwell_doubles_up_to_sixteen_times():
    search = HeightSearch(step_m=1.0, dwell_s=1.0, reach_m=1.5)  # one cycle: +1, -1, back to 0 (2 is beyond reach)
    z, steps, gaps, last = 0.0, [], [], 0
    for now in range(0, 200):
        step = search.step(float(now))
        if step is not None:
            z += step[2]
            assert z == search.z and step[0] == step[1] == 0.0  # each move is the change of height, not the height
            steps.append(search.z)
            gaps.append(now - last)
            last = now
    assert steps[:6] == [1.0, -1.0, 0.0, 1.0, -1.0, 0.0]
    assert gaps[:18] == [1] * 3 + [2] * 3 + [4] * 3 + [8] * 3 + [16] * 6  # doubles per fruitless cycle, 16× at most
    search.reset()
    assert search.step(500.0) is None and search.step(501.0)[2] == 1.0  # found and lost again: from the start


def test_height_search_starts_again_from_the_nearest_heights_only_after_a_landing_since_it_started():
    search = HeightSearch(step_m=1.0, dwell_s=1.0, reach_m=5.0)
    heights = [search.z for now in range(5) if search.step(float(now)) is not None]
    assert heights == [1.0, -1.0, 2.0, -2.0]  # started at 0 s, out at two steps by 4 s
    search.restart_after(landed=-1.0, now=4.5)  # a landing before the zigzag started: nothing new
    assert search.step(5.0)[2] == 5.0  # on to +3
    search.restart_after(landed=5.2, now=5.5)
    assert search.step(6.0) is None  # a dwell where it is first
    assert search.step(6.5)[2] == -2.0 and search.z == 1.0  # then the nearest height around the same centre


def test_a_searching_member_zigzags_again_from_the_nearest_heights_once_its_placed_parent_lands_somewhere_new():
    def step_after_parent_moves(parent_move_m: float) -> float:
        lost, _ = landed(PLAN, 2, CoreConfig())  # sees nobody from t = 1 s: astray, its zigzag +3, -3, +6 cm
        moves = []
        for now in (1.3, 1.7, 2.4, 3.1, 3.8, 4.5):
            out = answer(lost, now, lost.handle(TimerFired(now, "debounce")), {})
            moves += [a.vector[2] for a in out if isinstance(a, Move)]
            if lost.moving:
                lost.handle(MoveFinished(now + 0.1))
            if len(moves) == 3:
                assert lost.search.z == pytest.approx(0.06)
                pose = Pose(1, 1, 0, 0, None, 0, 0.0, motion=(0.0, 0.0, parent_move_m))
                lost.handle(MessageReceived(now + 0.15, pose))  # its parent, placed, moves (and lands in time)
        return float(moves[3])

    assert step_after_parent_moves(-0.10) == pytest.approx(-0.03)  # back to +3 cm: the nearest heights first
    assert step_after_parent_moves(-0.02) == pytest.approx(-0.12)  # a move within a step: on to -6 cm


def test_switched_off_height_search_never_moves():
    search = HeightSearch(step_m=0.0, dwell_s=0.1, reach_m=1.0)
    assert all(search.step(t / 10) is None for t in range(100))


def test_an_astray_fls_flies_the_height_search_only_while_the_rule_is_on():
    def moves_while_lost(config: CoreConfig) -> list[np.ndarray]:
        lost, _ = landed(PLAN, 2, config)  # sees nobody from the moment it lands (t = 1 s): astray
        out = []
        for now in (1.3, 1.7):
            out += answer(lost, now, lost.handle(TimerFired(now, "debounce")), {})
        assert lost.astray
        return [a.vector for a in out if isinstance(a, Move)]

    (up,) = moves_while_lost(CoreConfig())  # 0.7 s lost, more than the 0.6 s dwell: the first height, +3 cm
    np.testing.assert_allclose(up, (0.0, 0.0, CoreConfig().search_step_m))
    assert moves_while_lost(replace(CoreConfig(), **RULES["search"][1])) == []


def test_an_astray_fls_that_sees_its_parent_flies_by_it_instead_of_searching_on_only_while_the_rule_is_on():
    """FLS 2 sees nobody, then only its parent, whose own edge it has not heard of: still astray (nothing relates it
    to the primary), but the frame gives it its place beside the parent."""
    def move_on_sight(config: CoreConfig) -> np.ndarray:
        lost, _ = landed(PLAN, 2, config)
        lost.handle(MessageReceived(1.1, Pose(1, 1, 0, 0, None, 0, 0.0)))  # its parent is there, its edge unknown
        answer(lost, 1.3, lost.handle(TimerFired(1.3, "debounce")), {})
        out = answer(lost, 1.7, lost.handle(TimerFired(1.7, "debounce")), {1: (-0.07, 0.01, 0.0)})
        assert lost.astray and bool(lost.view.known[lost.me])
        (move,) = [a.vector for a in out if isinstance(a, Move)]
        return move

    by_parent = move_on_sight(CoreConfig())
    assert by_parent[2] == 0.0 and by_parent[1] > 0.001  # towards where the parent says it should be
    off = move_on_sight(replace(CoreConfig(), **RULES["hold at the parent"][1]))
    np.testing.assert_allclose(off, (0.0, 0.0, CoreConfig().search_step_m))  # the search's next height


# ---- quiet back-off -------------------------------------------------------------------------------------------------
def test_quiet_backoff_doubles_while_quiet_up_to_its_cap_and_resets_at_once():
    tick = 0.5
    delays = [tick]
    for quiet in (True, True, True, False, True):
        delays.append(next_tick(tick, 1.5, delays[-1], quiet))
    assert delays == [0.5, 1.0, 1.5, 1.5, 0.5, 1.0]
    assert next_tick(tick, tick, tick, True) == tick  # the cap at the paper's tick: off


def test_a_settled_member_whose_exact_frames_repeat_backs_off_only_while_the_rule_is_on():
    def tick_delays(config: CoreConfig) -> list[float]:
        member, _ = landed(PLAN, 1, config)  # neither primary nor anchor
        member.handle(MessageReceived(1.1, Pose(0, 1, 0, -1, None, 0, 0.0)))
        delays, now = [], 1.5
        for _ in range(5):
            out = answer(member, now, member.handle(TimerFired(now, "tick")), {0: EDGE})  # exactly as planned
            delays += [a.delay for a in out if isinstance(a, StartTimer) and a.name == "tick"]
            now += delays[-1]
        return delays

    # The delay armed at a tick is the one the previous frame left: the second frame is the first repeat.
    assert tick_delays(CoreConfig()) == [0.5, 0.5, 1.0, 2.0, 2.0]
    assert tick_delays(replace(CoreConfig(), **RULES["quiet back-off"][1])) == [0.5] * 5


# ---- average before moving, settle within the noise ----------------------------------------------------------------
def test_frame_averager_returns_the_mean_and_sigmas_standard_errors_of_it():
    averager = FrameAverager(frames=3, sigmas=2.0)
    assert averager.active
    assert averager.add(1e-3 * X) is None and averager.add(2e-3 * X) is None
    mean, noise = averager.add(3e-3 * X)
    np.testing.assert_allclose(mean, 2e-3 * X)
    # sample variance (ddof 1) of 1, 2, 3 mm is 1 mm²; the standard error of the mean √(1/3) mm; times 2 sigmas
    assert noise == pytest.approx(2.0 * np.sqrt(1e-6 / 3))
    assert averager.frames == []  # the next mean starts afresh
    mean, noise = [averager.add(v) for v in (1e-3 * X, 1e-3 * Y, 0 * X)][-1]
    np.testing.assert_allclose(mean, (1e-3 / 3, 1e-3 / 3, 0.0))
    assert noise == pytest.approx(2.0 * np.sqrt((1e-6 / 3 + 1e-6 / 3) / 3))  # the spread of every axis counts


def test_frame_averager_without_sigmas_has_no_noise_floor_and_clear_drops_the_frames():
    averager = FrameAverager(frames=2, sigmas=0.0)
    averager.add(5e-3 * X)
    averager.clear()  # a move: that frame no longer describes where I am
    assert averager.add(1e-3 * X) is None
    mean, noise = averager.add(3e-3 * X)
    np.testing.assert_allclose(mean, 2e-3 * X)
    assert noise == 0.0
    assert not FrameAverager(frames=1, sigmas=3.0).active  # one frame: the paper


# ---- edge before the parent's flight --------------------------------------------------------------------------------
def test_an_edge_measured_before_the_parents_flight_gets_that_flight_added():
    rel, motion = np.zeros((1, 2, 3)), np.zeros((1, 2, 3))
    motion[0, 0] = (0.01, -0.02, 0.005)  # member 0, my parent, announced this move, landing at 2.0
    has_motion, landed, edge = np.array([[True, False]]), np.array([[2.0, 0.0]]), np.array(EDGE)

    def taken(at: float, applies: bool = True, moving_up: tuple[int, ...] = ()) -> tuple[float, ...]:
        take_edge(rel, motion, has_motion, landed, applies, 0, 1, 0, edge, at, np.array(moving_up, dtype=np.int64),
                  0.02)
        return tuple(rel[0, 1])

    assert taken(at=1.5) == pytest.approx((-0.06, -0.02, 0.005))  # measured before the move ended
    assert taken(at=2.5) == EDGE  # after it: the edge includes it
    assert taken(at=2.5, moving_up=(0,)) == pytest.approx((-0.06, -0.02, 0.005))  # I am that parent, still flying
    assert taken(at=1.5, applies=False) == EDGE  # the rule switched off


def test_switched_off_parent_flight_takes_an_edge_as_reported_while_the_parent_flies():
    def edge_of_2(config: CoreConfig) -> np.ndarray:
        keeper, _ = landed(PLAN, 3, config)
        keeper.handle(MessageReceived(1.1, Pose(1, 1, 0, 0, EDGE, 0, 0.0, (0.01, 0.0, 0.0))))  # parent 1 flies 1 cm
        keeper.handle(MessageReceived(1.1, Pose(2, 1, 0, 1, EDGE, 0, 0.0)))  # child 2's edge, measured before that
        return keeper.view.rel[keeper.tree.index[2]]

    np.testing.assert_allclose(edge_of_2(CoreConfig()), (-0.06, 0.0, 0.0), atol=1e-12)  # test_core.py has this side
    np.testing.assert_allclose(edge_of_2(replace(CoreConfig(), **RULES["edge before the parent's flight"][1])), EDGE)


def test_a_parent_that_has_not_yet_heard_its_body_land_takes_an_edge_measured_after_the_landing_as_it_is():
    # FLS 1 flies a correction at 2.0 s (its body lands 0.1 s later); its process is loaded and has not handled the
    # flight's end when child 2's edges arrive at 2.5 s, so the core still says it is moving.
    core, _ = landed(PLAN, 1, CoreConfig())
    core.handle(MessageReceived(1.9, Pose(0, 1, 0, -1, None, 0, 0.0, at=1.9)))
    out = answer(core, 2.0, core.handle(TimerFired(2.0, "debounce")), {0: (-0.08, 0.0, 0.0)})
    (move,) = [a for a in out if isinstance(a, Move)]
    assert core.moving and core.flight_ends == 2.0 + flight_time(float(np.linalg.norm(move.vector))) < 2.3
    k = core.tree.index[2]

    def edge_measured_at(at: float, seq: int) -> np.ndarray:
        core.handle(MessageReceived(2.5, Pose(2, seq, 0, 1, EDGE, 0, 0.0, at=at)))
        return core.view.rel[k]

    np.testing.assert_allclose(edge_measured_at(2.05, 1), np.add(EDGE, move.vector), atol=1e-12)  # in my flight
    np.testing.assert_allclose(edge_measured_at(2.3, 2), EDGE, atol=1e-12)  # after my body landed: as it is


# ---- blind members do not block -------------------------------------------------------------------------------------
def test_swarm_settled_leaves_out_blind_members_unless_they_block():
    heard = [True, True, True]
    assert swarm_settled(heard, [1e-4, -1.0, 2e-4], 5e-4, blind_block=False)
    assert not swarm_settled(heard, [1e-4, -1.0, 2e-4], 5e-4, blind_block=True)
    assert swarm_settled(heard, [1e-4, 0.0, 2e-4], 5e-4, blind_block=True)
    for blind_block in (False, True):
        assert not swarm_settled(heard, [1e-4, 6e-4, 2e-4], 5e-4, blind_block)  # one unsettled member: no round
        assert not swarm_settled([True, False, True], [1e-4, 0.0, 2e-4], 5e-4, blind_block)  # one not heard


# ---- fallback mates -------------------------------------------------------------------------------------------------
# Local indices: 0 primary at x 0; 1 (child of 0) at 0.07, 2 (of 1) at 0.14, 5 (of 2) at 0.25; 3 (of 0) at -0.08,
# 4 (of 3) at -0.15.
BRANCHED = _x_tree([0.0, 0.07, 0.14, -0.08, -0.15, 0.25], [-1, 0, 1, 0, 3, 2])


def test_fallback_mates_are_outside_my_subtree_and_not_my_parent_nearest_first():
    assert fallback_mates(BRANCHED, 1, 64, descendants=False) == (103, 104)  # 0.15 and 0.22 m away
    assert fallback_mates(BRANCHED, 1, 1, descendants=False) == (103,)
    assert fallback_mates(BRANCHED, 0, 64, descendants=False) == ()  # a primary's subtree is its whole swarm
    assert fallback_mates(BRANCHED, 1, 0, descendants=True) == ()  # off


def test_fallback_mates_with_descendants_include_my_subtree():
    assert fallback_mates(BRANCHED, 1, 64, descendants=True) == (102, 103, 105, 104)  # 0.07, 0.15, 0.18, 0.22 m
    assert fallback_mates(BRANCHED, 0, 3, descendants=True) == (101, 103, 102)  # 0.07, 0.08, 0.14 m


def test_switched_off_fallback_mates_measure_only_the_parent():
    def first_frame(config: CoreConfig) -> tuple[int, ...]:
        member, _ = landed(PLAN, 2, config)
        for fid, rel in ((0, None), (1, EDGE)):
            member.handle(MessageReceived(1.1, Pose(fid, 1, 0, fid - 1, rel, 0, 0.0)))
        return batches(member.handle(TimerFired(1.2, "debounce")))[-1]

    assert first_frame(CoreConfig()) == (1, 0)  # my parent, then swarm-mate 0 outside my subtree (3 is my child)
    assert first_frame(replace(CoreConfig(), **RULES["fallback mates"][1])) == (1,)


# ---- derived edge ---------------------------------------------------------------------------------------------------
CHAIN = TreeLayouts(_x_tree([0.0, 0.07, 0.14, 0.21], [-1, 0, 1, 2]))


def test_a_derived_edge_goes_through_the_first_mate_connected_to_my_parent():
    rel = np.array([[0, 0, 0], [-0.07, 0.01, 0.0], [0, 0, 0], [-0.07, 0.0, 0.0]])  # 1 reports itself 1 cm off in y
    known = np.array([False, True, False, True])  # me (2) cannot see my parent 1
    m_to_0 = np.array([-0.15, 0.0, 0.0])
    # I am at 0 - m = (0.15, 0, 0); 1 puts itself at (0.07, -0.01, 0): my edge is (-0.08, -0.01, 0).
    np.testing.assert_allclose(derived_parent_edge(CHAIN, 2, rel, known, [(0, m_to_0)]), (-0.08, -0.01, 0.0))
    # My child 3 is in my own part, not my parent's: it is skipped for the next mate.
    np.testing.assert_allclose(derived_parent_edge(CHAIN, 2, rel, known, [(3, np.array([0.07, 0.0, 0.0])),
                                                                          (0, m_to_0)]), (-0.08, -0.01, 0.0))
    assert derived_parent_edge(CHAIN, 2, rel, known, [(3, np.array([0.07, 0.0, 0.0]))]) is None
    assert derived_parent_edge(CHAIN, 0, rel, known, [(1, np.array([0.07, 0.0, 0.0]))]) is None  # a primary
    unknown = np.array([False, False, False, True])  # 1's edge unknown too: 0 is not connected to 1
    assert derived_parent_edge(CHAIN, 2, rel, unknown, [(0, m_to_0)]) is None


# ---- seen by others -------------------------------------------------------------------------------------------------
def _seen(src: int, seen: dict[int, tuple[float, float, float]]) -> SightedIn:
    return SightedIn(Pose(src, 1, 0, src - 1, EDGE, 0, 0.0, sighted_fids=tuple(seen),
                          sighted_vectors=tuple(seen.values())))


def test_sightings_take_the_reverse_vector_of_me_and_the_vector_to_my_anchor():
    s = Sightings()
    s.take(2.0, 1, _seen(101, {102: (0.07, 0.0, 0.0), 900: (0.0, 0.1, 0.0)}), 102, True, 900)
    np.testing.assert_allclose(s.of_me[1], (-0.07, 0.0, 0.0))  # k sees me at +v: I see k at -v
    vec, when = s.of_anchor[1]
    np.testing.assert_allclose(vec, (0.0, 0.1, 0.0))
    assert when == 2.0
    s.take(2.5, 3, _seen(103, {102: (0.07, 0.0, 0.0), 900: (0.0, 0.1, 0.0)}), 102, False, -1)
    assert 3 not in s.of_me and 3 not in s.of_anchor  # a frame from before I landed; not a primary: no anchor


def test_a_pose_that_names_an_fls_twice_gives_its_first_sighting():
    """As `tuple.index` found it when each receiver searched the pose itself."""
    pose = Pose(101, 1, 0, 100, EDGE, 0, 0.0, sighted_fids=(102, 900, 102),
                sighted_vectors=((0.07, 0.0, 0.0), (0.0, 0.1, 0.0), (9.0, 9.0, 9.0)))
    s = Sightings()
    s.take(2.0, 1, SightedIn(pose), 102, True, -1)
    np.testing.assert_array_equal(s.of_me[1], (-0.07, 0.0, 0.0))
    assert not s.of_anchor


def test_sightings_follow_the_announced_move_of_the_mate_that_took_them():
    s = Sightings()
    s.take(2.0, 1, _seen(101, {102: (0.07, 0.0, 0.0), 900: (0.0, 0.1, 0.0)}), 102, True, 900)
    s.follow_move(1, np.array([0.0, 0.0, 0.01]))  # k flies 1 cm up: farther from me by that, nearer the anchor
    np.testing.assert_allclose(s.of_me[1], (-0.07, 0.0, 0.01))
    np.testing.assert_allclose(s.of_anchor[1][0], (0.0, 0.1, -0.01))
    s.follow_move(2, np.array([1.0, 1.0, 1.0]))  # a mate that saw nothing: nothing changes
    np.testing.assert_allclose(s.of_me[1], (-0.07, 0.0, 0.01))


def test_vectors_of_mates_keep_a_dicts_order_in_one_array():
    """Rows in the order each slot was first set (a dict's: overwriting keeps the place), beyond the first array's 8
    rows; what the frame stacks is what was set; cleared, it starts afresh."""
    mates = VectorsOfMates()
    reference: dict[int, np.ndarray] = {}
    rng = np.random.default_rng(3)
    for k in [5, 1, 9, 1, *range(10, 30), 5]:
        v = rng.normal(size=3)
        mates[k] = reference[k] = v
    slots, vectors = mates.stacked()
    assert slots.tolist() == list(reference) and len(mates) == len(reference) == 23
    np.testing.assert_array_equal(vectors, np.array(list(reference.values())))
    assert [k for k, _ in mates.items()] == list(reference) and 9 in mates and 2 not in mates
    np.testing.assert_array_equal(mates[1], reference[1])
    mates[1][0] = 7.0  # a copy: the stored vector does not change
    np.testing.assert_array_equal(mates[1], reference[1])
    mates.clear()
    assert not mates and len(mates.stacked()[0]) == 0
    mates[4] = np.ones(3)
    assert mates.stacked()[0].tolist() == [4]


def test_the_anchor_through_mates_uses_the_nearest_fresh_sighting_of_my_part():
    rel = np.array([[0, 0, 0], [-0.07, 0, 0], [-0.07, 0, 0], [-0.07, 0, 0]])
    known = np.array([False, True, True, True])
    s = Sightings()
    s.of_anchor = {1: (np.array([0.18, 0.0, 0.0]), 2.0), 2: (np.array([0.10, 0.0, 0.0]), 2.0)}
    # 2 is nearer its sighting than 1: through the tree 2 is at 0.14, so my anchor is at 0.24 (via 1: 0.25).
    np.testing.assert_allclose(s.anchor_via_mates(CHAIN, 0, rel, known, 2.0), (0.24, 0.0, 0.0))
    cut = np.array([False, True, False, True])  # 2's edge unknown: 2 is not in my part
    np.testing.assert_allclose(s.anchor_via_mates(CHAIN, 0, rel, cut, 2.0), (0.25, 0.0, 0.0))
    assert s.anchor_via_mates(CHAIN, 0, rel, known, 2.1) is None  # both sightings older than the anchor's stillness
    assert Sightings().anchor_via_mates(CHAIN, 0, rel, known, 0.0) is None


def test_same_sightings_are_the_same_fls_at_the_same_place_within_tolerance():
    a = [(5, (0.07, 0.0, 0.0)), (6, (0.0, 0.07, 0.0))]
    assert same_sightings(a, [(5, (0.07005, 0.0, 0.0)), (6, (0.0, 0.07, 0.0))], 1e-4)
    assert not same_sightings(a, [(5, (0.0702, 0.0, 0.0)), (6, (0.0, 0.07, 0.0))], 1e-4)
    assert not same_sightings(a, a[::-1], 1e-4) and not same_sightings(a, a[:1], 1e-4) and same_sightings([], [], 0.0)


def test_switched_off_seen_by_others_looks_for_no_astray_mate():
    def finder_frame(config: CoreConfig) -> tuple[list, list]:
        _lost, out = landed(PLAN, 2, config)
        (pose,) = published(out, Pose)
        assert pose.astray
        finder, _ = landed(PLAN, 0, config)
        finder.handle(MessageReceived(1.1, pose))
        out = answer(finder, 1.2, finder.handle(TimerFired(1.2, "debounce")), {2: (0.14, 0.0, 0.0)})
        return batches(out), [p.sighted_fids for p in published(out, Pose)]

    assert finder_frame(CoreConfig()) == ([(2,)], [(2,)])  # test_seen_by_others.py follows the sighting further
    frames, sighted = finder_frame(replace(CoreConfig(), **RULES["seen by others"][1]))
    assert frames == [] and all(f == () for f in sighted)


# ---- debounce by latency ---------------------------------------------------------------------------------------------
def test_the_debounce_stretches_to_a_multiple_of_the_latest_mates_delay_and_a_resent_copy_does_not_count():
    watch = LatencyWatch(3)
    assert watch.debounce_s(0.1, 3.0) == 0.1  # nothing heard yet: the configured debounce
    watch.saw(0, sent=10.0, now=10.002)  # a mate in my process or nearby: a few milliseconds
    assert watch.debounce_s(0.1, 3.0) == 0.1
    watch.saw(1, sent=10.0, now=10.15)  # a mate 150 ms away
    assert watch.debounce_s(0.1, 3.0) == pytest.approx(0.45)
    watch.saw(1, sent=10.0, now=10.6)  # a copy of its pose sent again after a back-off: its floor stays
    assert watch.floor_s[1] == pytest.approx(0.15 + 0.45 * RISE_S_PER_S)
    watch.saw(1, sent=11.0, now=11.01)  # it came closer: the floor follows at once
    assert watch.debounce_s(0.1, 3.0) == 0.1
    assert watch.debounce_s(0.1, 0.0) == 0.1  # off


def _move_of_2_after_a_mates_pose(config: CoreConfig, delay_s: float, resent: int = 0) -> np.ndarray:
    """FLS 2 (parent 1) hears its grandparent's and parent's poses sent `delay_s` before they arrive, then frames its
    parent 1 cm farther than planned: the move it flies."""
    core, _ = landed(PLAN, 2, config)
    sent = 1.2 - delay_s
    core.handle(MessageReceived(1.2, Pose(0, 1, 0, -1, None, 0, 0.0, at=sent, resent=resent)))
    core.handle(MessageReceived(1.2, Pose(1, 1, 0, 0, EDGE, 0, 0.0, at=sent, resent=resent)))
    out = answer(core, 1.3, core.handle(TimerFired(1.3, "debounce")), {1: (-0.08, 0.0, 0.0)})
    (move,) = [a for a in out if isinstance(a, Move)]
    return move.vector


def test_a_swarm_mate_far_away_halves_the_correction_and_a_copys_back_off_is_not_latency():
    assert latency_gain(0.2, 0.05, 0.5) == 0.5 and latency_gain(0.04, 0.05, 0.5) == 1.0
    assert latency_gain(0.2, 0.0, 0.5) == 1.0  # off
    near = _move_of_2_after_a_mates_pose(CoreConfig(), 0.0)
    assert near[0] < -0.005 and np.allclose(near[1:], 0.0)  # in one process: the tree-path correction, undamped
    np.testing.assert_allclose(_move_of_2_after_a_mates_pose(CoreConfig(), 0.2), near / 2, atol=1e-12)
    # the same delay on a copy that rule "retries" sent again is its back-off, not latency
    np.testing.assert_allclose(_move_of_2_after_a_mates_pose(CoreConfig(), 0.2, resent=1), near, atol=1e-12)
    off = replace(CoreConfig(), **RULES["damp by latency"][1])
    np.testing.assert_allclose(_move_of_2_after_a_mates_pose(off, 0.2), near, atol=1e-12)


# ---- debounce by lateness --------------------------------------------------------------------------------------------
def _debounce_after(config: CoreConfig, fired_at: float) -> tuple[float, float]:
    """FLS 2 hears its parent at 1.2 s, which arms a debounce due at 1.3 s that fires at `fired_at` (its process
    loaded); after that frame, the debounces that its parent's next pose arms, and the one after that."""
    core, _ = landed(PLAN, 2, config)
    waits = []
    for k, at in enumerate((1.2, fired_at + 0.01, 10.0)):
        out = core.handle(MessageReceived(at, Pose(1, k + 1, 0, 0, EDGE, 0, 0.0, at=at)))
        (timer,) = [a for a in out if isinstance(a, StartTimer) and a.name == "debounce"]
        waits.append(timer.delay)
        fired = fired_at if k == 0 else at + timer.delay  # then on time
        answer(core, fired, core.handle(TimerFired(fired, "debounce")), {1: (-0.07, 0.0, 0.0)})
    assert waits[0] == config.debounce_s
    return waits[1], waits[2]


def test_a_debounce_that_fired_late_stretches_the_next_one_and_one_on_time_restores_it():
    config = CoreConfig()
    assert _debounce_after(config, 1.3) == (0.1, 0.1)  # on time: nothing changes
    late, after = _debounce_after(config, 1.6)  # 0.3 s late
    assert late == pytest.approx(config.debounce_per_lateness * 0.3) and after == 0.1
    assert _debounce_after(replace(config, **RULES["debounce by lateness"][1]), 1.6) == (0.1, 0.1)  # off
    assert CoreConfig.for_sensor("model").debounce_per_lateness == 0.0  # and off with a noisy camera
    assert CoreConfig.for_sensor("none").debounce_per_lateness == config.debounce_per_lateness > 0.0


def test_a_parents_move_heard_after_the_childs_edge_already_saw_it_is_not_added_again():
    from agent.core.swarm_view import SwarmView

    tree = SwarmTree((0, 1, 2), (-1, 0, 1), np.array([[0.0, 0, 1], [0.07, 0, 1], [0.14, 0, 1]]))
    view = SwarmView(tree, me=0)
    view.rel[2] = (-0.07, 0.0, 0.0)  # FLS 2's edge to its parent 1
    move = np.array([0.01, 0.0, 0.0])
    view.measured_at[2] = 5.0
    view.dead_reckon(1, move, landed=4.9)  # 1 landed before 2 measured: 2's edge already includes the move
    np.testing.assert_allclose(view.rel[2], (-0.07, 0.0, 0.0))
    view.dead_reckon(1, move, landed=5.2)  # a later move: 2's edge predates it and lengthens
    np.testing.assert_allclose(view.rel[2], (-0.06, 0.0, 0.0))
    np.testing.assert_allclose(view.rel[1], -2 * move)  # the mover's own edge shortens by both
