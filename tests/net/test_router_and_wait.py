"""`hub router` is a working Zenoh router, and `hub serve`/`hub record --wait S` wait for one that starts later
(compose starts the router and its clients together)."""

from __future__ import annotations

import signal
import threading
import time

from net_helpers import HUB, endpoint, finish, reaped, spawn, wait_for_text

from agent.zenoh_config import ZenohFlags, open_session


def test_hub_router_relays_between_clients_and_ends_on_sigterm(tmp_path, port):
    with reaped() as procs:
        router = spawn([*HUB, "router", "--listen", endpoint(port)], tmp_path / "router.log")
        procs.append(router)
        wait_for_text(tmp_path / "router.log", f"listening on {endpoint(port)}", 30)
        flags = ZenohFlags(mode="client", connect=(endpoint(port),))
        got = threading.Event()
        with open_session(flags, 5) as a, open_session(flags, 5) as b:
            sub = a.declare_subscriber("swarical/t/x", lambda sample: got.set())
            deadline = time.monotonic() + 10
            while not got.is_set() and time.monotonic() < deadline:
                b.put("swarical/t/x", b"hello")
                got.wait(0.2)
            sub.undeclare()
        assert got.is_set(), "a put from one client never reached the other through `hub router`"
        router.send_signal(signal.SIGTERM)
        assert finish(router, 20) == 0
    assert "router stopped" in (tmp_path / "router.log").read_text()


def test_record_waits_for_a_router_that_starts_later_and_fails_at_once_without_wait(tmp_path, port):
    with reaped() as procs:
        common = ["--show", "w", "--connect", endpoint(port), "--duration", "1"]
        impatient = spawn([*HUB, "record", "-o", str(tmp_path / "no.mcap"), *common], tmp_path / "impatient.log")
        procs.append(impatient)
        assert finish(impatient, 30) == 2
        patient = spawn([*HUB, "record", "-o", str(tmp_path / "w.mcap"), "--wait", "30", *common],
                        tmp_path / "patient.log")
        procs.append(patient)
        time.sleep(2)
        assert patient.poll() is None, "hub record --wait 30 gave up before a router came"
        procs.append(spawn([*HUB, "router", "--listen", endpoint(port)], tmp_path / "router.log"))
        router_up = time.monotonic()
        assert finish(patient, 60) == 0
        # --duration 1 holds even though no hub ever answers for the plan (it was asked for up to --wait 30 s)
        assert time.monotonic() - router_up < 10
    assert (tmp_path / "impatient.log").read_text().startswith(
        f"hub: error: cannot open a Zenoh client session with {endpoint(port)} (waited 0 s)")
    assert not (tmp_path / "no.mcap").exists()
    assert (tmp_path / "w.mcap").stat().st_size > 0


def test_serve_waits_for_a_router_that_starts_later_and_fails_when_nobody_joins(tmp_path, port, grid25):
    with reaped() as procs:
        hub = spawn([*HUB, "serve", str(grid25), "--show", "w", "--mode", "client", "--connect", endpoint(port),
                     "--wait", "30", "--join-timeout", "1", "--duration", "0"], tmp_path / "hub.log")
        procs.append(hub)
        time.sleep(2)
        assert hub.poll() is None, "hub serve --wait 30 gave up before a router came"
        procs.append(spawn([*HUB, "router", "--listen", endpoint(port)], tmp_path / "router.log"))
        assert finish(hub, 60) == 1, "a show nobody joined is a failed show"
    text = (tmp_path / "hub.log").read_text()
    assert "waiting for 25 FLS(s) (1 s of --join-timeout left; --expect N starts with fewer)" in text, text
    assert "join timeout after 1 s: 0 of 25 FLSs joined" in text, text
    assert text.rstrip().endswith("hub: error: nobody joined show 'w' within --join-timeout 1 s (start "
                                  "`agent --ids 0-24 --show w`)"), text
    assert "cannot open" not in text
