"""SwarMer over real Zenoh on loopback (issue 9): `hub serve --technique swarmer` and 2 agent processes (`--ids`) fly
the 25-FLS grid as `hub simulate` does.

SwarMer forms its own swarms, so the FLSs of one process must hear the challenges, answers and merges of the other
(agent.swarmer.network) and the hub must thaw from the swarm ids the processes report (orchestrator.swarmer_thaw).
Claims, with the reference sensor (every vector 1.1354 % long: its fixed point, a grid grown by the bias, is a HD of
~2.2 mm that only a show merged into one swarm reaches, where the exact sensor's end level depends on how many thaws
a run happened to get): the networked HD at the end is within 10 % of the simulations' mean over seeds 0-4 (they
spread by 0.5 %, the networked runs measured by 1 %); the networked run gets within 2 x that level no later than the
slowest simulation plus 1 s (the simulations take 1.25-1.5 s, deployment flight included; the networked runs measured
1.5-2.25 s: processes handle messages one after the other, latency 1 ms in the simulator, more here); the hub thawed;
and no process dropped anything.
"""

from __future__ import annotations

import numpy as np
from net_helpers import HUB, endpoint, finish, read_report, reaped, spawn, spawn_agents, wait_for_text

from orchestrator.compare import run_one, time_to
from orchestrator.metrics import compute_metrics
from planner.plan_file import load_plan

SHOW = "swarmer-e2e"
RANGES = ("0-12", "13-24")
AT_S = 10.0
SEEDS = (0, 1, 2, 3, 4)
SENSOR = "reference"


def _hd_series(path) -> tuple[np.ndarray, np.ndarray]:
    series = compute_metrics(str(path))[0].as_json()["series"]
    return np.array(series["t_s"]), np.array([np.nan if h is None else h for h in series["hd_mm"]])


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
    assert thaws >= 1
    plan = load_plan(grid25)
    sims = [run_one(plan, "swarmer", SENSOR, seed, AT_S) for seed in SEEDS]
    level = float(np.mean([r.final_hd_m for r in sims])) * 1e3  # mm
    times = [r.time_to(2e-3 * level) for r in sims]
    t, hd = _hd_series(served)
    t_net = time_to(t, hd, 2 * level)
    print(f"HD at {AT_S:g} s: network {hd[-1]:.3f} mm, simulator {[round(r.final_hd_m * 1e3, 3) for r in sims]} mm; "
          f"time to 2 x {level:.3f} mm: network {t_net} s, simulator {times} s; {thaws} thaws")
    assert abs(hd[-1] - level) <= 0.1 * level
    assert t_net is not None and t_net <= max(times) + 1.0
