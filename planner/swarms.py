"""Paper step 2a: split the FLS cloud into nG = ⌈F/G⌉ swarms with k-means (scikit-learn, seeded).

Up to `KMEANS_PP_LIMIT` = F·k (about 31,600 FLSs at G = 50) this is the reference's exact algorithm: KMeans with
k-means++ seeding and Lloyd's iterations, so every plan of that size is unchanged. Above it k-means++ seeding alone
took over a minute (100k FLSs, 2000 swarms, two cores) and Lloyd's iterations from random seeds 18 s, so large clouds
use scikit-learn's MiniBatchKMeans (random seeds, batches of `MINIBATCH_SIZE`): a few seconds, at a higher inertia
(docs/PLANNER.md "Large inputs" and docs/BENCHMARKS.md give the figures).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from planner.cameras import seen_by_some_camera

KMEANS_PP_LIMIT = 20_000_000
MINIBATCH_SIZE = 4096  # larger batches cost more per step than they save in steps (measured: 1024, 4096, 16384)
MAX_REPAIR_ROUNDS = 50


@dataclass(frozen=True)
class Partition:
    """labels (F,) int swarm of each point (k-means label order); centres (k, 3) the k-means centroids, metres."""

    labels: np.ndarray
    centres: np.ndarray


def swarm_count(fls: int, group: int) -> int:
    """nG = ⌈F/G⌉."""
    return math.ceil(fls / group)


def kmeans_swarms(points: np.ndarray, group: int, seed: int) -> Partition:
    """k-means (one run, seed `seed`) into ⌈F/G⌉ swarms; the reference used k-means++ with seed 10 (SPEC 2.3).
    Mini-batch k-means above `KMEANS_PP_LIMIT` (module docstring)."""
    k = swarm_count(len(points), group)
    if k == 1:
        return Partition(np.zeros(len(points), dtype=np.int64), points.mean(axis=0, keepdims=True))
    from sklearn.cluster import KMeans, MiniBatchKMeans  # 0.4 s of imports: only where k-means runs

    if len(points) * k <= KMEANS_PP_LIMIT:
        model = KMeans(n_clusters=k, random_state=seed, n_init=1, init="k-means++").fit(points)
    else:
        from threadpoolctl import threadpool_limits

        # one thread (OpenMP and BLAS): the partition then does not depend on the core count, and on a shared 2-core
        # machine threads waiting on each other at every mini-batch tripled the wall time (docs/BENCHMARKS.md)
        with threadpool_limits(limits=1):
            model = MiniBatchKMeans(n_clusters=k, random_state=seed, n_init=1, init="random",
                                    batch_size=MINIBATCH_SIZE, compute_labels=False).fit(points)
        # each FLS joins its nearest centre: a KD-tree query instead of scikit-learn's all-pairs pass
        return Partition(cKDTree(model.cluster_centers_).query(points)[1].astype(np.int64), model.cluster_centers_)
    return Partition(model.labels_.astype(np.int64), model.cluster_centers_)


def connect_swarms(points: np.ndarray, partition: Partition, tmax_m: float, sight_lens: str | None = None) -> Partition:
    """Move FLSs so every swarm is connected by links ≤ Tmax wherever the whole cloud is (our rule, not the paper's).

    A k-means cell boundary can cut an FLS off from every swarm-mate within Tmax although its neighbours across the
    boundary are close; its FLS-tree link then needs dark FLSs. Each swarm keeps its largest Tmax-connected piece;
    every other piece joins the swarm whose main piece it has the shortest link ≤ Tmax to, repeated until nothing
    moves (each round strictly shrinks the stray pieces, so it ends).
    Centres become the members' means. With `sight_lens` only links ≤ Tmax that some camera type sees count
    (ours, `--trees sighted`: a piece joined to its swarm only through unseen links would need an unseen FLS-tree link;
    the pipeline runs the plain repair again afterwards, since moving such a piece can cut a swarm's range links).
    """
    labels = partition.labels.copy()
    pairs = cKDTree(points).query_pairs(tmax_m, output_type="ndarray")
    if sight_lens is not None:
        pairs = pairs[seen_by_some_camera(points[pairs[:, 1]] - points[pairs[:, 0]], sight_lens)]
    length = np.linalg.norm(points[pairs[:, 0]] - points[pairs[:, 1]], axis=1)
    n = len(points)
    for _ in range(MAX_REPAIR_ROUNDS):
        same = labels[pairs[:, 0]] == labels[pairs[:, 1]]
        inside = pairs[same]
        _count, piece = connected_components(coo_matrix((np.ones(len(inside)), (inside[:, 0], inside[:, 1])),
                                                        shape=(n, n)), directed=False)
        piece_size = np.bincount(piece)
        # the main piece of a swarm is its largest (ties: lowest piece id)
        order = np.lexsort((piece, -piece_size[piece], labels))
        first = np.ones(n, dtype=bool)
        first[1:] = labels[order[1:]] != labels[order[:-1]]
        main = np.zeros(len(piece_size), dtype=bool)
        main[piece[order[first]]] = True
        stray = ~main[piece]
        # links from a stray piece to the main piece of another swarm (joining it makes the piece part of that main)
        a, b = pairs[:, 0], pairs[:, 1]
        forward, backward = stray[a] & ~stray[b] & ~same, stray[b] & ~stray[a] & ~same
        if not (forward.any() or backward.any()):
            break
        src = np.concatenate([a[forward], b[backward]])
        dst = np.concatenate([b[forward], a[backward]])
        w = np.concatenate([length[forward], length[backward]])
        pick = np.lexsort((w, piece[src]))
        keep = np.ones(len(pick), dtype=bool)
        keep[1:] = piece[src[pick[1:]]] != piece[src[pick[:-1]]]
        moving_piece, new_label = piece[src[pick[keep]]], labels[dst[pick[keep]]]
        relabel = np.full(len(piece_size), -1)
        relabel[moving_piece] = new_label
        moves = relabel[piece] >= 0
        labels[moves] = relabel[piece][moves]
    used, labels = np.unique(labels, return_inverse=True)
    centres = np.array([points[ids].mean(axis=0) for ids in members_of(labels, len(used))])
    return Partition(labels.astype(np.int64), centres)


def members_of(labels: np.ndarray, count: int) -> list[np.ndarray]:
    """The point indices of each swarm 0…count−1, ascending: what `np.flatnonzero(labels == k)` gives, in O(F) for all
    swarms instead of O(F) each (2000 swarms at 100k FLSs)."""
    order = np.argsort(labels, kind="stable")
    return np.split(order, np.cumsum(np.bincount(labels, minlength=count))[:-1])
