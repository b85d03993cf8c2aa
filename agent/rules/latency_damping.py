"""Rule "damp by latency" (options `latency_damping_s`, `latency_gain`).

An FLS corrects against its swarm-mates' edges as last heard. When they arrive late (swarm-mates in other processes
far away, or a loaded process whose queue is the latency), several FLSs correct for the same offset before any hears
of the others' moves, and the swarm overshoots and swings: in the simulator a swarm split over two processes 0.4 s
apart ends at 82 mm with the latency debounce alone, 0.26 mm with this rule as well (docs/REPRODUCTION.md section 7).
So once the latest mate's delay (agent.rules.latency_debounce.LatencyWatch) exceeds `latency_damping_s`, an FLS flies
only `latency_gain` of its intra-swarm correction. Within one process the delay is zero and nothing changes.
"""

from __future__ import annotations


def latency_gain(latest_delay_s: float, above_s: float, gain: float) -> float:
    """The fraction of a correction to fly: `gain` when the latest mate's delay exceeds `above_s` (> 0), else 1."""
    return gain if 0.0 < above_s < latest_delay_s else 1.0
