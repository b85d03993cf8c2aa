"""Rule "edge before the parent's flight" (option `parent_flight`)."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def take_edge(rel: np.ndarray, motion: np.ndarray, has_motion: np.ndarray, landed: np.ndarray, applies: bool, r: int,
              k: int, up: int, edge: np.ndarray, at: float, moving_up: np.ndarray, margin_s: float) -> None:
    """Member k's reported `edge` to its parent `up` (-1: none), measured at `at` on its clock, into row r's view
    (`SwarmRows` arrays; `applies`: row r's core keeps this rule). If k measured its parent before that parent's
    announced move ended (`landed` + `margin_s`), or while the receiving row is that parent, its body in flight
    (`moving_up`: flying, and k measured before the flight's end),
    k never measures a parent it knows to be in flight, so the two started at the same moment and neither knew. The
    edge is therefore to where the parent was, and the parent's move, which the receiver already applied to the edge
    this one overwrites, must be applied again. Without this, FLSs that localize in lockstep (as a FOLLOW leaves them)
    lose their parents' moves from the tree and amplify each other. Compiled: it runs for every receiver of every
    pose (agent.core.pose_delivery)."""
    flight = False
    if up >= 0 and applies:
        flight = at < landed[r, up] + margin_s
        for flying in moving_up:
            flight = flight or flying == r
    again = flight and has_motion[r, up]
    for i in range(3):
        rel[r, k, i] = edge[i] + motion[r, up, i] if again else edge[i]
