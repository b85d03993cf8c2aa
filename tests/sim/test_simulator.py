"""The simulator end to end through the CLI: it converges, it is deterministic, it survives loss, it logs the one
MCAP layout that metrics read."""

import copy
import json

import numpy as np
import pytest
from sim_helpers import two_swarm_plan

from agent.camera_emulation import EmulatedCamera, sensor_for
from agent.config import CoreConfig, WorldConfig
from agent.core import FlsCore
from agent.events import MessageReceived
from agent.protocol import Pose, decode
from orchestrator.cli import main
from orchestrator.simulate import SimConfig, Simulation
from planner.plan import CAMERA_TYPES
from swarical.mcap_log import read_manifest, read_messages


def _simulate(plan, out, *extra):
    assert main(["simulate", str(plan), "-o", str(out), "--quiet", *extra]) == 0


def _metrics(log, capsys, *extra):
    capsys.readouterr()
    assert main(["metrics", str(log), "--json", *extra]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("technique", ["isr", "hc"])
def test_default_converges_below_a_millimetre_with_independent_errors_from_one_dispatcher(
        tiny_plan_file, tmp_path, capsys, technique):
    log = tmp_path / "run.mcap"
    _simulate(tiny_plan_file, log, "--technique", technique, "--duration", "30", "--seed", "3")
    m = _metrics(log, capsys)
    assert m["final"]["hd_mm"] < 1.0
    assert m["series"]["hd_mm"][8] > 10.0  # 2 s in, the deployment error is still there
    assert m["convergence_s"] is not None and m["convergence_s"] < 30
    assert set(m) >= {"final", "series", "convergence_s", "distance_m", "messages"}
    assert m["messages"]["pose"] > 0 and m["messages"]["world"] > 0 and m["malformed"] == 0
    assert m["distance_m"]["min"] >= 1.0  # every FLS flew from the origin to about 1 m up


def test_same_seed_gives_identical_files_and_series_and_another_seed_does_not(tiny_plan_file, tmp_path, capsys):
    a, b, c = tmp_path / "a.mcap", tmp_path / "b.mcap", tmp_path / "c.mcap"
    for path, seed in ((a, "5"), (b, "5"), (c, "6")):
        _simulate(tiny_plan_file, path, "--duration", "8", "--seed", seed)
    assert a.read_bytes() == b.read_bytes()
    assert a.read_bytes() != c.read_bytes()
    assert _metrics(a, capsys)["series"] == _metrics(b, capsys)["series"]
    assert read_manifest(a)["seed"] == "5" and len(read_manifest(a)["plan_digest"]) == 64


def test_every_logged_message_decodes_and_sits_on_its_own_key(tiny_plan_file, tmp_path):
    log = tmp_path / "run.mcap"
    _simulate(tiny_plan_file, log, "--duration", "5", "--show", "demo")
    kinds = set()
    for logged in read_messages(log):
        message = decode(logged.payload)
        kinds.add(message.KIND)
        assert logged.key.startswith("swarical/demo/") and logged.log_ns >= logged.publish_ns
        if message.KIND in ("pose", "status", "world"):
            assert logged.key.endswith(f"/{message.src}")
    assert {"pose", "world", "status", "follow", "notify"} <= kinds


def test_message_loss_and_latency_slow_it_down_but_break_nothing(tiny_plan_file, tmp_path, capsys):
    lossy, lossless = tmp_path / "lossy.mcap", tmp_path / "lossless.mcap"
    _simulate(tiny_plan_file, lossy, "--duration", "20", "--loss", "0.3", "--latency", "0.02")
    _simulate(tiny_plan_file, lossless, "--duration", "20")
    m, ideal = _metrics(lossy, capsys), _metrics(lossless, capsys)
    # Measured (seed 0, with rule "heard loss"): 0.16 mm, converged at 6.0 s, 461 pose copies; without loss 0.11 mm at
    # 5.0 s (before the rule: 0.55 mm from 8.5 s on). Loss costs time, not the sub-millimetre result without loss.
    assert m["final"]["hd_mm"] < 1.0 and ideal["final"]["hd_mm"] < 1.0
    assert m["convergence_s"] is not None and m["convergence_s"] > ideal["convergence_s"]
    # the lossy run's cores heard poses go missing and sent copies (rule "heard loss"); the lossless run's never did
    copies = [sum(1 for logged in read_messages(log) if "/pose/" in logged.key and decode(logged.payload).resent > 0)
              for log in (lossy, lossless)]
    assert copies[0] > 0 and copies[1] == 0


# Reference mode, 10 s (seed 0): measured final HD 14.36 (ISR), 14.48 (HC), 31.43 mm (RSF); at 2 s 33.8, 33.8 and
# 32.5 mm. RSF stalls: FLS 2 lands 80.6 mm from its parent, beyond the reference's 8 cm sight, and an FLS that cannot
# see its parent passes no round on (docs/REPRODUCTION.md 4), so FLS 2-8 never move again after deploying.
REFERENCE_HD_MM = {"isr": 16.0, "hc": 16.0, "rsf": 32.0}


@pytest.mark.parametrize("technique", ["isr", "hc", "rsf"])
def test_reference_mode_runs_every_technique(tiny_plan_file, tmp_path, capsys, technique):
    log = tmp_path / "ref.mcap"
    _simulate(tiny_plan_file, log, "--reference-mode", "--sensor", "reference", "--technique", technique,
              "--duration", "10")
    m = _metrics(log, capsys)
    landed = m["series"]["hd_mm"][8]  # 2 s: every FLS has landed
    assert m["final"]["hd_mm"] < REFERENCE_HD_MM[technique] and m["final"]["hd_mm"] < landed
    if technique != "rsf":
        assert m["final"]["hd_mm"] < 0.5 * landed  # ISR and HC remove more than half the deployment error


def test_a_dispatch_rate_launches_each_fls_in_its_dispatchers_turn_and_the_show_still_converges(
        tiny_plan_file, tmp_path, capsys):
    """As `hub serve --dispatch-rate`: the dispatcher's i-th FLS leaves i / rate seconds in."""
    log = tmp_path / "run.mcap"
    _simulate(tiny_plan_file, log, "--duration", "30", "--dispatch-rate", "4")
    left: dict[int, float] = {}
    for m in read_messages(log):
        if m.key.split("/")[2] == "world":
            world = decode(m.payload)
            if type(world).__name__ == "Flight" or world.moving:
                left.setdefault(world.src, m.log_ns / 1e9)
    assert sorted(left) == list(range(len(left))) and len(left) > 4
    np.testing.assert_allclose([left[f] for f in sorted(left)], np.arange(len(left)) / 4.0, atol=1e-6)
    assert json.loads(read_manifest(log)["sim_config"])["dispatch_rate_hz"] == 4.0
    assert _metrics(log, capsys)["final"]["hd_mm"] < 1.0


def test_bad_input_is_one_line_and_exit_2(tiny_plan_file, tmp_path, capsys):
    assert main(["simulate", str(tmp_path / "missing.npz"), "-o", str(tmp_path / "x.mcap")]) == 2
    assert main(["simulate", str(tiny_plan_file), "-o", str(tmp_path / "x.mcap"), "--loss", "1.5"]) == 2
    assert main(["simulate", str(tiny_plan_file), "-o", str(tmp_path / "x.mcap"), "--core", "tick_s=soon"]) == 2
    assert main(["simulate", str(tiny_plan_file), "-o", str(tmp_path / "x.mcap"), "--sight", "0"]) == 2
    assert main(["simulate", str(tiny_plan_file), "-o", str(tmp_path / "x.mcap"), "--hosts", "0"]) == 2
    assert main(["simulate", str(tiny_plan_file), "-o", str(tmp_path / "x.mcap"), "--dispatch-rate", "-1"]) == 2
    (tmp_path / "junk.mcap").write_bytes(b"not an mcap")
    assert main(["metrics", str(tmp_path / "junk.mcap")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 7 and all(line.startswith("hub: error: ") for line in err)
    assert "tick_s takes a float" in err[2] and "--sight 0" in err[3] and "hosts 0" in err[4]
    assert "dispatch rate -1" in err[5]
    assert not (tmp_path / "x.mcap").exists()


@pytest.mark.slow  # measured 37.6 s (matplotlib renders four figures)
def test_report_writes_the_plots(tiny_plan_file, tmp_path, capsys):
    a, b = tmp_path / "isr.mcap", tmp_path / "rsf.mcap"
    _simulate(tiny_plan_file, a, "--duration", "5")
    _simulate(tiny_plan_file, b, "--duration", "5", "--technique", "rsf")
    assert main(["report", str(a), str(b), "-o", str(tmp_path / "rep")]) == 0
    names = sorted(p.name for p in (tmp_path / "rep").iterdir())
    assert names == ["distance.png", "hd_cd.png", "snapshot_0.png", "snapshot_1.png"]


def test_hub_help_lists_the_simulator_commands(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--help"])
    assert stop.value.code == 0
    out = capsys.readouterr().out
    assert all(name in out for name in ("simulate", "metrics", "estimate-hd", "report"))


def _state(value):
    """A core's state as plain, comparable values (numpy arrays as lists, recursively)."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, dict):
        return {k: _state(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_state(v) for v in value]
    if hasattr(value, "__dict__"):  # the core's small rule helpers (agent.core.DeadBand, HeightSearch)
        return {type(value).__name__: _state(vars(value))}
    return value


def _core_state(core):
    return {name: _state(v) for name, v in vars(core).items() if name not in ("tree", "assignment", "config")}


def test_the_batched_pose_delivery_leaves_every_receiver_as_handling_the_pose_one_by_one_does():
    """The simulator hands a Pose to all swarm-mates at once (`FlsCore.deliver_pose`); it must be `handle` per
    receiver in all but speed, from the mid-deployment states of a real run (swarm-mates in flight)."""
    plan = two_swarm_plan(8)
    sim = Simulation(plan, CoreConfig(), WorldConfig(), SimConfig(duration_s=2.2, seed=1), None)
    sim.run()
    mates = [sim.cores[f] for f in range(1, 8)]  # swarm 0 but its root; FLS 3 sends
    moving = [c.fid for c in mates if c.moving]
    assert moving, "the snapshot should hold swarm-mates in flight"
    base = mates[2]
    poses = [Pose(3, 900, 0, 2, (0.07, 0.001, -0.002), base.epoch, 0.004, (0.003, -0.001, 0.002)),
             Pose(3, 901, 0, 2, None, base.epoch, -1.0, (0.001, 0.0, 0.0)),
             Pose(3, 902, 0, 2, (0.069, 0.0, 0.0), base.epoch, 0.0005, None),
             Pose(3, 903, 0, 2, (0.07, 0.0, 0.0), base.epoch + 1, 0.0, None)]  # a newer epoch: the tree restarts
    now = sim.now
    for pose in poses:
        one_by_one = copy.deepcopy(mates)
        batched = copy.deepcopy(mates)
        expected = [core.handle(MessageReceived(now, pose)) for core in one_by_one]
        got = dict(FlsCore.deliver_pose(batched, now, pose))
        assert [got.get(i, []) for i in range(len(mates))] == expected
        assert [_core_state(c) for c in batched] == [_core_state(c) for c in one_by_one]
        now += 0.01


def test_the_simulators_camera_draws_for_fls_k_come_from_the_agents_camera_stream_of_k():
    """A simulated and a networked run of one seed draw FLS k's camera noise from the same stream,
    `camera_rng(seed, k)`: the simulator measures what the agents' `EmulatedCamera` measures."""
    plan = two_swarm_plan(8)
    world = WorldConfig(sensor="model")
    sim = Simulation(plan, CoreConfig(), world, SimConfig(duration_s=1.0, seed=11), None)
    sim.kernel.positions[:] = plan.positions + np.random.default_rng(5).normal(0.0, 0.004, plan.positions.shape)
    camera = EmulatedCamera(sensor_for(world, plan.sensor.camera), 11, world.visibility_m)
    for fid, targets in ((3, (2, 4, 5)), (3, (2, 4)), (9, (8, 10)), (0, (1,))):  # FLS 3 twice: its stream goes on
        ours = sim.kernel.measure(fid, targets, 0.0)
        theirs = camera.measure(fid, sim.positions[fid], sim.positions[list(targets)], CAMERA_TYPES[plan.camera[fid]])
        np.testing.assert_array_equal(ours, theirs)
        true = sim.positions[list(targets)] - sim.positions[fid]
        seen = ~np.isnan(ours[:, 0])
        assert seen.any() and not np.allclose(ours[seen], true[seen], rtol=0, atol=1e-7)  # noisy, not exact
