"""SwarMer in the simulator: its cores, its router on the bus and the hub's thaw, on the one kernel.

`SwarmerShow.run_virtual` advances the kernel's virtual clock in steps of the thaw poll and, between steps, lets the
thaw rule look at the swarm ids (the reference's server polls every 0.2 s). FLS k's challenge draws come from spawn key
(2, k) of the show's seed (`config.swarmer_rng`; dead reckoning uses (k,), the camera (0, k), the bus's loss (1, 0)).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from agent.protocol import HUB_ID, Assignment
from agent.runtime.bus import InProcessBus
from agent.runtime.kernel import Kernel
from agent.swarmer.config import SwarmerConfig, swarmer_rng
from agent.swarmer.core import SwarmerCore
from agent.swarmer.members import SwarmMembers
from agent.swarmer.routing import SwarmerRouter
from agent.swarmer.thaw import ThawRule


def swarmer_cores(assignments: Sequence[Assignment], config: SwarmerConfig, seed: int) -> list[SwarmerCore]:
    """One core per FLS, sharing one registry of swarm ids (`SwarmerShow` routes swarm messages by it)."""
    members = SwarmMembers()
    return [SwarmerCore(a, config, swarmer_rng(seed, a.fid), members) for a in assignments]


class SwarmerShow:
    """Plugs SwarMer into a simulator's kernel and bus, and drives the hub's thaw."""

    def __init__(self, kernel: Kernel, bus: InProcessBus, cores: list[SwarmerCore], targets: np.ndarray,
                 config: SwarmerConfig) -> None:
        self.kernel, self.cores, self.config = kernel, cores, config
        self.router = SwarmerRouter(bus, targets, config.reach_m, cores[0].members if cores else SwarmMembers())
        bus.router = self.router
        self.thaw = ThawRule(len(cores), config.thaw_period(len(cores)))
        self.polls = 0

    def run_virtual(self, end: float, progress: Callable[[float], None] | None = None) -> None:
        """Run until `end` virtual seconds, the hub polling the swarm ids at every multiple of `thaw_poll_s` (after
        everything due by then), whichever steps the caller advances the clock in."""
        poll = self.config.thaw_poll_s
        while (t := round((self.polls + 1) * poll, 9)) <= end:
            self.kernel.run_virtual(t, progress)
            self.polls += 1
            if self.thaw.due(t, (core.sid for core in self.cores)):
                self.router.send(HUB_ID, self.thaw.message(), t)
        self.kernel.run_virtual(end, progress)
