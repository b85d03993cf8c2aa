"""The safety envelope: no received message may make an FLS fly farther than a correction can be, or out of the show.

Authentication and the router's access list (docs/SECURITY.md) decide who may speak; this decides what a message may
ask, whoever sent it (a stolen host key, a hub-level credential, a bug). It is pure: built once from what an FLS has
of the plan, it judges one received message and answers why it must be dropped, or None.

- Measured vectors: a `Follow`'s vector, a `Pose`'s measured `rel` and its `sighted_vectors` must be at most
  `max_vector_m`.
  A camera measures nothing beyond its range, and a follow is a measured vector less a planned one (to the anchor),
  so the range plus the longest planned link (to a parent or an anchor), or twice the range, bounds every honest
  one; the rule "search" zigzags a swarm up and down by at most twice its reach (a share of the deployment length)
  plus a step, so the bound is the largest of these.
- Sums along the FLS-tree: a `Pose`'s `motion` (the sender's own correction) and a derived `rel` (planned offsets to
  swarm-mates plus a measured vector) are not bounded by the range (a networked chess show had honest moves of 0.95 m
  while swarm-mates were still settling, and derived edges of 0.86 m); they must be at most the diagonal of the show's
  box (`max_tree_m`). So must its `own_moves` (rule "recentre": the sum of the sender's own moves, which stay in the
  box), from which a primary would move its swarm.
- Destination: a `Follow` moves every receiving member of the swarm by its vector; where each would end
  (`position + vector`) must lie in the show's box (all planned targets, anchors and dispatchers the FLS knows of)
  grown by `max_vector_m`, so a stream of small follows cannot walk a swarm away. The runtime also asks
  `judge_destination` before it flies any move, whatever caused it.
- A `Notify` carries no vector: it makes its receiver measure its anchor or parent with its own camera, so what it can
  cause is bounded by the camera; it always passes.

The simulator's builtin:chess shows stay far inside (largest vectors over 60 s, ISR/HC/RSF and the sensor model:
sightings 0.30 m, `rel` 0.16 m, `motion` 0.08 m, follows 0.04 m, against a bound of 0.58 m).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from agent.config import CAMERA_RANGE_M, CoreConfig
from agent.protocol import Assignment, Follow, Message, Pose, Vec3
from swarical.portable import length

TOO_LONG = "envelope: vector too long"
TREE_TOO_LONG = "envelope: tree vector too long"
OUTSIDE = "envelope: leaves the show's box"
MOVE_REFUSED = "envelope: move out of the show's box not flown"


@dataclass(frozen=True)
class Envelope:
    """`max_vector_m`: the longest vector a message may carry; `low`/`high`: the show's box, already grown by the
    margin (metres, show frame)."""

    max_vector_m: float
    low: Vec3
    high: Vec3

    @property
    def max_tree_m(self) -> float:
        """The longest move a swarm-mate may announce, or edge it may derive: the diagonal of the (grown) box."""
        return length(np.subtract(self.high, self.low))

    def judge_vector(self, vector: Vec3 | None, bound: float | None = None, reason: str = TOO_LONG) -> str | None:
        """`reason` if `vector` (None: no vector) is longer than `bound` (default `max_vector_m`), else None."""
        if vector is None:
            return None
        limit = self.max_vector_m if bound is None else bound
        x, y, z = vector
        return reason if x * x + y * y + z * z > limit * limit else None

    def judge_destination(self, position: np.ndarray, vector: Vec3) -> str | None:
        """Why flying `vector` from `position` must not happen (it ends outside the box), or None."""
        end = np.asarray(position, dtype=float) + np.asarray(vector, dtype=float)
        inside = bool(np.all(end >= np.asarray(self.low)) and np.all(end <= np.asarray(self.high)))
        return None if inside else OUTSIDE

    def judge(self, message: Message, positions: Iterable[np.ndarray] = ()) -> str | None:
        """Why a received `message` must be dropped, or None. `positions`: where the FLSs it would move are (for a
        `Follow`: the receiving members of its swarm)."""
        if isinstance(message, Follow):
            reason = self.judge_vector(message.vector)
            if reason is None:
                for position in positions:
                    reason = self.judge_destination(position, message.vector)
                    if reason is not None:
                        break
            return reason
        if isinstance(message, Pose):
            measured = message.sighted_vectors if message.derived else (message.rel, *message.sighted_vectors)
            for vector in measured:
                reason = self.judge_vector(vector)
                if reason is not None:
                    return reason
            for vector in (message.motion, message.rel if message.derived else None, message.own_moves):
                reason = self.judge_vector(vector, self.max_tree_m, TREE_TOO_LONG)
                if reason is not None:
                    return reason
        return None


def envelope_for(assignments: Iterable[Assignment], range_m: float = CAMERA_RANGE_M,
                 config: CoreConfig | None = None) -> Envelope:
    """The envelope of the FLSs of `assignments`: what they know of the plan (their swarms' targets, their anchors'
    targets, their dispatchers), the sensor's `range_m` and the rule "search" of `config` (default: the core's
    defaults)."""
    c = config or CoreConfig()
    points: list[Vec3] = []
    longest_deploy = 0.0
    longest_link = 0.0  # the longest planned vector a measurement is compared with (to a parent, to an anchor)
    for a in assignments:
        points += [*a.member_targets, *a.landmark_targets, a.dispatcher,
                   *(() if a.anchor_target is None else (a.anchor_target,))]
        longest_deploy = max(longest_deploy, length(np.subtract(a.target, a.dispatcher)))
        targets = dict(zip(a.members, a.member_targets, strict=True))
        pairs = [(targets[m], targets[p]) for m, p in zip(a.members, a.member_parents, strict=True) if p >= 0]
        if a.anchor_target is not None:
            pairs.append((a.target, a.anchor_target))
        for start, end in pairs:
            longest_link = max(longest_link, length(np.subtract(start, end)))
    search_m = 2.0 * c.search_reach * longest_deploy + c.search_step_m if c.search_step_m > 0 else 0.0
    bound = max(2.0 * range_m, range_m + longest_link, search_m)
    if not points:  # hosts no FLS: nothing here can be moved, only vectors are judged
        return Envelope(bound, (-np.inf,) * 3, (np.inf,) * 3)
    cloud = np.array(points, dtype=float)
    low, high = cloud.min(axis=0) - bound, cloud.max(axis=0) + bound
    return Envelope(bound, (float(low[0]), float(low[1]), float(low[2])), (float(high[0]), float(high[1]),
                                                                            float(high[2])))
