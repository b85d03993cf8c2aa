"""Rule "heard loss" (options `lossy_above`, `lossy_retries`, `lossy_gain`): an FLS that hears its swarm-mates' poses
go missing turns on rule "retries" and the damped correction by itself.

Under heavy loss the paper's core diverges (a member that missed a swarm-mate's pose announcing a move flies the stale
edge, and its own pose makes the others do the same), while rule "retries" with half corrections holds the swarm
(docs/REPRODUCTION.md section 6). Both cost a lossless show: the copies double the messages, half steps end further
from the target. So each core counts what it misses: every pose carries its sender's pose count (`Pose.nth`), and a
gap between two counts from one swarm-mate is poses lost on the way to me, as is every copy before the first one
that reaches me (`Pose.resent`). Above `lossy_above` of the poses missed
(over about the last `WINDOW` expected), the core sends `lossy_retries` copies of its poses and FOLLOWs and flies
`lossy_gain` of its intra-swarm corrections; below half of that it returns to its configured ones. A receiver's loss
stands for its own sends' (the links between swarm-mates are the same links both ways). A lossless show misses
nothing, so it runs exactly as before this rule. The counts also tell when a swarm-mate started again (a restarted
process makes a new core, whose counts and message numbers begin at 1): its count goes back, and its new poses must
not be taken for stale copies of its old ones.
"""

from __future__ import annotations

import numpy as np
from numba import njit

WINDOW = 100  # poses expected: past this the counts are halved, so that old loss fades
MIN_EXPECTED = 20  # judge only after this many expected poses
MAX_GAP = 50  # one pose counts at most this many missed before it (a wild count in a malformed pose cannot say more)


class LossRows:
    """Per row of a swarm's `SwarmRows`: the newest pose count heard from each swarm-mate (0: none yet), and the
    poses that row heard and missed (decayed); `count_heard` writes them."""

    def __init__(self, capacity: int, n: int) -> None:
        self.last = np.zeros((capacity, n), dtype=np.int64)
        self.heard = np.zeros(capacity)
        self.missed = np.zeros(capacity)

    def forget(self, row: int, k: int) -> None:
        """Slot k holds another FLS now (a takeover): its counts start again."""
        self.last[row, k] = 0


@njit(cache=True)
def count_heard(last: np.ndarray, heard: np.ndarray, missed: np.ndarray, r: int, k: int, nth: int,
                resent: int) -> bool:
    """Row r's counts (`LossRows` arrays) when member k's pose number `nth` reached it, whether it takes it or not (a
    pose of an older epoch is dropped, not lost), as its copy number `resent`: the copies before it (and the original)
    were lost on the way, so the counts measure the link, not what is left of its loss once copies cover it (else a
    core that sends copies would soon hear no loss and stop). A copy of a pose already heard counts nothing. Returns
    whether k started again for row r: its count fell below half the last one (a new core, in a restarted process),
    so its counts, and what else row r knew of its poses, start again. Compiled: it runs for every receiver of every
    pose (agent.core.pose_delivery)."""
    if nth <= 0:
        return False
    before = last[r, k]
    # In one life a sender's counts only grow (its links keep their order); a new life starts again at 1, so a count
    # under half of the last one is a restart, not a pose overtaken by a later one (before > 2 nth, without overflow)
    again = before - nth > nth
    if again:
        before = 0
    if before < nth:
        heard[r] += 1.0
        missed[r] += (min(nth - before - 1, MAX_GAP) if before > 0 else 0) + min(resent, MAX_GAP)
        last[r, k] = nth
    return again


class HeardLoss:
    """One core's judgement: lossy or not, from its row's counts, with hysteresis."""

    def __init__(self, above: float) -> None:
        self.above = above
        self.lossy = False

    def judge(self, rows: LossRows, row: int) -> bool:
        """Whether the poses this core misses say the links are lossy now."""
        if self.above <= 0:
            return False
        heard, missed = rows.heard[row], rows.missed[row]
        expected = heard + missed
        if expected >= MIN_EXPECTED:
            fraction = missed / expected
            if fraction > self.above:
                self.lossy = True
            elif fraction < 0.5 * self.above:
                self.lossy = False
        if expected > WINDOW:
            rows.heard[row], rows.missed[row] = 0.5 * heard, 0.5 * missed
        return self.lossy
