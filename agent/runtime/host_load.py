"""The simulator's model of loaded agent processes (`hub simulate --host-cost S`).

A wall-clock agent handles its FLSs one entry at a time. When what falls due costs more CPU than its process has,
entries wait, timers fire late, and the show changes: on this 2-core machine the networked skateboard's timers fire
0.1-0.8 s late and, in a slow minute, the shape has not settled at 30 s (docs/BENCHMARKS.md). The plain simulator
handles every entry at its due time, so it cannot show this. Here every emulated process (`--hosts`, placed as the
simulator places them) handles its entries one after another, each kernel event costing `cost_s` of its time: an entry
due while its process is busy waits in that process's queue, in due order, and is handled when the process is free,
at that later time (which its core sees). Deterministic: the same inputs give the same run.

An entry belongs to the process of the FLS it is for (a broadcast's: its first receiver's; the simulator's bus makes
one entry per process for a swarm's broadcast under placement by swarms). Entries that wait are out of the kernel's
heap, so a failed FLS cannot come back into a loaded run (`Kernel.rehost` purges only the heap).
"""

from __future__ import annotations

import heapq
from collections import deque
from collections.abc import Callable
from dataclasses import replace

from agent.runtime.kernel import DELIVER, POSE, Kernel

WAKE = 5  # a heap entry kind of its own: process `who` is free to handle the next entry of its queue


class HostLoad:
    """The busy clocks and queues of the emulated processes; `lateness_s`: how late every timer, flight end and start
    was handled (as `NodeCounts.lateness_s` records it on a real agent)."""

    def __init__(self, cost_s: float, host_of: list[int] | None) -> None:
        self.cost_s = cost_s
        self.host_of = host_of
        processes = 1 if host_of is None else max(host_of) + 1
        self.busy = [0.0] * processes
        self.waiting: list[deque[tuple]] = [deque() for _ in range(processes)]
        self.lateness_s: list[float] = []
        # What a process publishes reaches its own FLSs at once (agent.node hands local messages over before anything
        # else): an entry it schedules for itself, due at the time it is handling, is handled then, not queued.
        self.inline_t = [-1.0] * processes  # the time of the entry each process handled last
        self.inline_from = [0] * processes  # the kernel's entry counter when it began: later entries are its own

    def _process(self, kind: int, who) -> int:
        if self.host_of is None:
            return 0
        return self.host_of[who[0] if kind <= POSE else who]

    def run(self, kernel: Kernel, end: float, progress: Callable[[float], None] | None = None) -> None:
        """As `Kernel.run_virtual`, every entry due by `end` (or waiting), each handled when its process is free."""
        clock, heap, pop = kernel.clock, kernel.heap, heapq.heappop
        busy, waiting, late, cost = self.busy, self.waiting, self.lateness_s, self.cost_s
        inline_t, inline_from = self.inline_t, self.inline_from
        next_report = 1.0 if progress is not None else float("inf")
        while heap and heap[0][0] <= end:
            entry = pop(heap)
            t = entry[0]
            if entry[2] == WAKE:
                h = entry[3]
                if busy[h] > t:  # what it handed its own FLSs since kept it busy longer
                    kernel.schedule(busy[h], WAKE, h, None)
                    continue
                entry = waiting[h].popleft()
            else:
                h = self._process(entry[2], entry[3])
                if t == inline_t[h] and entry[1] > inline_from[h]:  # its own message, handed over at once
                    before = kernel.events
                    kernel.dispatch(entry)
                    busy[h] += cost * (kernel.events - before)
                    continue
                if busy[h] > t or waiting[h]:  # busy: wait in line (a wake is due whenever the line is not empty)
                    if not waiting[h]:
                        kernel.schedule(busy[h], WAKE, h, None)
                    waiting[h].append(entry)
                    continue
            clock.t = t
            if t >= next_report:
                progress(t)
                next_report = int(t) + 1.0
            if entry[2] > POSE:
                late.append(t - entry[0])
            elif entry[2] == DELIVER and entry[0] < t:  # its event says when it is handled, as on an agent
                entry = (*entry[:4], replace(entry[4], now=t))
            inline_t[h], inline_from[h] = t, kernel.counter
            before = kernel.events
            kernel.dispatch((t, *entry[1:]))
            busy[h] = t + cost * (kernel.events - before)
            if waiting[h]:
                kernel.schedule(busy[h], WAKE, h, None)
        clock.t = end
