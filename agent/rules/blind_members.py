"""Rule "blind members do not block" (option `blind_members_block`, True switches it off)."""

from __future__ import annotations


def swarm_settled(heard: list[bool], corrections: list[float], threshold_m: float, blind_block: bool) -> bool:
    """Paper: a primary localizes against its anchor once every member's correction is below the threshold. A member
    that relates itself to nobody (it sees none of its swarm-mates, e.g. out of the camera's field of view) reports no
    correction (a negative one); waiting for it would stall the swarm for ever, so by this rule only the others count.
    With `blind_block` they block, as the bare paper rule does."""
    if not all(heard):
        return False
    if blind_block:
        return all(0.0 <= x < threshold_m for x in corrections)
    return all(x < threshold_m for x in corrections)
