"""SwarMer's thaw rule (docs/SWARMER.md §2, "Thaw"): the hub polls the swarm ids every `thaw_poll_s` and thaws
everybody when all FLSs are one swarm or `thaw_period` seconds passed since the last thaw, if its latch is set; the
latch re-arms whenever the largest swarm is smaller than the show. Central, as in the reference (its server reads
every FLS's swarm id); here the hub reads them from the cores it hosts (the simulator)."""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable

from agent.protocol import HUB_ID, SwarmerMessage


class ThawRule:
    """When to thaw: `due(now, sids)` after every poll; `rounds` thaws so far."""

    def __init__(self, fls_count: int, period_s: float) -> None:
        self.fls_count, self.period_s = fls_count, period_s
        self.last_thaw = 0.0
        self.latch = False
        self.rounds = 0
        self.times: list[float] = []

    def due(self, now: float, sids: Iterable[int]) -> bool:
        counts = Counter(sids)
        largest = max(counts.values()) if counts else 0
        one_swarm = largest >= self.fls_count
        if not one_swarm:
            self.latch = True
        if not self.latch or not (one_swarm or now - self.last_thaw >= self.period_s):
            return False
        self.latch = False
        self.last_thaw = now
        self.rounds += 1
        self.times.append(now)
        return True

    def message(self) -> SwarmerMessage:
        """The hub's thaw broadcast of the current round."""
        return SwarmerMessage(HUB_ID, self.rounds, "thaw", -1, -1, -1, self.rounds, 0.0, (0.0, 0.0, 0.0),
                              (0.0, 0.0, 0.0))
