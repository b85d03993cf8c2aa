"""`agent --loss P`: seeded per-receiver drops of FLS-to-FLS messages only."""

import pytest

from agent.protocol import Control, Follow, Notify, Pose, World
from agent.receive_loss import ReceiveLoss


def test_loss_drops_about_p_of_radio_messages_per_receiver_and_repeats_by_seed():
    pose = Pose(1, 1, 0, 0, None, 0)
    receivers = list(range(10))
    first = ReceiveLoss(0.3, 7, 0).keep(pose, receivers)
    loss = ReceiveLoss(0.3, 7, 0)
    kept = sum(len(loss.keep(pose, receivers)) for _ in range(2000))
    assert 0.67 < kept / 20000 < 0.73
    assert ReceiveLoss(0.3, 7, 0).keep(pose, receivers) == first  # same seed, same draws
    assert any(ReceiveLoss(0.3, s, 0).keep(pose, receivers) != first for s in range(8, 12))
    for message in (Follow(0, 2, 0, (0.0, 0.0, 0.0), False, 1), Notify(0, 3, 4, "inter")):
        assert sum(len(loss.keep(message, receivers)) for _ in range(100)) < 900  # radio too: lost as well


def test_physics_and_hub_commands_are_never_lost():
    loss = ReceiveLoss(0.9, 0, 0)
    for message in (World(1, 1, (0.0, 0.0, 0.0), False), Control(-1, 1, "stop", "isr", 0.0)):
        assert all(loss.keep(message, [1, 2, 3]) == [1, 2, 3] for _ in range(50))
    assert loss.as_dict() == {"probability": 0.9, "seed": 0, "spawn_key": [2, 0]}
    with pytest.raises(ValueError, match=r"loss 1\.0"):
        ReceiveLoss(1.0, 0, 0)
