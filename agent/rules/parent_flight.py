"""Rule "edge before the parent's flight" (option `parent_flight`)."""

from __future__ import annotations


def edge_with_parent_flight(edge: tuple[float, float, float],
                            flight: tuple[float, float, float] | None) -> tuple[float, float, float]:
    """Member k measured its parent before that parent's announced move (`flight`) ended: k never measures a parent it
    knows to be in flight, so the two started at the same moment and neither knew. The edge is therefore to where the
    parent was, and the parent's move, which the receiver already applied to the edge this one overwrites, must be
    applied again. Without this, FLSs that localize in lockstep (as a FOLLOW leaves them) lose their parents' moves
    from the tree and amplify each other."""
    if flight is None:
        return edge
    return (edge[0] + flight[0], edge[1] + flight[1], edge[2] + flight[2])
