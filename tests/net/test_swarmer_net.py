"""SwarMer over real Zenoh on loopback (issue 9): `hub serve --technique swarmer` and 2 agent processes (`--ids`) fly
the 25-FLS grid as `hub simulate` does.

SwarMer forms its own swarms, so the FLSs of one process must hear the challenges, answers and merges of the other
(agent.swarmer.network) and the hub must thaw from the swarm ids the processes report (orchestrator.swarmer_thaw).
Claims, with the reference sensor (every vector 1.1354 % long: its fixed point, the grid grown by the bias, is a HD of
~2.2 mm that a run reaches however many thaws it gets, where the exact sensor's end level depends on that number):
- the processes' reports once put all 25 FLSs in one swarm (merges crossed between processes);
- the networked HD at the end is within 5 % of the simulations' mean over seeds 0-4 (measured 2026-12-20: simulations
  2.223-2.256 mm, networked seeds 0-2 2.2227 mm each);
- the networked run stays within 2 x that level from no later than the slowest simulation plus 1 s (simulations
  1.5-1.75 s, deployment flight included; networked 1.5-1.75 s; the second is a margin for a loaded machine: the
  processes handle messages one after the other, and latency is 1 ms in the simulator, more here);
- no process dropped anything. About 15 s.
"""

from __future__ import annotations

import numpy as np
from net_helpers import HUB, endpoint, finish, read_report, reaped, spawn, spawn_agents, wait_for_text

from agent.protocol import SwarmerSids, decode
from orchestrator.compare import run_one, time_to
from orchestrator.metrics import compute_metrics
from planner.plan_file import load_plan
from swarical.mcap_log import read_messages

SHOW = "swarmer-e2e"
RANGES = ("0-12", "13-24")
AT_S = 10.0
SEEDS = (0, 1, 2, 3, 4)
SENSOR = "reference"


def _hd_series(path) -> tuple[np.ndarray, np.ndarray]:
    series = compute_metrics(str(path))[0].as_json()["series"]
    return np.array(series["t_s"]), np.array([np.nan if h is None else h for h in series["hd_mm"]])


def _once_one_swarm(path) -> bool:
    """Did the processes' latest reports, at some moment of the recording, name one swarm id for every FLS?"""
    latest: dict[int, SwarmerSids] = {}
    for logged in read_messages(path):
        if "/swarmer/sids/" in logged.key:
            report = decode(logged.payload)
            latest[report.src] = report
            sids = [sid for r in latest.values() for sid in r.sids]
            if len(sids) == 25 and len(set(sids)) == 1:
                return True
    return False


def test_networked_swarmer_converges_as_its_simulation(tmp_path, port, grid25):
    served = tmp_path / "serve.mcap"
    with reaped() as procs:
        hub = spawn([*HUB, "serve", str(grid25), "--show", SHOW, "--listen", endpoint(port), "--duration", str(AT_S),
                     "--expect", "25", "--join-timeout", "30", "--record", str(served), "--sensor", SENSOR,
                     "--technique", "swarmer", "--seed", "0"], tmp_path / "hub.log")
        procs.append(hub)
        wait_for_text(tmp_path / "hub.log", "joined 0", 20)
        agents = spawn_agents(tmp_path, port, SHOW, RANGES)
        procs += agents
        assert [finish(p, 60) for p in (hub, *agents)] == [0] * 3
    for ids in RANGES:
        report = read_report(tmp_path / f"{ids}.json")
        assert report["ended"] == "stopped by the hub" and report["dropped"] == 0
        assert report["received"] > 0 and report["sent_by_kind"]["swarmer_sids"] > 0
    hub_log = (tmp_path / "hub.log").read_text()
    thaws = int(hub_log.split("swarmer: ")[1].split(" thaw")[0])
    assert thaws >= 1 and _once_one_swarm(served)
    plan = load_plan(grid25)
    sims = [run_one(plan, "swarmer", SENSOR, seed, AT_S) for seed in SEEDS]
    level = float(np.mean([r.final_hd_m for r in sims])) * 1e3  # mm
    times = [r.time_to(2e-3 * level) for r in sims]
    t, hd = _hd_series(served)
    t_net = time_to(t, hd, 2 * level)
    print(f"HD at {AT_S:g} s: network {hd[-1]:.3f} mm, simulator {[round(r.final_hd_m * 1e3, 3) for r in sims]} mm; "
          f"time to 2 x {level:.3f} mm: network {t_net} s, simulator {times} s; {thaws} thaws")
    assert abs(hd[-1] - level) <= 0.05 * level
    assert t_net is not None and t_net <= max(times) + 1.0
