"""The show's sensing and behaviour are set once at the hub: agents fly with them, flags override them loudly, the
recording's manifest holds them, and a value nobody can fly with is refused on both sides (real Zenoh, 127.0.0.1)."""

from __future__ import annotations

import re
import subprocess

import msgpack
import numpy as np
import pytest
from net_helpers import AGENT, HUB, REPO, endpoint, finish, read_report, reaped, spawn, spawn_agents

from agent import keys
from agent.camera_emulation import EmulatedCamera
from agent.protocol import SCHEMA_VERSION, PlanMeta, encode
from agent.zenoh_config import ZenohFlags, open_session
from sensing.error_models import make_sensor
from swarical.mcap_log import read_manifest

SHOW = "cfg"


def test_agents_fly_with_the_hubs_configuration_and_a_differing_flag_warns(tmp_path, port, grid25):
    recording = tmp_path / "show.mcap"
    plain, overriding = "0-11", "12-24"
    with reaped() as procs:
        hub = spawn([*HUB, "serve", str(grid25), "--show", SHOW, "--listen", endpoint(port), "--duration", "2",
                     "--join-timeout", "30", "--sensor", "reference", "--seed", "7", "--core", "quiet_tick_max_s=0.5",
                     "--record", str(recording)],
                    tmp_path / "hub.log")
        procs.append(hub)
        procs += spawn_agents(tmp_path, port, SHOW, (plain,))
        procs += spawn_agents(tmp_path, port, SHOW, (overriding,), "--sensor", "model", "--seed", "7")
        assert [finish(p, 60) for p in procs] == [0, 0, 0]
    hub_config = {"technique": "isr", "sensor": "reference", "reference_mode": False, "lens": "wide", "seed": 7,
                  "core": ["quiet_tick_max_s=0.5"], "sight_m": None, "anchor_sight_m": None,
                  "dr_rng": None}  # the core option reached them
    report = read_report(tmp_path / f"{plain}.json")
    assert report["show_config"] == hub_config and report["overridden"] == []
    assert report["ended"] == "stopped by the hub" and report["dropped"] == 0
    assert "warning" not in (tmp_path / f"{plain}.log").read_text()
    report = read_report(tmp_path / f"{overriding}.json")
    assert report["show_config"] == {**hub_config, "sensor": "model"} and report["overridden"] == ["sensor"]
    warnings = [line for line in (tmp_path / f"{overriding}.log").read_text().splitlines() if "warning" in line]
    assert warnings == ["agent: warning: --sensor 'model' overrides the hub's 'reference' for this agent's FLSs"]
    manifest = read_manifest(recording)
    assert {k: manifest[k] for k in ("sensor", "reference_mode", "lens", "seed", "core")} == {
        "sensor": "reference", "reference_mode": "False", "lens": "wide", "seed": "7", "core": "quiet_tick_max_s=0.5"}


@pytest.mark.parametrize(("flag", "value", "message"), [
    ("--core", "no_such=1", "hub: error: --core 'no_such=1': expected NAME=VALUE with NAME one of technique,"),
    ("--sight", "0", "hub: error: --sight 0: expected a positive number of metres"),
    ("--anchor-sight", "-1", "hub: error: --anchor-sight -1: expected a positive number of metres"),
    ("--lens", "no-such-lens", "hub: error: --lens: camera 'no-such-lens': not a preset"),
    ("--seed", "-1", "hub: error: --seed -1: expected a non-negative integer"),
])
def test_hub_refuses_a_show_configuration_nobody_can_fly_in_one_line(grid25, flag, value, message):
    done = subprocess.run([*HUB, "serve", str(grid25), "--show", SHOW, flag, value], cwd=REPO, capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 2
    assert done.stderr.splitlines()[0].startswith(message) and len(done.stderr.splitlines()) == 1


def _meta_body(**changes: object) -> bytes:
    body = msgpack.unpackb(encode(PlanMeta(src=-1, seq=0, show=SHOW, fls=25, swarms=1, digest="ab" * 32,
                                           technique="isr")))
    return msgpack.packb({**body, "v": SCHEMA_VERSION, **changes}, use_bin_type=True)


@pytest.mark.parametrize(("changes", "reason"), [
    ({"sensor": "bogus"}, "sensor 'bogus': expected one of none, reference, model"),
    ({"sensor": 3}, "plan_meta.sensor: expected a string"),
    ({"seed": -5}, "seed -5: expected a non-negative integer"),
])
def test_agent_counts_and_drops_a_plan_summary_it_cannot_fly_with(tmp_path, port, changes, reason):
    hub = open_session(ZenohFlags(mode="router", listen=(endpoint(port),)))
    queryable = hub.declare_queryable(keys.plan_meta(SHOW), lambda q: q.reply(keys.plan_meta(SHOW),
                                                                             _meta_body(**changes)))
    try:
        with reaped() as procs:
            procs.append(spawn([*AGENT, "--id", "0", "--show", SHOW, "--connect", endpoint(port), "--wait", "1.5"],
                               tmp_path / "a.log"))
            assert finish(procs[0], 30) == 2
    finally:
        queryable.undeclare()
        hub.close()
    text = (tmp_path / "a.log").read_text()
    dropped = re.search(r"agent: error: swarical/cfg/plan/meta: dropped (\d+) unusable repl(y|ies) from the hub, "
                        r"the last because (.*)", text)
    assert dropped is not None and int(dropped[1]) >= 1 and dropped[3] == reason, text
    assert "Traceback" not in text


def test_an_fls_camera_draws_do_not_depend_on_which_process_hosts_it():
    sensor = make_sensor("model", camera="wide", visibility="unlimited")  # detection by distance only
    together, alone = EmulatedCamera(sensor, seed=7), EmulatedCamera(sensor, seed=7)
    own, targets = np.zeros(3), np.array([[0.05, 0.0, 0.0], [0.0, 0.06, 0.01]])
    together.measure(1, own, targets, "top")  # another FLS of the same process measures first
    seen_together = together.measure(2, own, targets, "top")
    assert np.array_equal(seen_together, alone.measure(2, own, targets, "top"), equal_nan=True)
    assert not np.isnan(seen_together).any() and not np.array_equal(seen_together, targets)  # seen, with error
    assert not np.array_equal(EmulatedCamera(sensor, seed=8).measure(2, own, targets, "top"), seen_together)
