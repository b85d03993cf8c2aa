"""`hub metrics` samples the whole run, including the quiet time after the last move."""

from dataclasses import replace

import numpy as np

from agent.body import flight_time
from agent.protocol import HUB_ID, Fault, Flight, Status, Takeover, World, encode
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


def test_an_empty_dark_spot_is_no_hole_in_the_lit_shape_but_an_empty_lit_one_is(tmp_path):
    """A dark relay that stood in for a failed lit FLS leaves its own spot empty: the lit shape is whole, so the HD
    is 0 (the relay's spot stopped counting when nobody held it). A failed lit FLS that nobody replaced is a hole."""
    plan = plan_from_input(PlanRequest(input="builtin:grid", size_m=0.2, group=5)).plan
    relay, lit, unreplaced = plan.fls_count - 1, 0, 12
    plan = replace(plan, dark=np.arange(plan.fls_count) == relay)
    s = 1_000_000_000

    def world(log, fid, position, t_ns, moving):
        payload = encode(World(src=fid, seq=t_ns // s * 2 + moving, position=tuple(map(float, position)),
                               moving=moving))
        log.write(f"swarical/q/world/{fid}", payload, t_ns, t_ns)

    def hub(log, key, message, t_ns):
        log.write(f"swarical/q/{key}", encode(message), t_ns, t_ns)

    def run(name: str, failures: tuple[int, ...]) -> float:
        path = tmp_path / f"{name}.mcap"
        with McapLog(path) as log:
            log.attach_plan(plan_to_bytes(plan))
            for fid, target in enumerate(plan.positions):
                world(log, fid, target, 0, True)
                world(log, fid, target, s, False)  # deployed exactly onto its target at 1 s
            for fid in failures:
                down = Fault(src=HUB_ID, seq=10 + fid, fid=fid, failed=True, reason="injected")
                hub(log, f"fault/{fid}", down, 2 * s)
            if lit in failures:  # the relay takes the lit role and flies there
                hub(log, f"takeover/{lit}", Takeover(src=HUB_ID, seq=99, failed=lit, standby=relay, sid=0, anchor=-1,
                                                     anchor_target=None, anchored=(), camera="top"), 2 * s)
                world(log, relay, plan.positions[relay], 3 * s, True)
                world(log, relay, plan.positions[lit], 4 * s, False)
        out = compute_metrics(str(path), interval_s=0.5)[0].as_json()
        assert out["failed"] == len(failures)
        return out["final"]["hd_mm"]

    assert run("whole", ()) == 0.0
    assert run("relay_stands_in", (lit,)) < 1e-9  # its detour spot is empty, the lit shape is whole
    assert run("relay_fails", (relay,)) < 1e-9  # a dark FLS lights nothing: nothing of the lit shape is missing
    spacing_mm = 1e3 * min(np.linalg.norm(plan.positions[unreplaced] - p) for k, p in enumerate(plan.positions)
                           if k != unreplaced)
    assert run("lit_fails", (unreplaced,)) > 0.5 * spacing_mm  # its target is uncovered: a hole


def test_a_recording_begun_mid_show_takes_flown_bodies_at_rest_as_landed(tmp_path):
    """A restarted hub's recording hears each body only at rest where it flew to: `World.flown` says it landed before
    the recording began, so the shape is measured; a body at rest that never flew (at its dispatcher) is not in it."""
    plan = plan_from_input(PlanRequest(input="builtin:grid", size_m=0.2, group=5)).plan
    offset = np.array([0.0, 0.0, 0.002])  # every FLS 2 mm high, one still at the dispatcher
    waiting = 3

    def recorded(flown: bool) -> dict:
        path = tmp_path / f"mid{flown}.mcap"
        with McapLog(path) as log:
            log.attach_plan(plan_to_bytes(plan))
            for fid, target in enumerate(plan.positions):
                here = (0.0, 0.0, 0.0) if fid == waiting else tuple(map(float, target + offset))
                payload = encode(World(src=fid, seq=7, position=here, moving=False, flown=flown and fid != waiting))
                log.write(f"swarical/q/world/{fid}", payload, 0, 0)
        return compute_metrics(str(path), interval_s=0.5)[0].as_json()

    # the 24 flown bodies are the shape shifted 2 mm (HD is taken after matching centroids: 0); the one at the
    # dispatcher, 0.1-0.3 m off, would show if it were taken as landed
    assert recorded(True)["final"]["hd_mm"] < 1e-9
    assert recorded(False)["final"]["hd_mm"] is None  # nobody known to have landed: nothing to measure


def test_an_agents_flight_lands_where_it_was_headed_when_its_profile_says(tmp_path):
    """Recorded from agents, a move is one `Flight` (no `World` at its end): the metrics put the body at its
    destination, at rest, once agent.body's profile has flown it there, and not while the log has not got that far."""
    plan = plan_from_input(PlanRequest(input="builtin:grid", size_m=0.2, group=5)).plan
    offset = np.array([0.0, 0.0, 0.002])
    duration_s = flight_time(1.0)  # 1 m, from 1 m below each target

    def recorded(last_s: float) -> dict:
        path = tmp_path / f"flights{last_s}.mcap"
        with McapLog(path) as log:
            log.attach_plan(plan_to_bytes(plan))
            for fid, target in enumerate(plan.positions):
                end = target + offset
                start = end - np.array([0.0, 0.0, 1.0])
                flight = Flight(src=fid, seq=1, start=tuple(map(float, start)), destination=tuple(map(float, end)),
                                started_unix_ns=0)
                log.write(f"swarical/q/world/{fid}", encode(flight), 0, 0)
            ns = round(last_s * 1e9)  # the log's last message
            log.write("swarical/q/status/0", encode(Status(src=0, seq=2, state="localizing", correction_m=0.0,
                                                           moves=1, distance_m=1.0)), ns, ns)
        return compute_metrics(str(path), interval_s=0.25)[0].as_json()

    landed = recorded(duration_s + 0.5)
    assert landed["final"]["hd_mm"] < 1e-9  # the shape, 2 mm high: HD after centroids match is 0
    assert landed["messages"]["flight"] == len(plan.positions) and "world" not in landed["messages"]
    assert recorded(duration_s - 0.2)["final"]["hd_mm"] is None  # still flying when the log ends: nobody landed
