"""`hub compare`: several techniques on one plan, same bodies, cameras, sensor and seeds, measured the same way.

Each run is a `Simulation` advanced in steps of `sample_s` virtual seconds; after each step the Hausdorff and Chamfer
distances of the bodies' resting positions are taken in-process (`orchestrator.metrics.hausdorff_chamfer`, with the
rule of `hub metrics`: an FLS counts once it has landed, against the targets of the FLSs deployed so far, dark FLSs
included). Messages are counted by kind on their keys (the bus's log, nothing written), `world/` truth excluded.
"Time to X" is the first sample from which the HD stays at or below X until the end of the run (None: never).
"""

from __future__ import annotations

import math
import time
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from agent.show_config import ShowConfig
from orchestrator.metrics import hausdorff_chamfer
from orchestrator.simulate import SimConfig, Simulation
from planner.plan import Plan


class CountingLog:
    """A bus log that only counts messages and bytes by kind (the kind named by the key, docs/KEYSPACE.md)."""

    def __init__(self) -> None:
        self.count: Counter[str] = Counter()
        self.bytes: Counter[str] = Counter()

    def write(self, key: str, payload: bytes, log_ns: int, publish_ns: int) -> None:
        kind = message_kind(key)
        self.count[kind] += 1
        self.bytes[kind] += len(payload)


def message_kind(key: str) -> str:
    """`swarical/<show>/swarm/3/pose/7` → pose, `.../fls/7/notify` → notify, `.../swarmer/fls/7/ack` → swarmer.ack,
    `.../swarmer/challenge/7` → swarmer.init, `.../swarmer/sids/7` → swarmer.sids, `.../world/7` → world."""
    parts = key.split("/")[2:]
    if not parts:
        return "other"
    if parts[0] == "swarmer" and len(parts) >= 2:
        if parts[1] in ("challenge", "sids"):
            return "swarmer.init" if parts[1] == "challenge" else "swarmer.sids"
        return f"swarmer.{parts[-1]}"
    if parts[0] == "swarm" and len(parts) >= 3:
        return parts[2]
    if parts[0] == "fls" and len(parts) >= 3:
        return parts[2]
    return parts[0]


def time_to(t_s: np.ndarray, hd: np.ndarray, threshold: float) -> float | None:
    """First sample time from which the HD stays ≤ `threshold` to the end (None: never); any unit, HD's."""
    above = np.flatnonzero(~(hd <= threshold))  # NaN (nobody landed yet) counts as above
    if above.size == 0:
        return float(t_s[0])
    last = int(above[-1])
    return float(t_s[last + 1]) if last + 1 < t_s.size else None


@dataclass
class RunResult:
    """One technique, sensor and seed: HD/CD series (metres, m²) at `t_s`, and the totals at the end."""

    technique: str
    sensor: str
    seed: int
    t_s: np.ndarray
    hd_m: np.ndarray
    cd_m2: np.ndarray
    distance_mean_m: float
    distance_min_m: float
    moves: int
    messages: dict[str, int] = field(default_factory=dict)
    message_bytes: int = 0
    wall_s: float = 0.0

    def time_to(self, threshold_m: float) -> float | None:
        return time_to(self.t_s, self.hd_m, threshold_m)

    @property
    def final_hd_m(self) -> float:
        return float(self.hd_m[-1])

    def row(self, thresholds_mm: tuple[float, ...]) -> dict[str, object]:
        """The table's row: mm and seconds, as the paper reports."""
        final = self.final_hd_m
        sent = {k: v for k, v in self.messages.items() if k != "world"}
        row: dict[str, object] = {"technique": self.technique, "sensor": self.sensor, "seed": self.seed,
                                  "final_hd_mm": final * 1e3, "final_cd_mm2": float(self.cd_m2[-1]) * 1e6}
        for mm in thresholds_mm:
            row[f"t_hd_le_{mm:g}mm_s"] = self.time_to(mm * 1e-3)
        row["t_hd_le_2x_final_s"] = self.time_to(2.0 * final)
        row["t_hd_le_final_plus_10pct_s"] = self.time_to(1.1 * final)
        row.update({"distance_mean_m": self.distance_mean_m, "distance_min_m": self.distance_min_m,
                    "moves": self.moves, "messages": sum(sent.values()), "message_bytes": self.message_bytes,
                    "wall_s": self.wall_s})
        return row


def shape_error(sim: Simulation) -> tuple[float, float]:
    """(HD m, CD m²) of the bodies' resting positions now, as `hub metrics` would sample them."""
    bodies = sim.bodies
    moves = np.array([b.moves for b in bodies])
    flying = np.array([b.moving for b in bodies])
    deployed = moves >= 1
    landed = deployed & ((moves >= 2) | ~flying)
    if landed.sum() < 2:
        return math.nan, math.nan
    hd, cd2, _ = hausdorff_chamfer(sim.positions[landed], sim.plan.positions[deployed])
    return hd, cd2


def run_one(plan: Plan, technique: str, sensor: str, seed: int, duration_s: float, sample_s: float = 0.25,
            sight_m: float | None = None, core: tuple[str, ...] = (), hosts: int = 1,
            host_cost_s: float = 0.0) -> RunResult:
    """One simulated run of `technique` on `plan`, sampled every `sample_s` virtual seconds; `core` (`NAME=VALUE`),
    `hosts` and `host_cost_s` as `hub simulate`'s --core, --hosts and --host-cost."""
    show = ShowConfig(technique=technique, sensor=sensor, lens=plan.sensor.camera, seed=seed, sight_m=sight_m,
                      core=core)
    log = CountingLog()
    config = SimConfig(duration_s=duration_s, seed=seed, hosts=hosts, host_cost_s=host_cost_s)
    sim = Simulation(plan, show.core_config(), show.world(), config, log)
    started = time.perf_counter()
    sim.start()
    steps = max(1, round(duration_s / sample_s))
    t_s, hd, cd = np.zeros(steps + 1), np.full(steps + 1, np.nan), np.full(steps + 1, np.nan)
    for k in range(1, steps + 1):
        t = duration_s if k == steps else k * sample_s
        sim.advance(t)
        t_s[k] = t
        hd[k], cd[k] = shape_error(sim)
    distance = np.array([b.distance_m for b in sim.bodies])
    sent = sum(v for k, v in log.bytes.items() if k != "world")
    return RunResult(technique, sensor, seed, t_s, hd, cd, float(distance.mean()), float(distance.min()),
                     sim.moves, dict(sorted(log.count.items())), sent, time.perf_counter() - started)


def summary(results: list[RunResult], thresholds_mm: tuple[float, ...]) -> list[dict[str, object]]:
    """Per technique and sensor: the median over seeds of every numeric column, and the seeds' range of the times
    and final HD (min, max), None where a seed never got there."""
    groups: dict[tuple[str, str], list[dict[str, object]]] = {}
    for r in results:
        groups.setdefault((r.technique, r.sensor), []).append(r.row(thresholds_mm))
    out = []
    for (technique, sensor), rows in groups.items():
        line: dict[str, object] = {"technique": technique, "sensor": sensor, "seeds": len(rows)}
        for name, value in rows[0].items():
            if name in ("technique", "sensor", "seed") or not isinstance(value, int | float | type(None)):
                continue
            values = [row[name] for row in rows]
            reached = [v for v in values if v is not None]
            line[f"{name}_median"] = float(np.median(reached)) if len(reached) == len(values) else None
            line[f"{name}_range"] = [min(reached), max(reached)] if reached else None
        out.append(line)
    return out
