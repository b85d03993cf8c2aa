"""The core's named rules: each one a small unit with its own options in `agent.config.CoreConfig`, tested alone.

A rule is a departure from (or an addition to) the paper's bare algorithm that a real camera or network made
necessary. The core (agent.core.fls) calls each one at one place; `RULES` names them, the options that set them and
the values that switch them off, so an ablation is a list of `--core NAME=VALUE` flags.
"""

from __future__ import annotations

# rule -> (its CoreConfig options, the option values that switch it off)
RULES: dict[str, tuple[tuple[str, ...], dict[str, object]]] = {
    "average before moving": (("average_frames", "settle_sigmas"), {"average_frames": 1}),
    "blind members do not block": (("blind_members_block",), {"blind_members_block": True}),
    "damp by latency": (("latency_damping_s", "latency_gain"), {"latency_damping_s": 0.0}),
    "debounce by latency": (("debounce_per_latency",), {"debounce_per_latency": 0.0}),
    "debounce by lateness": (("debounce_per_lateness",), {"debounce_per_lateness": 0.0}),
    "dead band": (("settled_deadband_m", "inter_deadband_m", "deadband_moves"),
                  {"settled_deadband_m": 0.0, "inter_deadband_m": 0.0}),
    "derived edge": (("derive_edges",), {"derive_edges": False}),
    "edge before the parent's flight": (("parent_flight",), {"parent_flight": False}),
    "fallback mates": (("fallback_mates", "descendant_fallbacks"), {"fallback_mates": 0}),
    "heard loss": (("lossy_above", "lossy_retries", "lossy_gain"), {"lossy_above": 0.0}),
    "hold at the parent": (("search_holds_at_parent",), {"search_holds_at_parent": False}),
    "landmarks": (("landmarks",), {"landmarks": False}),
    "leash": (("leash_reach",), {"leash_reach": 0.0}),
    "long astray excused": (("astray_excused_s",), {"astray_excused_s": 0.0}),
    "quiet back-off": (("quiet_tick_max_s",), {"quiet_tick_max_s": 0.5}),
    "recentre": (("recentre_swarm",), {"recentre_swarm": False}),
    "retries": (("retries", "retry_s"), {"retries": 0}),
    "search": (("search_step_m", "search_dwell_s", "search_reach"), {"search_step_m": 0.0}),
    "seen by others": (("sight_astray_mates",), {"sight_astray_mates": False}),
}
