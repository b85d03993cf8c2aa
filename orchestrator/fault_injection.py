"""Deterministic failure injection for the simulator: `hub simulate --fail FRACTION@T` and `--fail-ids LIST@T`.

`--fail 0.05@20`: 5 % of the plan's FLSs (rounded, at least one), drawn without replacement from the seeded stream
`FAIL_STREAM` of the show's seed, fail 20 virtual seconds in; `--fail-ids 3,10-12@20` names them. The chosen ids go
into the run's manifest (`sim_config.failures`), so a run says whom it failed. A failed FLS stops acting and goes dark
(agent.runtime.kernel `fail`); the simulator logs a `Fault` record for it (reason "injected") on `fault/<fid>`.
`--back-ids 3@30` brings failed FLSs back, as a restarted agent process would (a `Fault` with reason "rejoined").
"""

from __future__ import annotations

import math

import numpy as np

from agent.id_ranges import parse_ids
from swarical.errors import UserError

# Spawn keys: FLS k's dead reckoning (k,), its camera (0, k), the bus's loss (1, 0), an agent's loss (2, first id).
FAIL_STREAM = (3, 0)

Failure = tuple[float, tuple[int, ...]]  # (virtual time, FLS ids)


def _split(flag: str, text: str) -> tuple[str, float]:
    what, at, when = text.rpartition("@")
    try:
        t = float(when)
    except ValueError:
        t = math.nan
    if not at or not what or not (math.isfinite(t) and t >= 0):
        raise UserError(f"{flag} {text!r}: expected WHAT@T with T a time in seconds >= 0")
    return what, t


def fraction_failure(text: str, fls_count: int, seed: int) -> Failure:
    """`FRACTION@T` -> (T, the seeded choice of round(FRACTION * fls_count) ids, at least one)."""
    what, t = _split("--fail", text)
    try:
        fraction = float(what)
    except ValueError:
        fraction = math.nan
    if not 0 < fraction <= 1:
        raise UserError(f"--fail {text!r}: {what!r} is not a fraction in (0, 1]")
    count = max(1, round(fraction * fls_count))
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=FAIL_STREAM))
    return t, tuple(sorted(int(f) for f in rng.choice(fls_count, size=count, replace=False)))


def ids_failure(text: str, fls_count: int, flag: str = "--fail-ids") -> Failure:
    """`LIST@T` (ids and ranges, e.g. 3,10-12@20) -> (T, the ids); `flag` names the option in errors (`--back-ids`
    says the same of FLSs that come back)."""
    what, t = _split(flag, text)
    try:
        fids = tuple(sorted(set(parse_ids(what))))
    except (UserError, ValueError):
        raise UserError(f"{flag} {text!r}: {what!r} is not a list of ids and ranges") from None
    bad = [f for f in fids if not 0 <= f < fls_count]
    if bad:
        raise UserError(f"{flag} {text!r}: FLS {bad[0]} is not in the plan (ids 0-{fls_count - 1})")
    return t, fids
