"""What the live view costs the hub: the time of one `FoxgloveLive.tick()` (every live channel watched by a real
WebSocket client on loopback) for plans of several sizes, with and without the once-a-second metrics, and so the
share of one core at the defaults (clouds at 5 Hz, metrics and status at 1 Hz).

Run from the repository root: `.venv/bin/python bench/bench_live_view.py` (half a minute). Prints one Markdown table.
Every FLS has a position and a state, as in a running show; the client drains what it gets on its own thread.
"""

from __future__ import annotations

import sys
import threading
import time
from collections import deque
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from agent import keys  # noqa: E402
from agent.protocol import Status, World, encode  # noqa: E402
from orchestrator import foxglove_live as fl  # noqa: E402
from orchestrator.foxglove_client import LiveViewClient  # noqa: E402
from orchestrator.live import LiveView  # noqa: E402
from orchestrator.plan_source import load_plan_source  # noqa: E402
from orchestrator.tap import TapSample  # noqa: E402

TICKS = 50


def measure(spec: str) -> tuple[int, float, float]:
    plan = load_plan_source(spec).plan
    view = LiveView("b", plan.positions, plan.dark)
    rng = np.random.default_rng(0)
    for fid, p in enumerate(plan.positions + rng.normal(0, 0.001, plan.positions.shape)):
        view.on_sample(TapSample(keys.world("b", fid), encode(World(src=fid, seq=1, position=tuple(p), moving=False)),
                                 0, 0))
        view.on_sample(TapSample(keys.status("b", fid), encode(Status(src=fid, seq=2, state="localizing",
                                                                       correction_m=1e-4, moves=1, distance_m=0.1)),
                                 0, 0))
    live = fl.FoxgloveLive("b", plan, view, lambda: plan.fls_count, port=0, rate_hz=0.001)  # its own loop idles
    live.start()
    try:
        with LiveViewClient(f"ws://127.0.0.1:{live.port}") as client:
            client.wait_for_channels(7, 10)
            client.subscribe(list(client.channels))
            threading.Thread(target=lambda: deque(client.messages(60), maxlen=0), daemon=True).start()
            time.sleep(0.5)
            cloud_tick = _time_ticks(live, metrics=False)
            metrics_tick = _time_ticks(live, metrics=True)
    finally:
        live.stop()
    return plan.fls_count, cloud_tick, metrics_tick


def _time_ticks(live: fl.FoxgloveLive, metrics: bool) -> float:
    """Seconds per tick: the clouds only, or the clouds and the metrics/status (due once a second in a show)."""
    started = time.perf_counter()
    for _ in range(TICKS):
        live._next_metrics = 0.0 if metrics else float("inf")
        live.tick()
    return (time.perf_counter() - started) / TICKS


def main() -> int:
    print("| plan | FLSs | clouds tick (ms) | clouds + metrics tick (ms) | share of a core (defaults) |"
          "\n|---|---|---|---|---|")
    for spec in ("builtin:grid", "builtin:chess", "builtin:sphere"):
        count, cloud, both = measure(spec)
        share = (4 * cloud + both) * 100
        print(f"| {spec} | {count} | {cloud * 1e3:.2f} | {both * 1e3:.2f} | {share:.1f} % |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
