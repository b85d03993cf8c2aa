"""A stop signal always gives the process back: the stop request runs, and a hung cleanup ends in stacks + exit 1."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

from tests.net.net_helpers import REPO

PROGRAM = """
import sys, time, threading
from swarical.stop_signals import on_stop_signal
stop = threading.Event()
on_stop_signal(stop.set, grace_s=1.0)
print("ready", flush=True)
while not stop.is_set():
    time.sleep(0.01)
print("stop requested", flush=True)
if sys.argv[1] == "hang":
    while True:
        time.sleep(0.05)
"""


def _signalled(mode: str) -> tuple[int, str, str, float]:
    proc = subprocess.Popen([sys.executable, "-c", PROGRAM, mode], cwd=REPO, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "ready"
    t0 = time.monotonic()
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=20)
    return proc.returncode, out, err, time.monotonic() - t0


def test_a_clean_stop_exits_normally_without_stacks():
    code, out, err, _ = _signalled("clean")
    assert (code, out.strip(), err) == (0, "stop requested", "")


def test_a_hung_cleanup_ends_with_every_stack_and_exit_1_after_the_grace():
    code, out, err, elapsed = _signalled("hang")
    assert code == 1 and out.strip() == "stop requested"
    assert "Thread 0x" in err and "line 12" in err  # faulthandler's dump names the hanging line
    assert 0.9 <= elapsed < 10.0
