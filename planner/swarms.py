"""Paper step 2a: split the FLS cloud into nG = ⌈F/G⌉ swarms with k-means (scikit-learn, seeded)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from sklearn.cluster import KMeans


@dataclass(frozen=True)
class Partition:
    """labels (F,) int swarm of each point (k-means label order); centres (k, 3) the k-means centroids, metres."""

    labels: np.ndarray
    centres: np.ndarray


def swarm_count(fls: int, group: int) -> int:
    """nG = ⌈F/G⌉."""
    return math.ceil(fls / group)


def kmeans_swarms(points: np.ndarray, group: int, seed: int) -> Partition:
    """k-means (k-means++ init, one run, seed `seed`) into ⌈F/G⌉ swarms; the reference used seed 10 (SPEC 2.3)."""
    k = swarm_count(len(points), group)
    if k == 1:
        return Partition(np.zeros(len(points), dtype=np.int64), points.mean(axis=0, keepdims=True))
    model = KMeans(n_clusters=k, random_state=seed, n_init=1).fit(points)
    return Partition(model.labels_.astype(np.int64), model.cluster_centers_)
