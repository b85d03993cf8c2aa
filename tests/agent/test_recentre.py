"""Rule "recentre": a primary that cannot see its anchor first moves its settled swarm onto its members' mean
dead-reckoned position, from what each member says its own moves sum to (`Pose.own_moves`)."""

import numpy as np
import pytest
from tiny_plans import member_ticking, moved, primary_with_anchor_unseen, published

from agent.config import CoreConfig
from agent.protocol import Follow, Pose, decode, encode
from agent.rules.recentre import Recentre

ON = CoreConfig(recentre_swarm=True, landmarks=False)
OWN_MOVES = {5: (0.08, 0.0, 0.0), 6: (0.12, 0.0, 0.04), 7: (0.04, 0.0, -0.04)}


def test_the_shift_is_minus_the_mean_of_what_the_swarm_flew_given_once_and_never_for_one_alone():
    rule = Recentre()
    counted = np.ones(4, dtype=bool)
    assert rule.shift(0, np.zeros(3), counted, 0.03) is None  # nobody else said what they flew: alone
    for k, own_moves in ((1, (0.08, 0.0, 0.0)), (2, (0.12, 0.0, 0.04)), (3, (0.04, 0.0, -0.04))):
        rule.heard(k, own_moves)
    np.testing.assert_allclose(rule.shift(0, np.zeros(3), counted, 0.03), (-0.06, 0.0, 0.0))
    assert rule.shift(0, np.zeros(3), counted, 0.03) is None  # given already
    rule.heard(3, (0.20, 0.0, -0.04))  # member 3 flew 16 cm more on its own: the centroid moved by 4 cm
    np.testing.assert_allclose(rule.shift(0, np.zeros(3), counted, 0.03), (-0.04, 0.0, 0.0))
    rule.heard(2, (0.13, 0.0, 0.04))
    assert rule.shift(0, np.zeros(3), counted, 0.03) is None  # 2.5 mm more: within the least move
    counted[3] = False  # astray, say: not counted. The mean of 0, 8 and 13 cm along X, 4 cm up for member 2, less the
    # 10 cm given already
    np.testing.assert_allclose(rule.shift(0, np.zeros(3), counted, 0.0), (-0.07 + 0.10, 0.0, -0.04 / 3))


def test_a_primary_blind_to_its_anchor_first_moves_its_swarm_onto_the_mean_of_what_its_members_flew():
    primary, out = primary_with_anchor_unseen(ON, OWN_MOVES)
    (follow,) = published(out, Follow)
    np.testing.assert_allclose(follow.vector, (-0.06, 0.0, 0.0))  # -(0 + 8 + 12 + 4) / 4 cm along X
    assert primary.looking_for == 3 and not primary.inter_settled  # still looking for its anchor
    assert published(primary_with_anchor_unseen(CoreConfig(landmarks=False), OWN_MOVES)[1], Follow) == []  # rule off


def test_a_member_says_in_its_poses_what_it_flew_on_its_own_only_while_the_rule_is_on():
    def own_moves_said(config: CoreConfig) -> tuple[list, np.ndarray]:
        ticks = member_ticking(config, {0: (-0.05, 0.0, 0.0)}, 3)  # sees its parent 2 cm nearer than planned: flies
        # away from it
        return [pose.own_moves for out in ticks for pose in published(out, Pose)], sum(map(moved, ticks))

    said, flew = own_moves_said(CoreConfig(recentre_swarm=True))
    assert flew[0] > 0.005 and said[-1] == pytest.approx(tuple(flew))  # every move, the last one included
    said, flew = own_moves_said(CoreConfig())
    assert flew[0] > 0.005 and set(said) == {None}


def test_a_pose_without_own_moves_is_on_the_wire_as_before_and_one_with_it_comes_back_the_same():
    before = Pose(4, 9, 1, 3, (0.1, 0.0, 0.0), 2, 0.001, nth=9)
    assert b"own_moves" not in encode(before) and decode(encode(before)) == before
    with_it = Pose(4, 9, 1, 3, (0.1, 0.0, 0.0), 2, 0.001, nth=9, own_moves=(0.01, -0.02, 0.03))
    assert decode(encode(with_it)) == with_it
