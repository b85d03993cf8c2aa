"""Rule "long astray excused": a primary that relates itself to more than half of its swarm stops waiting for members
astray for `astray_excused_s`, so that one lost member does not hold its swarm (and the swarms below) in place."""

import numpy as np
from tiny_plans import answer, chain_plan, landed

from agent.config import CoreConfig
from agent.events import MeasureBatch, MessageReceived, TimerFired
from agent.protocol import Notify, Pose
from agent.rules.astray_excused import AstrayTimes

EDGE = (-0.07, 0.0, 0.0)  # a child's vector to its parent, as planned


def test_a_member_counts_as_long_astray_from_when_it_first_said_so_and_starts_again_once_it_did_not():
    times = AstrayTimes()
    astray = np.array([False, True, False, True])
    assert times.long_astray(astray, 1.0, 2.0) == frozenset()
    assert times.long_astray(astray, 3.0, 2.0) == {1, 3}
    astray[3] = False
    assert times.long_astray(astray, 3.5, 2.0) == {1}
    astray[3] = True
    assert times.long_astray(astray, 4.0, 2.0) == {1}  # 3 astray again since 4.0 s
    assert times.long_astray(astray, 6.0, 2.0) == {1, 3}


def _asks_for_its_anchor(config: CoreConfig, astray: tuple[int, ...]) -> list[bool]:
    """Swarm 1 of `chain_plan(2, 6)` (primary 6, chain 6 → 7 → ... → 11, anchored to FLS 5), its members settled at
    their planned edges but those in `astray`, which say they are astray and report no edge; its anchor notifies
    before each of the primary's frames at 1.2, 2.0 and 2.8 s. Whether the primary looks at its anchor after each."""
    primary, _ = landed(chain_plan(2, 6), 6, config)
    asked = []
    for now in (1.2, 2.0, 2.8):
        out = primary.handle(MessageReceived(now - 0.1, Notify(5, int(now * 10), 6, "inter")))
        for fid in range(7, 12):
            lost = fid in astray
            out += primary.handle(MessageReceived(now - 0.1, Pose(fid, int(now * 10), 1, fid - 1,
                                                                  None if lost else EDGE, 0, -1.0 if lost else 1e-5,
                                                                  astray=lost)))
        out = answer(primary, now, out + primary.handle(TimerFired(now, "debounce")), {})
        asked.append((5,) in [a.targets for a in out if isinstance(a, MeasureBatch)])
    return asked


def test_a_primary_stops_waiting_for_a_member_astray_that_long_only_while_the_rule_is_on():
    # FLS 10 astray (so 11, below it, is cut off too): the primary relates itself to 6, 7, 8, 9, four of six
    assert _asks_for_its_anchor(CoreConfig(astray_excused_s=1.5), (10,)) == [False, False, True]
    assert _asks_for_its_anchor(CoreConfig(), (10,)) == [False] * 3


def test_a_primary_that_relates_itself_to_half_its_swarm_or_less_keeps_waiting():
    # FLS 8 astray: the primary relates itself to 6 and 7 only, two of six
    assert _asks_for_its_anchor(CoreConfig(astray_excused_s=1.5), (8,)) == [False] * 3
