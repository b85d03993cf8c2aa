"""The plan: everything a show needs to know about its FLSs, as arrays indexed by FLS id (fid = row).

A `Plan` is immutable. Its index (children, anchored primaries, swarm members) is built once so that one FLS's
slice of the plan, which the hub sends that FLS as its assignment, is taken in O(1).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

CAMERA_TYPES = ("top", "side", "bottom")
NO_FLS = -1


@dataclass(frozen=True)
class TrackingSensor:
    """The tracking device a plan is made for: its usable range and the FLS size (metres).

    [tmin_m, tmax_m] is where the sensor's error stays within what the application tolerates (`error_pct`).
    """

    tmin_m: float
    tmax_m: float
    fls_radius_m: float = 0.0
    camera: str = "wide"
    error_pct: float | None = None


@dataclass(frozen=True, eq=False)
class Plan:
    """A versioned plan (see docs/FORMATS.md for the file).

    Arrays (N = FLS count, S = swarm count):
      positions     (N, 3) float64  target coordinates, metres, Z up
      dark          (N,)   bool     True for a dark FLS (localizes, does not illuminate): a relay or a standby
      swarm         (N,)   int32    swarm id; 0 is the root swarm, a parent swarm has a smaller id than its children
      parent        (N,)   int32    FLS-tree parent, NO_FLS for the root of each FLS-tree (a swarm's primary)
      anchor        (N,)   int32    for a primary of a non-root swarm: its anchor in the parent swarm, else NO_FLS
      camera        (N,)   int8     index into CAMERA_TYPES of the camera that sees this FLS's anchor
      swarm_parent  (S,)   int32    parent swarm in the swarm-tree, NO_FLS for the root swarm
      standby       (N,)   bool     True for a reserve standby (dark, a leaf; it takes a failed FLS's role, issue 11);
                                    all False when the plan has none (planner.standbys)
    """

    positions: np.ndarray
    dark: np.ndarray
    swarm: np.ndarray
    parent: np.ndarray
    anchor: np.ndarray
    camera: np.ndarray
    swarm_parent: np.ndarray
    sensor: TrackingSensor
    seed: int
    source: str
    group_size: int
    options: dict[str, str] = field(default_factory=dict)
    planner_version: str = ""
    standby: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.standby is None:
            object.__setattr__(self, "standby", np.zeros(self.positions.shape[0], dtype=bool))

    @property
    def fls_count(self) -> int:
        return int(self.positions.shape[0])

    @property
    def swarm_count(self) -> int:
        return int(self.swarm_parent.shape[0])

    @cached_property
    def primaries(self) -> np.ndarray:
        """(S,) the FLS-tree root of each swarm (for the root swarm, its root FLS)."""
        roots = np.flatnonzero(self.parent == NO_FLS)
        out = np.full(self.swarm_count, NO_FLS, dtype=np.int32)
        out[self.swarm[roots]] = roots
        return out

    @cached_property
    def _children_csr(self) -> tuple[np.ndarray, np.ndarray]:
        return _csr(self.parent, self.fls_count)

    @cached_property
    def _anchored_csr(self) -> tuple[np.ndarray, np.ndarray]:
        return _csr(self.anchor, self.fls_count)

    @cached_property
    def _members_csr(self) -> tuple[np.ndarray, np.ndarray]:
        return _csr(self.swarm, self.swarm_count)

    def children(self, fid: int) -> np.ndarray:
        """FLS-tree children of `fid` (they localize relative to it)."""
        start, order = self._children_csr
        return order[start[fid]:start[fid + 1]]

    def anchored(self, fid: int) -> np.ndarray:
        """Primaries of child swarms that localize relative to `fid` (empty unless `fid` is an anchor)."""
        start, order = self._anchored_csr
        return order[start[fid]:start[fid + 1]]

    def members(self, sid: int) -> np.ndarray:
        """FLS ids of swarm `sid`, ascending."""
        start, order = self._members_csr
        return order[start[sid]:start[sid + 1]]


def _csr(owner: np.ndarray, groups: int) -> tuple[np.ndarray, np.ndarray]:
    """Group the indices i by owner[i] (ignoring NO_FLS): returns (start offsets of length groups+1, indices)."""
    valid = np.flatnonzero(owner != NO_FLS)
    order = valid[np.argsort(owner[valid], kind="stable")].astype(np.int32)
    counts = np.bincount(owner[valid], minlength=groups)
    start = np.zeros(groups + 1, dtype=np.int64)
    np.cumsum(counts, out=start[1:])
    return start, order
