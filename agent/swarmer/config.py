"""SwarMer's constants (docs/SWARMER.md §2), in SI units.

The reference counts its radio range in display cells (10, +5 per unanswered challenge, up to 200); here it is metres,
and a partner must also be planned within `reach_m` (the camera's sensing range, `WorldConfig.visibility_m`), since
the localizing FLS measures its anchor with the same camera as the Swarical techniques.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from agent.config import WorldConfig

SWARMER = "swarmer"  # the technique name (agent.config.TECHNIQUES)
SWARMER_STREAM = 2  # FLS k's challenge draws: spawn key (2, k) of the show's seed


@dataclass(frozen=True)
class SwarmerConfig:
    """tick_s: an available or waiting FLS re-challenges this often (reference STATE_TIMEOUT);
    initial_range_m, range_step_m, max_range_m: a challenge reaches FLSs planned this far, growing after each
    unanswered challenge; reach_m: never farther than this (the camera's range); lease_s, renew_s: an anchor waits
    this long for its localizing partner, who renews every renew_s (reference 0.35 s, 0.125 s); accept_gap_s: at most
    one accepted challenge per gap (reference 0.02 s); prob_decay: the challenge probability is divided by this after
    every merge (reference 1.25); min_move_m: corrections shorter than this are not flown (reference 0);
    thaw_poll_s, thaw_period_s: the hub checks every poll whether to thaw, and thaws at the latest every period
    (None: log2 N seconds, as the reference)."""

    tick_s: float = 0.5
    initial_range_m: float = 0.10
    range_step_m: float = 0.05
    max_range_m: float = 10.0
    reach_m: float = 0.29
    lease_s: float = 0.35
    renew_s: float = 0.125
    accept_gap_s: float = 0.02
    prob_decay: float = 1.25
    min_move_m: float = 0.0
    thaw_poll_s: float = 0.2
    thaw_period_s: float | None = None

    def __post_init__(self) -> None:
        if not (self.tick_s > 0 and self.lease_s > self.renew_s > 0 and self.thaw_poll_s > 0):
            raise ValueError("tick_s, renew_s and thaw_poll_s must be > 0, and lease_s > renew_s")
        if not (0 < self.initial_range_m <= self.max_range_m and self.reach_m > 0 and self.prob_decay >= 1):
            raise ValueError("ranges must be positive (initial ≤ max) and prob_decay ≥ 1")

    def thaw_period(self, fls_count: int) -> float:
        """Seconds between thaws at the latest: the reference's log2 N."""
        return self.thaw_period_s if self.thaw_period_s is not None else math.log2(max(fls_count, 2))


def config_for(world: WorldConfig) -> SwarmerConfig:
    """SwarMer's constants in this world: a partner must be planned within the camera's range."""
    reach = world.visibility_m if world.visibility_m is not None else SwarmerConfig().max_range_m
    return SwarmerConfig(reach_m=reach)


def swarmer_rng(seed: int, fid: int) -> np.random.Generator:
    """FLS `fid`'s challenge draws for the show's `seed` (in the simulator and on every agent alike)."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(SWARMER_STREAM, fid)))
