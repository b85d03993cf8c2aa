"""The rules that keep paper mode whole when a camera's field of view hides an FLS's parent (issue 3): an astray FLS
is told where it is by whoever sees it, a primary that cannot see its anchor reaches it through a swarm-mate, a child
that cannot see its parent broadcasts the edge derived from what it sees, and a settled FLS ignores sub-threshold
noise (dead band). Chains along X, 7 cm apart: swarm 0 is FLS 0-1-2-3, swarm 1 is 4-5-6-7 anchored to FLS 3."""

import numpy as np
from tiny_plans import two_swarm_plan

from agent.config import CoreConfig
from agent.core import FlsCore
from agent.events import MeasureBatch, MeasuredBatch, MessageReceived, Move, MoveFinished, Publish, Started, TimerFired
from agent.protocol import Follow, Notify, Pose
from orchestrator.assignments import assignment_for

EDGE = (-0.07, 0.0, 0.0)  # a child's vector to its parent, as planned


def _landed(fid: int, config: CoreConfig | None = None) -> tuple[FlsCore, list]:
    core = FlsCore(assignment_for(two_swarm_plan(4), fid), config or CoreConfig())
    core.handle(Started(0.0))
    return core, core.handle(MoveFinished(1.0))


def _published(actions: list, kind=Pose) -> list:
    return [a.message for a in actions if isinstance(a, Publish) and isinstance(a.message, kind)]


def _frame(core: FlsCore, now: float, seen: dict[int, tuple[float, float, float]]) -> list:
    """Localize now, the camera seeing only the FLSs in `seen` (fid -> vector)."""
    out = core.handle(TimerFired(now, "debounce"))
    batch = [a for a in out if isinstance(a, MeasureBatch)]
    if not batch:
        return out
    targets = batch[-1].targets
    vectors = np.array([seen.get(t, (np.nan,) * 3) for t in targets], dtype=float)
    return out + core.handle(MeasuredBatch(now, targets, vectors))


def test_an_astray_fls_is_sighted_by_a_mate_and_moves_toward_where_that_puts_it():
    lost, out = _landed(2)  # sees nobody after landing
    (pose,) = _published(out)
    assert pose.astray and lost.astray
    finder, _ = _landed(0)
    finder.handle(MessageReceived(1.1, pose))
    (sighting,) = _published(_frame(finder, 1.2, {2: (0.15, 0.0, 0.0)}))  # FLS 2 is 1 cm too far out
    assert sighting.sighted_fids == (2,) and sighting.sighted_vectors == ((0.15, 0.0, 0.0),)
    lost.handle(MessageReceived(1.2, sighting))  # at once, as in one process (later, rule 'damp by latency' acts)
    moves = [a for a in _frame(lost, 1.4, {}) if isinstance(a, Move)]
    # Related to FLS 0 alone: the mean over {2, 0} of the 1 cm discrepancy is half of it, toward FLS 0.
    assert len(moves) == 1 and np.allclose(moves[0].vector, (-0.005, 0.0, 0.0)) and not lost.astray


def test_a_sighting_taken_before_the_astray_fls_landed_is_ignored():
    lost, _ = _landed(2)
    stale = Pose(0, 5, 0, -1, None, 0, 0.0, sighted_fids=(2,), sighted_vectors=((0.15, 0.0, 0.0),))
    lost.handle(MessageReceived(1.005, stale))  # within the landing margin: measured while it was still flying
    assert not lost.sightings.of_me


def _settled_swarm_1_primary() -> FlsCore:
    primary, _ = _landed(4)
    primary.handle(MessageReceived(1.1, Notify(3, 1, 4, "inter")))
    for fid in (5, 6, 7):
        primary.handle(MessageReceived(1.1, Pose(fid, 1, 1, fid - 1, EDGE, 0, 1e-5)))
    return primary


def test_a_primary_that_cannot_see_its_anchor_asks_its_swarm_and_localizes_through_the_mate_that_sees_it():
    primary = _settled_swarm_1_primary()
    out = _frame(primary, 1.2, {})  # settled, notified: it measures its anchor, which it cannot see
    assert [a.targets for a in out if isinstance(a, MeasureBatch)][-1] == (2, 1, 0)  # rule "landmarks"
    out += primary.handle(MeasuredBatch(1.2, (2, 1, 0), np.full((3, 3), np.nan)))  # it sees none of them either
    assert _published(out)[-1].looking_for == 3 and not _published(out, Follow)
    member, _ = _landed(5)
    member.handle(MessageReceived(1.25, _published(out)[-1]))
    (report,) = _published(_frame(member, 1.3, {4: EDGE, 3: (-0.15, 0.0, 0.0)}))  # swarm 1 is 1 cm too far out
    assert report.sighted_fids == (3,)
    primary.handle(MessageReceived(1.3, report))
    out = _frame(primary, 1.4, {})
    out += primary.handle(MeasuredBatch(1.4, (3,), np.full((1, 3), np.nan)))
    (follow,) = _published(out, Follow)
    # Through the tree FLS 5 is 7 cm beyond me, so my anchor is at -8 cm instead of -7: the swarm moves back 1 cm.
    assert np.allclose(follow.vector, (-0.01, 0.0, 0.0))


def test_a_child_that_cannot_see_its_parent_broadcasts_the_edge_derived_from_a_mate_it_sees():
    child, _ = _landed(2)
    child.handle(MessageReceived(1.1, Pose(0, 1, 0, -1, None, 0, 0.0)))
    child.handle(MessageReceived(1.1, Pose(1, 1, 0, 0, EDGE, 0, 0.0)))
    poses = _published(_frame(child, 1.2, {0: (-0.14, 0.0, 0.0)}))  # FLS 1 out of view, FLS 0 where planned
    assert poses[-1].derived and np.allclose(poses[-1].rel, EDGE)
    off = FlsCore(assignment_for(two_swarm_plan(4), 2), CoreConfig(derive_edges=False))
    off.handle(Started(0.0))
    off.handle(MoveFinished(1.0))
    off.handle(MessageReceived(1.1, Pose(0, 1, 0, -1, None, 0, 0.0)))
    off.handle(MessageReceived(1.1, Pose(1, 1, 0, 0, EDGE, 0, 0.0)))
    assert _published(_frame(off, 1.2, {0: (-0.14, 0.0, 0.0)}))[-1].rel is None


def test_a_settled_fls_flies_an_in_band_correction_only_once_the_next_frame_confirms_it_and_only_once():
    member, _ = _landed(1)
    member.handle(MessageReceived(1.1, Pose(0, 1, 0, -1, None, 0, 0.0)))

    def moves(now: float, parent: tuple[float, float, float]) -> list:
        out = [a for a in _frame(member, now, {0: parent}) if isinstance(a, Move)]
        if out:
            member.handle(MoveFinished(now + 0.1))
        return out

    # 0.6 mm off (a 0.3 mm correction: its half): not settled before, so it flies it at once, and is settled now.
    assert len(moves(1.2, (-0.0706, 0.0, 0.0))) == 1
    # A 0.15 mm correction, inside the band: kept for the next frame, not flown.
    assert moves(1.6, (-0.0703, 0.0, 0.0)) == []
    # The next frame says 0.15 mm in another direction (noise): they disagree, nothing is flown...
    assert moves(2.0, (-0.0703, 0.0003, 0.0)) == []
    confirmed = moves(2.4, (-0.0703, 0.0003, 0.0))  # ...and the one after agrees with it: their mean is flown
    assert len(confirmed) == 1 and np.allclose(confirmed[0].vector, (-0.00015, 0.00015, 0.0))
    # Once only, until a correction leaves the band.
    assert moves(2.8, (-0.0703, 0.0003, 0.0)) == [] and moves(3.2, (-0.0703, 0.0003, 0.0)) == []


def test_the_height_search_zigzags_within_its_reach_and_slows_down_after_each_fruitless_cycle():
    from agent.rules.search import HeightSearch

    search = HeightSearch(step_m=0.03, dwell_s=0.5, reach_m=0.07)
    heights, times, now = [], [], 0.0
    assert search.step(now) is None  # lost just now: dwell first
    while len(heights) < 10:
        now += 0.05
        step = search.step(now)
        if step is not None:
            heights.append(round(search.z, 3))
            times.append(round(now, 2))
            assert step[0] == step[1] == 0.0
    assert heights[:5] == [0.03, -0.03, 0.06, -0.06, 0.0]  # ±3, ±6 cm, then back (±9 cm is beyond the reach)
    gaps = np.diff(times)
    assert np.allclose(gaps[:4], 0.5, atol=0.06) and np.allclose(gaps[5:9], 1.0, atol=0.06)  # the second cycle: 2×
