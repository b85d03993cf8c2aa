"""Rule "quiet back-off" (option `quiet_tick_max_s`; the paper's 500 ms tick, `tick_s`, switches it off)."""

from __future__ import annotations


def next_tick(tick_s: float, quiet_tick_max_s: float, current_s: float, quiet: bool) -> float:
    """The delay until my next periodic localization: doubled (up to `quiet_tick_max_s`) while I am settled and my
    frames repeat themselves exactly (`quiet`: only an exact camera does that, so it matters in simulations with the
    exact sensor, where it halves the time), else the paper's `tick_s`. Any received pose still makes me localize at
    once; primaries and anchors are never quiet, since their ticks pace the inter-swarm rounds."""
    return min(2.0 * current_s, quiet_tick_max_s) if quiet else tick_s
