"""The in-process bus: the simulator's transport. A broadcast reaches the sender's swarm-mates (a Notify its
destination) after `latency_s`, each receiver losing it with probability `loss` (seeded draws); a Pose becomes one
heap entry handed to all its receivers at once (`FlsCore.deliver_pose`). Every message and every body's truth is
encoded with the protocol codec and written on its Zenoh key to a log (the one MCAP layout, swarical.mcap_log), so
metrics read simulated and recorded runs alike."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from agent import keys
from agent.events import MessageReceived
from agent.protocol import Follow, Message, Notify, Pose, World, encode
from agent.runtime.kernel import DELIVER, POSE, Kernel

NS = 1_000_000_000


class MessageLog(Protocol):
    def write(self, key: str, payload: bytes, log_ns: int, publish_ns: int) -> None: ...


class InProcessBus:
    """`mates[fid]`: the FLSs that hear fid's swarm broadcasts (its swarm but itself). `host_of[fid]`, if given: the
    emulated process of each FLS; a message then reaches receivers on the sender's process at once and the others
    after `latency_s` (without it, every receiver after `latency_s`)."""

    def __init__(self, kernel: Kernel, show: str, mates: list[tuple[int, ...]], latency_s: float, loss: float,
                 loss_rng: np.random.Generator, log: MessageLog | None, host_of: list[int] | None = None) -> None:
        self.kernel, self.show, self.log = kernel, show, log
        self.mates = mates
        self.mate_cores: list[list] | None = None  # the receivers' cores, per sender (made once cores exist)
        self.latency_s, self.loss, self.loss_rng = latency_s, loss, loss_rng
        self.truth_keys = [keys.key_for(show, World(fid, 0, (0.0, 0.0, 0.0), False)) for fid in range(len(mates))]
        self.keys: dict[tuple, str] = {}  # (message type, src, sid or dest) -> key
        self.messages = 0
        self.host_of = host_of
        self.router = None  # [swarmer hook, issue 9] carries the message kinds in `router.kinds` (agent.swarmer)

    def truth(self, message: World, now: float) -> None:
        self.messages += 1
        if self.log is not None:
            ns = round(now * NS)
            self.log.write(self.truth_keys[message.src], encode(message), ns, ns)

    def flight(self, truth: World, start: tuple[float, float, float], destination: tuple[float, float, float],
               now: float) -> None:
        """Only the log's `World` record of the start: the simulator's cameras read the bodies themselves."""
        self.truth(truth, now)

    def landed(self, truth: World, now: float) -> None:
        """The log's `World` record of the end."""
        self.truth(truth, now)

    def send(self, fid: int, message: Message, now: float) -> None:
        if self.router is not None and type(message) in self.router.kinds:
            self.router.send(fid, message, now)
            return
        arrival = now + self.latency_s
        self._log(message, now, arrival)
        kind = type(message)
        if kind is Pose or kind is Follow:
            receivers = self.mates[fid]
        elif isinstance(message, Notify):  # (RSF's `RoundNotify` too)
            n = len(self.mates)
            receivers = (message.dest,) if 0 <= message.dest < n and message.dest != fid else ()
        else:
            return
        lossy = self.loss > 0.0 and receivers
        if lossy:
            kept = self.loss_rng.random(len(receivers)) >= self.loss
            receivers = tuple(r for r, k in zip(receivers, kept, strict=True) if k)
        if not receivers:
            return
        if self.host_of is None:
            self._deliver(fid, message, receivers, arrival, bool(lossy))
            return
        here = self.host_of[fid]
        near = tuple(r for r in receivers if self.host_of[r] == here)
        far = tuple(r for r in receivers if self.host_of[r] != here)
        for group, at in ((near, now), (far, arrival)):
            if group:
                self._deliver(fid, message, group, at, True)

    def _deliver(self, fid: int, message: Message, receivers: tuple[int, ...], at: float, subset: bool) -> None:
        """One kernel entry handing `message` to `receivers` at `at` (`subset`: not all of the sender's mates)."""
        kernel = self.kernel
        if type(message) is Pose:
            if self.mate_cores is None:
                self.mate_cores = [[kernel.cores[f] for f in mates] for mates in self.mates]
            cores = [kernel.cores[r] for r in receivers] if subset else self.mate_cores[fid]
            kernel.schedule(at, POSE, receivers, (message, cores))
        else:
            kernel.schedule(at, DELIVER, receivers, MessageReceived(at, message))

    def _log(self, message: Message, sent: float, received: float) -> None:
        self.messages += 1
        if self.log is not None:
            kind = type(message)
            which = (kind, message.src, message.sid if kind is Pose or kind is Follow else getattr(message, "dest", 0))
            key = self.keys.get(which)
            if key is None:
                key = self.keys[which] = keys.key_for(self.show, message)
            self.log.write(key, encode(message), round(received * NS), round(sent * NS))
