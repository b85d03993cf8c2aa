"""FLS id sets as people write them on command lines: `0-199,300,310-320`."""

from __future__ import annotations

from collections.abc import Iterable

from swarical.errors import UserError


def parse_ids(text: str) -> tuple[int, ...]:
    """`0-199,300,310-320` -> the sorted ids, each once; a clear error for anything else."""
    ids: set[int] = set()
    for part in text.split(","):
        part = part.strip()
        first, dash, last = part.partition("-")
        if not first.isdigit() or (dash and not last.isdigit()):
            raise UserError(f"--ids {text!r}: {part!r} is not an id or a range A-B of non-negative integers")
        lo, hi = int(first), int(last) if dash else int(first)
        if hi < lo:
            raise UserError(f"--ids {text!r}: range {part!r} runs backwards")
        ids.update(range(lo, hi + 1))
    return tuple(sorted(ids))


def format_ids(ids: Iterable[int]) -> str:
    """[0, 1, 2, 5] -> "0-2,5" (the inverse of `parse_ids`)."""
    runs: list[list[int]] = []
    for i in sorted(set(ids)):
        if runs and i == runs[-1][1] + 1:
            runs[-1][1] = i
        else:
            runs.append([i, i])
    return ",".join(f"{a}-{b}" if b != a else f"{a}" for a, b in runs)
