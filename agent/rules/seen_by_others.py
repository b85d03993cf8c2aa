"""Rule "seen by others" (option `sight_astray_mates`).

A member that says it is astray (it sees neither its parent nor any swarm-mate outside its own subtree) is looked for
by the others, and whoever sees it sends it the vector in its pose (`sighted_fids`, `sighted_vectors`); it relates
itself to the tree through that, as if it had measured them. The same carries a primary's anchor: a primary that
cannot see its anchor asks its swarm to look (`looking_for`), and a member's sighting of the anchor, added to where
the tree puts that member, is the primary's vector to its anchor. A camera's field of view leaves an FLS that
deployment put far off seeing nobody, though others see it.
"""

from __future__ import annotations

import numpy as np

from agent.protocol import Pose
from agent.tree_poses import TreeLayouts
from agent.vectors import Vec, close
from swarical.portable import length

Sighted = list[tuple[int, Vec]]


class VectorsOfMates:
    """Vectors by member slot, in the order each slot was first set (a dict's order), kept in one array: a frame takes
    them all at once (`stacked`), where building an array from a dict's values cost a settled swarm's every frame
    some 40 of them (docs/BENCHMARKS.md "Sightings of me in one array")."""

    def __init__(self) -> None:
        self._at: dict[int, int] = {}  # slot -> row
        self._slots = np.empty(8, dtype=np.int64)
        self._vectors = np.empty((8, 3))

    def __len__(self) -> int:
        return len(self._at)

    def __contains__(self, k: int) -> bool:
        return k in self._at

    def __getitem__(self, k: int) -> np.ndarray:
        return self._vectors[self._at[k]].copy()

    def __setitem__(self, k: int, vector: np.ndarray) -> None:
        row = self._at.get(k)
        if row is None:
            row = self._at[k] = len(self._at)
            if row == len(self._slots):
                self._slots = np.concatenate([self._slots, np.empty(row, dtype=np.int64)])
                self._vectors = np.concatenate([self._vectors, np.empty((row, 3))])
            self._slots[row] = k
        self._vectors[row] = vector

    def items(self) -> list[tuple[int, np.ndarray]]:
        return [(k, self._vectors[row].copy()) for k, row in self._at.items()]

    def clear(self) -> None:
        self._at.clear()

    def stacked(self) -> tuple[np.ndarray, np.ndarray]:
        """(m,) slots and (m, 3) vectors, in order: views, valid until the next change."""
        m = len(self._at)
        return self._slots[:m], self._vectors[:m]


class SightedIn:
    """The sightings one pose carries, read once for all the receivers they concern (a landing swarm's pose names
    some 20 astray mates, each a receiver): each sighted FLS's first place in it (as `tuple.index` finds) and the
    vectors in one array."""

    __slots__ = ("at", "vectors")

    def __init__(self, msg: Pose) -> None:
        self.at: dict[int, int] = {}
        for j, fid in enumerate(msg.sighted_fids):
            self.at.setdefault(fid, j)
        self.vectors = np.array(msg.sighted_vectors, dtype=float)


class Sightings:
    """What swarm-mates' camera frames said about me and (primary) about my anchor."""

    def __init__(self) -> None:
        self.of_me = VectorsOfMates()  # member k -> vector from me to k, from k's camera frame
        self.of_anchor: dict[int, tuple[np.ndarray, float]] = {}  # member k -> (vector k -> anchor, when)

    def take(self, now: float, k: int, seen: SightedIn, me_fid: int, mine_valid: bool, anchor: int) -> None:
        """Member k's pose carries sightings (`seen`). Of me: the reverse of its vector relates me to k's part of the
        tree (kept only when `mine_valid`: a frame taken after I landed); of `anchor` (my anchor if I am a primary,
        else -1)."""
        j = seen.at.get(me_fid)  # as of the frame: the receiver then applies the move k announced with it, if any
        if j is not None and mine_valid:
            self.of_me[k] = -seen.vectors[j]
        a = seen.at.get(anchor) if anchor >= 0 else None
        if a is not None:
            self.of_anchor[k] = (seen.vectors[a].copy(), now)

    def follow_move(self, k: int, shift: np.ndarray) -> None:
        """Member k starts an announced move `shift`: it moves away from where its frame put me and its anchor."""
        if k in self.of_me:
            self.of_me[k] = self.of_me[k] + shift
        if k in self.of_anchor:
            vec, t = self.of_anchor[k]
            self.of_anchor[k] = (vec - shift, t)

    def anchor_via_mates(self, layouts: TreeLayouts, me: int, rel: np.ndarray, known: np.ndarray,
                         since: float) -> np.ndarray | None:
        """My vector to my anchor through the nearest swarm-mate of my part of the tree that saw it at or after
        `since` (when the anchor became stationary), or None."""
        fresh = [(k, vec) for k, (vec, t) in self.of_anchor.items() if t >= since]
        if not fresh:
            return None
        part, p = layouts.parts(rel, known)
        mine = [(k, vec) for k, vec in fresh if part[k] == part[me]]
        if not mine:
            return None
        k, vec = min(mine, key=lambda kv: length(kv[1]))
        return p[k] - p[me] + vec


def same_sightings(a: Sighted, b: Sighted, tol: float) -> bool:
    """The same FLSs seen at the same places (within `tol`): nothing new to pass on."""
    return len(a) == len(b) and all(fa == fb and close(va, vb, tol) for (fa, va), (fb, vb) in zip(a, b, strict=True))
