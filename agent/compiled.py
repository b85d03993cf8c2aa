"""The hot path's numeric loops, compiled with numba: the tree-path sums of every localization (agent.tree_poses)
and the sorting of a camera frame into its uses (`frame_rows`, `nearest_first`).

In numpy these were a dozen small array operations per camera frame, each costing more to call than to compute for a
50-member swarm (docs/BENCHMARKS.md, "Compiled tree-path sums"). Each loop here adds in the order numpy's own operations
did (`einsum` over member index, axis-0 sums row by row from the first row), so the answers are the same bits: the
pinned streams (tests/sim/test_golden_logs.py) did not change. No fastmath: no reassociation, no fused multiply-add.
Compiled once per machine and cached beside this file (`cache=True`).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def dot3(x0: float, x1: float, x2: float, y0: float, y1: float, y2: float) -> float:
    """A three-term dot product in the order of numpy's `einsum("ij,ij->i")` (lanes of two: (x0·y0 + x2·y2) +
    x1·y1, the same with or without AVX: tests/sim/test_golden_logs.py's other-machine runs)."""
    return ((x0 * y0 + x2 * y2) + x1 * y1) + 0.0


@njit(cache=True)
def nearest_first(mates: np.ndarray, found: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mates (m,) and their measured vectors (m, 3, no NaN), the shortest sight line first, ties in their order:
    `np.argsort(einsum("ij,ij->i", found, found), kind="stable")`, the same order, in one call."""
    m = found.shape[0]
    lengths = np.empty(m)
    for i in range(m):
        lengths[i] = dot3(found[i, 0], found[i, 1], found[i, 2], found[i, 0], found[i, 1], found[i, 2])
    order = np.argsort(lengths, kind="mergesort")
    return mates[order], found[order]


@njit(cache=True)
def frame_rows(targets: np.ndarray, vectors: np.ndarray, fids: np.ndarray, slots: np.ndarray, parent: int, find: int,
               astray: np.ndarray, more_mates: np.ndarray, more_found: np.ndarray) -> tuple[int, int, int, np.ndarray,
                                                                                             np.ndarray, np.ndarray]:
    """A camera frame of FLSs `targets` (vectors (m, 3), NaN rows unseen) sorted into its uses, in one call
    (`FlsCore._sort_frame`): returns whether my parent `parent` was among them (-1: no, 0: unseen, 1: seen, as its last
    occurrence says), the last row that saw it (-1: none), the first target that is neither `find` nor a swarm-mate
    (-1: none; the rest is then not sorted), the rows to pass on (`find` and astray swarm-mates, seen), and the seen
    swarm-mates I relate myself through: their slots and vectors, then `more_mates` and `more_found` (others'
    sightings of me), nearest first as `nearest_first` orders them. `fids` lists the swarm's members in ascending order
    and `slots` their slots."""
    m, extra = targets.shape[0], more_mates.shape[0]
    sighted = np.empty(m, dtype=np.int64)
    mates = np.empty(m + extra, dtype=np.int64)
    found = np.empty((m + extra, 3))
    parent_state, parent_row, missing, s, c = -1, -1, -1, 0, 0
    for i in range(m):
        target = targets[i]
        unseen = np.isnan(vectors[i, 0])
        if target == find:  # my primary's anchor, not a swarm-mate
            if not unseen:
                sighted[s] = i
                s += 1
            continue
        j = np.searchsorted(fids, target)
        if j == fids.shape[0] or fids[j] != target:
            missing = i
            break
        k = slots[j]
        if target == parent:
            parent_state = 0 if unseen else 1
            if not unseen:
                parent_row = i
        elif unseen:
            continue
        elif astray[k]:  # astray: tell it where it is, but do not lean on it
            sighted[s] = i
            s += 1
        else:
            mates[c] = k
            found[c, 0], found[c, 1], found[c, 2] = vectors[i, 0], vectors[i, 1], vectors[i, 2]
            c += 1
    for e in range(extra):
        mates[c] = more_mates[e]
        found[c, 0], found[c, 1], found[c, 2] = more_found[e, 0], more_found[e, 1], more_found[e, 2]
        c += 1
    if c > 1:
        ordered, nearest = nearest_first(mates[:c], found[:c])
        return parent_state, parent_row, missing, sighted[:s], ordered, nearest
    return parent_state, parent_row, missing, sighted[:s], mates[:c], found[:c]


@njit(cache=True)
def known_parts(parent: np.ndarray, order: np.ndarray, known: np.ndarray,
                rel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The parts of a swarm's tree that the known edges connect: part[j], the root of j's part (the first member up
    from j, j itself included, whose edge is unknown, or the tree's root); p[j] = −(the sum of the edges rel (n, 3)
    between j and that root). The edges are added in member order, as `einsum("ij,jk->ik")` over the (n × n) mask of
    those edges added them, so the bits are numpy's. `order` lists parents before children (`SwarmTree.order`): where
    j's index is above every index on its parent's path, j's sum is its parent's plus its own edge, the same additions
    in the same order; otherwise j walks up and sorts its path (insertion sort: paths are short)."""
    n = parent.shape[0]
    part = np.empty(n, dtype=np.int64)
    p = np.empty((n, 3))
    s = np.empty((n, 3))  # the sums
    top = np.empty(n, dtype=np.int64)  # the largest index among the edges summed (-1: none)
    path = np.empty(n, dtype=np.int64)
    for j in order:
        up = parent[j]
        if not known[j] or up < 0:
            part[j], top[j] = j, -1
            s[j, 0] = s[j, 1] = s[j, 2] = 0.0
        elif top[up] < j:
            part[j], top[j] = part[up], j
            for i in range(3):
                s[j, i] = s[up, i] + rel[j, i]  # (0.0 + the edge when the parent roots the part, as the walk adds)
        else:
            part[j], top[j] = part[up], top[up]
            count = 0
            m = j
            while known[m] and parent[m] >= 0:
                at = count
                while at > 0 and path[at - 1] > m:
                    path[at] = path[at - 1]
                    at -= 1
                path[at] = m
                count += 1
                m = parent[m]
            a0 = 0.0
            a1 = 0.0
            a2 = 0.0
            for t in range(count):
                a0 += rel[path[t], 0]
                a1 += rel[path[t], 1]
                a2 += rel[path[t], 2]
            s[j, 0], s[j, 1], s[j, 2] = a0, a1, a2
        for i in range(3):
            p[j, i] = -s[j, i]
    return part, p


@njit(cache=True)
def _part_sum(d: np.ndarray, part: np.ndarray, root: int) -> tuple[np.ndarray, int]:
    """Sum of the rows of d in part `root` (row by row from the first, as numpy's axis-0 sum) and their count."""
    total = np.zeros(3)
    count = 0
    for j in range(part.shape[0]):
        if part[j] == root:
            if count == 0:
                total[0], total[1], total[2] = d[j, 0], d[j, 1], d[j, 2]
            else:
                total[0] += d[j, 0]
                total[1] += d[j, 1]
                total[2] += d[j, 2]
            count += 1
    return total, count


@njit(cache=True)
def path_correction(part: np.ndarray, p: np.ndarray, targets: np.ndarray, me: int, tree_root: int,
                    mate_k: np.ndarray, mate_m: np.ndarray) -> tuple[np.ndarray, int, int, bool]:
    """The sum of corrections behind agent.tree_poses.tree_path_correction: (the sum over the members `me` relates
    itself to, my own part's size, how many they are, whether the tree's root is among them). Mates (mate_k[i],
    mate_m[i]) outside my part relate me to their whole parts."""
    n = part.shape[0]
    d = p - targets
    mine = part[me]
    total, count = _part_sum(d, part, mine)
    own_part = count
    total = total - count * d[me]
    used = np.zeros(n, dtype=np.bool_)
    used[mine] = True
    for i in range(mate_k.shape[0]):
        k = mate_k[i]
        root = part[k]
        if used[root]:
            continue
        used[root] = True
        theirs, c = _part_sum(d, part, root)
        total = total + theirs + c * (mate_m[i] - p[k] + targets[me])
        count += c
    return total, own_part, count, bool(used[part[tree_root]])


@njit(cache=True)
def tree_correction(parent: np.ndarray, order: np.ndarray, known: np.ndarray, rel: np.ndarray, targets: np.ndarray,
                    me: int, root: int, mate_k: np.ndarray, mate_m: np.ndarray) -> tuple[np.ndarray, int, int, bool]:
    """`known_parts`, then `path_correction`: every localization's tree-path sums in one call."""
    part, p = known_parts(parent, order, known, rel)
    return path_correction(part, p, targets, me, root, mate_k, mate_m)
