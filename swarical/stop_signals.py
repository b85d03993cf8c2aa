"""SIGTERM / Ctrl-C for our long-running commands: ask the loop to end, and never let cleanup hang the process.

The handler only sets the caller's stop request; the command then closes its Zenoh session and files as usual. If it is
still alive `grace_s` seconds after the signal (a library call that does not return), every thread's stack goes to
stderr and the process exits with status 1, so a supervisor (compose, a test, a shell script) always gets it back and
the log says where it stuck.
"""

from __future__ import annotations

import faulthandler
import signal
import sys
from collections.abc import Callable

STOP_GRACE_S = 10.0
WRITER_STOP_GRACE_S = 30.0  # the hub and the recorder may still be closing a large MCAP file


def on_stop_signal(request_stop: Callable[[], object], grace_s: float = STOP_GRACE_S) -> None:
    """Install the handler for SIGTERM and SIGINT (main thread only, as Python requires)."""

    def handle(_signum: int, _frame: object) -> None:
        request_stop()  # no printing here: the main thread may be inside a write to the same stream
        faulthandler.dump_traceback_later(grace_s, exit=True, file=sys.stderr)

    for signum in (signal.SIGTERM, signal.SIGINT):
        signal.signal(signum, handle)
