"""A primary alone in its swarm (k-means leaves a few: three of the 275 swarms of the skateboard at G = 5) relates
itself to all of its swarm, so it is never astray. Were it, it would search by height for swarm-mates it does not have
for the whole show (docs/REPRODUCTION.md section 4, session 22: 12–16 m flown, and 120–480 mm off its parent swarm)."""

from tiny_plans import chain_plan, landed, moved, ticking

from agent.config import CoreConfig


def _primary_seeing_nobody(per_swarm: int) -> tuple[bool, float]:
    """Swarm 1's primary of `chain_plan(2, per_swarm)` with the model sensor's rules, landed, through 20 s of ticks
    (`ticking`), its camera seeing nobody: whether it ends astray, and how far its own moves took it."""
    primary, _ = landed(chain_plan(2, per_swarm), per_swarm, CoreConfig.for_sensor("model"))
    flown = sum(float(abs(moved(tick)).sum()) for tick in ticking(primary, {}, 40))
    return primary.astray, flown


def test_a_primary_alone_in_its_swarm_is_not_astray_and_does_not_search():
    assert _primary_seeing_nobody(1) == (False, 0.0)


def test_a_primary_that_sees_none_of_its_members_is_astray_and_searches():
    astray, flown = _primary_seeing_nobody(2)
    assert astray
    assert flown > 0.1  # its height zigzag
