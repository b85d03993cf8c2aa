"""SwarMer's messages on the simulator's in-process bus (agent.runtime.bus): who hears what.

A challenge reaches the FLSs planned within its range of its sender (within the camera's reach; the cores check it
again, so this only spares the bus deliveries nobody would act on); a message to a swarm reaches the FLSs whose swarm
id it is now (`SwarmMembers`, as a Zenoh subscription to `swarmer/swarm/<sid>/**` would); a thaw reaches everybody;
the rest goes to its destination. Latency, seeded loss and the MCAP log are the bus's.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from agent import keys
from agent.events import MessageReceived
from agent.protocol import HUB_ID, SwarmerMessage, encode
from agent.runtime.bus import NS, InProcessBus
from agent.runtime.kernel import DELIVER
from agent.swarmer.members import SwarmMembers


class SwarmerRouter:
    """Plugged into `InProcessBus.router`; `targets` (n, 3) planned positions, metres."""

    kinds = (SwarmerMessage,)

    def __init__(self, bus: InProcessBus, targets: np.ndarray, reach_m: float, members: SwarmMembers) -> None:
        self.bus = bus
        n = len(targets)
        near = cKDTree(targets).query_ball_point(targets, r=reach_m * (1 + 1e-9)) if n else []
        self.near: list[tuple[int, ...]] = []  # FLSs planned within reach of each FLS, nearest first
        self.near_m: list[np.ndarray] = []  # and their planned distances
        for i, group in enumerate(near):
            others = np.array([f for f in group if f != i], dtype=np.int64)
            d = np.linalg.norm(targets[others] - targets[i], axis=1) if others.size else np.zeros(0)
            order = np.lexsort((others, d))
            self.near.append(tuple(int(f) for f in others[order]))
            self.near_m.append(d[order])
        self.everybody = tuple(range(n))
        self.members = members
        self.by_kind: dict[str, int] = {}

    def send(self, fid: int, message: SwarmerMessage, now: float) -> None:
        bus = self.bus
        arrival = now + bus.latency_s
        bus.messages += 1
        self.by_kind[message.what] = self.by_kind.get(message.what, 0) + 1
        if bus.log is not None:
            bus.log.write(keys.key_for(bus.show, message), encode(message), round(arrival * NS), round(now * NS))
        receivers = self._receivers(fid, message)
        if bus.loss > 0.0 and receivers:
            kept = bus.loss_rng.random(len(receivers)) >= bus.loss
            receivers = tuple(r for r, k in zip(receivers, kept, strict=True) if k)
        if receivers:
            bus.kernel.schedule(arrival, DELIVER, receivers, MessageReceived(arrival, message))

    def _receivers(self, fid: int, m: SwarmerMessage) -> tuple[int, ...]:
        what = m.what
        if what == "init":  # only those within the challenge's range could answer (the cores check it again)
            return self.near[fid][:int(np.searchsorted(self.near_m[fid], m.range_m * (1 + 1e-9), side="right"))]
        if what == "thaw":
            return self.everybody if fid == HUB_ID else ()
        if what in keys.SWARMER_SWARM_KINDS:
            return tuple(f for f in sorted(self.members.of(m.dest_sid)) if f != fid)
        return (m.dest,) if 0 <= m.dest < len(self.everybody) and m.dest != fid else ()
