"""Intra-swarm corrections: the paper's tree-path sums and the reference's visible-neighbour averaging.

Both return the vector an FLS moves by: the mean, over the FLSs it can relate itself to (itself included, with a zero
correction), of v_ij = ρ̂_ij − ρ_ij, the estimated minus the ground-truth vector from FLS i to FLS j.

Tree-path sums (paper section 4). Every member u broadcasts ρ̂_u, its measured vector to its FLS-tree parent. With
p_j the estimated position of j relative to the root of the part of the tree that known edges connect it to
(p_j = p_parent(j) − ρ̂_j), the sum of edge vectors along the tree path from i to j is p_j − p_i, so every
correction of a connected part is one row of p − G (G: ground-truth targets) and the mean is a few array operations
instead of one path walk per pair. An FLS that measured a swarm-mate k outside its own part (because it cannot see its
parent) relates itself to k's whole part the same way: ρ̂_ij = m_ik + p_j − p_k.
"""

from __future__ import annotations

import numpy as np

from agent.compiled import known_parts, tree_correction

# Swarm-mates an FLS measured: their local indices (c,) and the measured vectors to them (c, 3), nearest first
Mates = tuple[np.ndarray, np.ndarray]
NO_MATES: Mates = (np.empty(0, dtype=np.int64), np.empty((0, 3)))


class SwarmTree:
    """A swarm's FLS-tree in local indices 0..n-1 (the order of the assignment's `members`). Read-only once built, so
    every member hosted in one process may share it (`SwarmTrees`)."""

    def __init__(self, members: tuple[int, ...], parents: tuple[int, ...], targets: np.ndarray) -> None:
        self.members = members
        self.member_fids = np.array(members, dtype=np.int64)
        self.index = {fid: k for k, fid in enumerate(members)}
        self.fid_slots = np.argsort(self.member_fids, kind="stable")  # the slots by ascending fid, and those fids:
        self.sorted_fids = self.member_fids[self.fid_slots]  # the index as arrays, for compiled loops (frame_rows)
        n = len(members)
        self.size = n
        self.targets = np.asarray(targets, dtype=float).reshape(n, 3)
        self.parent = np.array([self.index.get(p, -1) for p in parents], dtype=np.int64)
        self.root = int(np.flatnonzero(self.parent < 0)[0])  # the swarm's primary
        self.children = [np.flatnonzero(self.parent == k) for k in range(n)]
        self.depth = np.zeros(n, dtype=np.int64)
        # ancestor[j, m]: m is j or an ancestor of j.
        self.ancestor = np.eye(n, dtype=bool)
        for j in range(n):
            m, steps = int(self.parent[j]), 0
            while m >= 0:
                if steps > n:
                    raise ValueError("FLS-tree parents contain a cycle")
                self.ancestor[j, m] = True
                m, steps = int(self.parent[m]), steps + 1
            self.depth[j] = steps
        self.order = np.argsort(self.depth, kind="stable")  # parents before children
        for read_only in (self.ancestor, self.targets, self.member_fids, self.order, self.fid_slots,
                          self.sorted_fids):
            read_only.setflags(write=False)

    def subtree(self, k: int) -> np.ndarray:
        """Local indices of k and its descendants."""
        return np.flatnonzero(self.ancestor[:, k])


class TreeLayouts:
    """A swarm tree and its layouts: which part each member is in for a pattern of known edges, and where in it (a pure
    function of the tree and the edges, compiled; until session 14 memoised per pattern). The cores of one swarm share
    one `TreeLayouts` (the runtime owns it and passes it in, `SwarmTrees`). It also carries the block of rows in which
    the hosted members' views keep their arrays (`view_rows`, agent.core.swarm_view.SwarmRows: one row per core, never
    shared)."""

    def __init__(self, tree: SwarmTree) -> None:
        self.tree = tree
        self.view_rows = None  # agent.core.swarm_view.SwarmRows, made by the swarm's first view

    def parts(self, rel: np.ndarray, known: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Connected parts of the tree given the known edges, and positions within each part.

        rel:   (n, 3) the measured vector from each member to its parent (rows with known False are ignored)
        known: (n,) bool, whether member j's edge to its parent is known
        Returns (part, p): part[j] = local index of the root of j's part; p[j] = estimated position of j relative
        to that root (metres).
        """
        # compiled, adding member by member (not @: BLAS's kernels, chosen by CPU, round differently, and a run must
        # be one run per seed)
        return known_parts(self.tree.parent, self.tree.order, known, rel)


class SwarmTrees:
    """The runtime's registry of swarm trees: one read-only `SwarmTree` and one shared `TreeLayouts` memo per swarm,
    built when its first member's core is made (a process hosting 50 members of a swarm builds it once)."""

    def __init__(self) -> None:
        self._trees: dict[tuple, TreeLayouts] = {}

    def get(self, members: tuple[int, ...], parents: tuple[int, ...],
            targets: tuple[tuple[float, float, float], ...]) -> TreeLayouts:
        key = (members, parents, targets)
        layouts = self._trees.get(key)
        if layouts is None:
            layouts = self._trees[key] = TreeLayouts(SwarmTree(members, parents, np.array(targets, dtype=float)))
        return layouts


class CorrectionMemo:
    """One core's last `tree_path_correction` inputs and answer: a settled FLS localizes every tick with the same
    inputs as last time, so the answer is reused (exact: a pure function of the inputs). Per core, never shared."""

    def __init__(self) -> None:
        self.key: tuple | None = None
        self.answer: tuple[np.ndarray | None, int, int, bool] | None = None


def tree_path_correction(layouts: TreeLayouts, me: int, rel: np.ndarray, known: np.ndarray, mates: Mates,
                         memo: CorrectionMemo | None = None) -> tuple[np.ndarray | None, int, int, bool]:
    """The paper's mean correction of member `me`, from the known edges and `me`'s own measurements of swarm-mates.

    `rel`/`known` must already hold `me`'s fresh edge to its parent (or not, if it cannot see it). `mates` are extra
    measurements (k, m_me→k) of swarm-mates outside `me`'s part, nearest first. Returns (v, size of `me`'s own part,
    number of members `me` relates itself to, itself included, whether the tree's root is among them); v is None when
    `me` relates itself to nobody else.

    With a `memo` (the caller's own), the answer for the same inputs as last time is reused.
    """
    mate_k, mate_m = mates
    if memo is None:
        result = _tree_path_correction(layouts, me, rel, known, mate_k, mate_m)
    else:
        key = (rel.tobytes(), known.tobytes(), mate_k.tobytes(), mate_m.tobytes())
        if memo.key == key and memo.answer is not None:
            result = memo.answer
        else:
            result = memo.answer = _tree_path_correction(layouts, me, rel, known, mate_k, mate_m)
            memo.key = key
    v, own_part, count, with_root = result
    return (None if v is None else v.copy()), own_part, count, with_root


def _tree_path_correction(layouts: TreeLayouts, me: int, rel: np.ndarray, known: np.ndarray, mate_k: np.ndarray,
                          mate_m: np.ndarray) -> tuple[np.ndarray | None, int, int, bool]:
    tree = layouts.tree
    total, own_part, count, with_root = tree_correction(tree.parent, tree.order, known, rel, tree.targets, me,
                                                        tree.root, mate_k, mate_m)  # (layouts.parts, then the sums)
    if count <= 1:
        return None, own_part, count, with_root
    return total / count, own_part, count, with_root


def neighbour_correction(tree: SwarmTree, me: int, mates: np.ndarray, measured: np.ndarray) -> np.ndarray | None:
    """The reference's rule (SPEC.md 3.7): mean of (g_me − g_j) + m_me→j over visible mates j, plus a zero for me.

    mates: (k,) local indices; measured: (k, 3) vectors, NaN rows for mates not visible. None if none is visible.
    """
    seen = ~np.isnan(measured[:, 0])
    n = int(seen.sum())
    if n == 0:
        return None
    g = tree.targets
    corrections = measured[seen] + g[me] - g[mates[seen]]
    return corrections.sum(axis=0) / (n + 1)
