"""The planner's working record between steps: a plan without camera types, plus the order links are visited in.

The reference's dark-FLS rule hands out ids in the order it meets the links (its JSON key order), so an imported
reference plan keeps that order here; our own plans visit links by ascending FLS id.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.plan import NO_FLS


@dataclass(frozen=True, eq=False)
class Layout:
    """Arrays as in `Plan` (N FLSs, S swarms), metres, plus visit orders.

      fls_link_order  (N-S,) int  FLS-tree children (every FLS with a parent), in the order links are visited
      swarm_link_order (S-1,) int primaries of swarms 1…S-1, in the order swarm-tree links are visited
    """

    positions: np.ndarray
    dark: np.ndarray
    swarm: np.ndarray
    parent: np.ndarray
    anchor: np.ndarray
    swarm_parent: np.ndarray
    fls_link_order: np.ndarray
    swarm_link_order: np.ndarray

    @property
    def fls_count(self) -> int:
        return int(self.positions.shape[0])


def layout_in_fid_order(positions: np.ndarray, swarm: np.ndarray, parent: np.ndarray, anchor: np.ndarray,
                        swarm_parent: np.ndarray) -> Layout:
    """A layout of illuminating FLSs whose links are visited by ascending FLS id."""
    return Layout(
        positions=np.asarray(positions, dtype=np.float64), dark=np.zeros(len(positions), dtype=bool),
        swarm=np.asarray(swarm, dtype=np.int32), parent=np.asarray(parent, dtype=np.int32),
        anchor=np.asarray(anchor, dtype=np.int32), swarm_parent=np.asarray(swarm_parent, dtype=np.int32),
        fls_link_order=np.flatnonzero(parent != NO_FLS), swarm_link_order=np.flatnonzero(anchor != NO_FLS),
    )
