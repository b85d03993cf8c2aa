"""Hot standbys at the core (issue 11, agent.standby_takeover): a dark relay that stands in for a lit role leaves its
children under the dead id in its old slot. Their edges up are never known again, so a primary that waited to relate
itself to them would never place its swarm against its anchor again (on the chess_408 draws of seeds 0 and 1 that
froze whole swarms 1.6-3 mm off, docs/REPRODUCTION.md). Swarm 1 of the chain plan, 4 -> 5 -> 6 -> 7, anchored on FLS
3: FLS 7 fails and 5 stands in for it, so the dead 7 holds 5's old slot and 6 (with 5 below it now) hangs from it."""

from dataclasses import replace

from tiny_plans import batches, chain_plan, landed

from agent.config import CoreConfig
from agent.events import MessageReceived
from agent.protocol import HUB_ID, Notify, Pose, Takeover
from agent.standby_takeover import cut_off
from orchestrator.assignments import assignment_for

PLAN = chain_plan(2)
EDGE = (-0.07, 0.0, 0.0)  # a child's vector to its parent, as planned


def _relay_takes_7() -> Takeover:
    seven = assignment_for(PLAN, 7)
    return Takeover(HUB_ID, 1, 7, 5, 1, anchor=-1, anchor_target=None, anchored=(), camera=seven.camera)


def test_a_primary_whose_relay_stood_in_below_it_still_places_its_swarm_against_its_anchor():
    primary, _ = landed(PLAN, 4, CoreConfig())
    assert primary.handle(MessageReceived(1.05, _relay_takes_7())) == []
    assert primary.tree.members == (4, 7, 6, 5) and primary.vacated == {1}
    assert cut_off(primary.tree, primary.vacated) == 3  # the dead one's slot and the two below it
    primary.handle(MessageReceived(1.1, Pose(6, 1, 1, 7, None, 0, 1e-5)))  # it cannot see its (dead) parent
    primary.handle(MessageReceived(1.1, Pose(5, 1, 1, 6, EDGE, 0, 1e-5)))
    out = primary.handle(MessageReceived(1.2, Notify(3, 1, 4, "inter")))
    assert batches(out) == [(3,)]  # its anchor: the swarm is whole but for what it cannot relate itself to


def test_a_vacated_leaf_cuts_off_itself_alone():
    primary, _ = landed(PLAN, 4, CoreConfig())
    primary.handle(MessageReceived(1.05, _relay_takes_7()))
    assert cut_off(primary.tree, frozenset()) == 0
    assert cut_off(primary.tree, frozenset({3})) == 1  # a leaf's slot (a reserve's, or a crossing one's): itself
    leaf = replace(_relay_takes_7(), failed=6, standby=7)  # a reserve-like swap of two neighbours: no one cut off
    other, _ = landed(PLAN, 4, CoreConfig())
    other.handle(MessageReceived(1.05, leaf))
    assert other.tree.members == (4, 5, 7, 6) and cut_off(other.tree, other.vacated) == 1
