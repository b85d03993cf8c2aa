"""SwarMer over Zenoh (agent.node): what an agent process hosting SwarMer cores subscribes to, which of its FLSs hear
each SwarMer message, and its report of their swarm ids to the hub, whose thaw rule needs them.

SwarMer forms its own swarms, so a process cannot know in advance whose messages its FLSs will need: any FLS's id can
become a swarm id, a challenge can come from any FLS planned within reach, and an assignment names the targets of its
plan swarm only. So the process subscribes to every challenge and every swarm message (`swarmer/challenge/*`,
`swarmer/swarm/*/*`) and to every FLS's truth (`world/*`: its cameras may frame any FLS planned within reach), and
picks the receivers by content as the simulator's router does (agent.swarmer.routing): a challenge goes to the hosted
FLSs planned within its range of the challenger (nearest first), a swarm message to the hosted FLSs in that swarm now
(`SwarmMembers`), a thaw to all, the rest to its destination (`swarmer/fls/<fid>/*` of the hosted FLSs only).
Subscribing per swarm id as the ids change would race: a merge's first swarm messages can leave before a new
subscription reaches the router. So the traffic into a SwarMer process grows with the show, not with what it hosts.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from agent import keys
from agent.protocol import HUB_ID, Assignment, SwarmerMessage, SwarmerSids
from agent.swarmer.members import SwarmMembers

REPORT_PERIOD_S = 0.1  # an agent process reports its FLSs' swarm ids at most this often, and only when they changed


class SwarmerPlug:
    """The node's SwarMer part: subscriptions, receivers, and the swarm-id report (`report`)."""

    def __init__(self, assignments: Iterable[Assignment], reach_m: float) -> None:
        hosted = sorted(assignments, key=lambda a: a.fid)
        self.fids = np.array([a.fid for a in hosted], dtype=np.int64)
        self.targets = np.array([a.target for a in hosted], dtype=float).reshape(-1, 3)
        self.reach_m = reach_m
        self.members = SwarmMembers()  # written by the hosted cores (`SwarmerCore.sid`)
        self._hosted = set(self.fids.tolist())
        self._reported: dict[int, int] = {}
        self._next_report = 0.0
        self._seq = 0

    def subscriptions(self, show: str) -> list[str]:
        base = f"{keys.show_prefix(show)}/swarmer"
        return [keys.control(show, "*"), f"{base}/thaw", f"{base}/challenge/*", f"{base}/swarm/*/*",
                *(f"{base}/fls/{fid}/*" for fid in self.fids.tolist()), keys.world(show, "*")]

    def receivers(self, m: SwarmerMessage) -> list[int]:
        what = m.what
        if what == "init":
            d = np.sqrt(((self.targets - np.array(m.target)) ** 2).sum(axis=1))
            near = np.flatnonzero((d <= min(m.range_m, self.reach_m) * (1 + 1e-9)) & (self.fids != m.src))
            return [int(self.fids[i]) for i in near[np.lexsort((self.fids[near], d[near]))]]
        if what == "thaw":
            return self.fids.tolist() if m.src == HUB_ID else []
        if what in keys.SWARMER_SWARM_KINDS:
            return [f for f in sorted(self.members.of(m.dest_sid)) if f != m.src]
        return [m.dest] if m.dest in self._hosted and m.dest != m.src else []

    def report(self, now: float) -> SwarmerSids | None:
        """The hosted FLSs' swarm ids, if any changed since the last report and the last is `REPORT_PERIOD_S` old."""
        if now < self._next_report:
            return None
        sids = self.members.by_fid()
        if not sids or sids == self._reported:
            return None
        self._reported, self._next_report = sids, now + REPORT_PERIOD_S
        self._seq += 1
        fids = tuple(sorted(sids))
        return SwarmerSids(fids[0], self._seq, fids, tuple(sids[f] for f in fids))
