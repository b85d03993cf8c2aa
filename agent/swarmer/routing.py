"""SwarMer's messages on the simulator's in-process bus (agent.runtime.bus): who hears what.

A challenge reaches the FLSs planned within the camera's reach of its sender (the cores themselves filter by the
challenge's range, so this only spares the bus deliveries nobody would act on); a message to a swarm reaches the FLSs
whose swarm id it is now (as a Zenoh subscription to `swarmer/swarm/<sid>/**` would); a thaw reaches everybody; the
rest goes to its destination. Latency, seeded loss and the MCAP log are the bus's.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from agent import keys
from agent.events import MessageReceived
from agent.protocol import HUB_ID, SwarmerMessage, encode
from agent.runtime.bus import NS, InProcessBus
from agent.runtime.kernel import DELIVER


class SwarmerRouter:
    """Plugged into `InProcessBus.router`; `targets` (n, 3) planned positions, metres."""

    kinds = (SwarmerMessage,)

    def __init__(self, bus: InProcessBus, targets: np.ndarray, reach_m: float) -> None:
        self.bus = bus
        n = len(targets)
        near = cKDTree(targets).query_ball_point(targets, r=reach_m * (1 + 1e-9)) if n else []
        self.near = [tuple(sorted(f for f in group if f != i)) for i, group in enumerate(near)]
        self.everybody = tuple(range(n))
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
        if what == "init":
            return self.near[fid]
        if what == "thaw":
            return self.everybody if fid == HUB_ID else ()
        if what in keys.SWARMER_SWARM_KINDS:
            cores = self.bus.kernel.cores
            return tuple(f for f, core in enumerate(cores) if f != fid and core is not None and core.sid == m.dest_sid)
        return (m.dest,) if 0 <= m.dest < len(self.everybody) and m.dest != fid else ()
