"""`hub metrics` samples the whole run, including the quiet time after the last move."""

from agent.protocol import Status, World, encode
from orchestrator.metrics import compute_metrics
from planner.pipeline import PlanRequest, plan_from_input
from planner.plan_file import plan_to_bytes
from swarical.mcap_log import McapLog


def test_series_runs_to_the_last_message_even_when_nobody_moved_at_the_end(tmp_path):
    plan = plan_from_input(PlanRequest(input="builtin:grid", size_m=0.2, group=5)).plan
    path = tmp_path / "quiet.mcap"
    with McapLog(path) as log:
        log.attach_plan(plan_to_bytes(plan))
        for fid, target in enumerate(plan.positions):
            for t_ns, moving in ((0, True), (1_000_000_000, False)):  # deploy, land exactly on target at 1 s
                payload = encode(World(src=fid, seq=1 + moving, position=tuple(target), moving=moving))
                log.write(f"swarical/q/world/{fid}", payload, t_ns, t_ns)
        status = encode(Status(src=0, seq=3, state="localizing", correction_m=0.0, moves=1, distance_m=0.0))
        log.write("swarical/q/status/0", status, 5_000_000_000, 5_000_000_000)
    metrics, _ = compute_metrics(str(path), interval_s=0.5)
    out = metrics.as_json()
    assert out["series"]["t_s"][-1] == 5.0
    assert out["final"]["hd_mm"] == 0.0
    assert out["series"]["hd_mm"][-1] == 0.0
