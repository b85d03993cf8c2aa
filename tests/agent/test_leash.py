"""Rule "leash": a member's own moves since it landed sum to at most `leash_reach` times the dead-reckoning bound of
its deployment flight (L tan 5°); a move that would go beyond is cut short on the bound."""

import math

import numpy as np
import pytest
from tiny_plans import landed, member_ticking, moved, two_swarm_plan

from agent.config import CoreConfig
from agent.rules.leash import leashed

TAN_5 = math.tan(math.radians(5.0))


def test_a_move_within_the_bound_is_flown_as_it_is_and_one_beyond_ends_on_the_bound():
    own = np.array([0.03, 0.0, 0.0])
    v = np.array([0.0, 0.02, 0.0])
    assert leashed(own, v, 0.05) is v  # |(3, 2, 0) cm| = 3.6 cm
    cut = leashed(own, np.array([0.0, 0.0, 0.08]), 0.05)  # to (3, 0, 8) cm: 8.5 cm out
    np.testing.assert_allclose(np.linalg.norm(own + cut), 0.05)
    np.testing.assert_allclose((own + cut) / 0.05, np.array([0.03, 0.0, 0.08]) / np.hypot(0.03, 0.08))
    back = leashed(np.array([0.06, 0.0, 0.0]), np.array([-0.01, 0.0, 0.0]), 0.05)  # beyond already: onto the bound
    np.testing.assert_allclose(back, (-0.01, 0.0, 0.0))


def _flown(config: CoreConfig, seen: dict, frames: int = 40) -> tuple[list[np.ndarray], float]:
    """The running sums of a chain member's own moves over `frames` frames each seeing `seen` (`member_ticking`), and
    the dead-reckoning bound of its deployment flight (from the origin)."""
    sums = np.cumsum([moved(out) for out in member_ticking(config, seen, frames)], axis=0)
    return list(sums), float(np.linalg.norm(two_swarm_plan(4).positions[1])) * TAN_5


def test_an_astray_member_on_a_leash_searches_no_farther_than_the_bound_and_without_it_as_far_as_its_reach():
    sums, dead_reckoning_m = _flown(CoreConfig(leash_reach=0.4), {})  # it sees nobody: astray, searching heights
    farthest = max(np.linalg.norm(s) for s in sums)
    assert farthest == pytest.approx(0.4 * dead_reckoning_m)  # cut short on the bound, and never beyond
    sums, _ = _flown(CoreConfig(), {})
    assert max(np.linalg.norm(s) for s in sums) > 1.5 * 0.4 * dead_reckoning_m  # its zigzag goes on out


def test_a_member_that_relates_itself_to_its_swarm_is_not_leashed():
    sums, dead_reckoning_m = _flown(CoreConfig(leash_reach=0.5), {0: (-0.05, 0.0, 0.0)}, frames=12)  # its parent
    # 2 cm nearer than planned in every frame, as if each move took it nowhere: it flies on
    assert np.linalg.norm(sums[-1]) > 2 * 0.5 * dead_reckoning_m


def test_the_bound_is_of_the_deployment_flight_and_the_model_sensor_puts_members_on_a_leash():
    member, _ = landed(two_swarm_plan(4), 1, CoreConfig(leash_reach=1.5))  # (flown from the origin)
    assert member.leash_m == pytest.approx(1.5 * TAN_5 * np.linalg.norm(two_swarm_plan(4).positions[1]))
    assert CoreConfig.for_sensor("model").leash_reach == 1.5
    assert CoreConfig.for_sensor("reference").leash_reach == CoreConfig.for_sensor("none").leash_reach == 0.0
    with pytest.raises(ValueError, match="leash_reach"):
        CoreConfig(leash_reach=-1.0)
