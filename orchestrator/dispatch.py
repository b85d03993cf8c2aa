"""Deployment: where the dispatchers stand, and the hub's show commands (deploy, stop).

Which dispatcher launches an FLS and its place in that dispatcher's queue are part of its assignment
(orchestrator.assignments: round-robin by fid, as in the simulator). Each dispatcher launches its FLSs one after
another at `rate_hz`: the i-th FLS of a dispatcher leaves `i / rate_hz` seconds after the deploy command (the FLS does
the waiting itself, so the command goes out once and a restarted hub's repeated deploy changes nothing).
"""

from __future__ import annotations

import numpy as np

from agent import keys
from agent.protocol import HUB_ID, Control, Fault, Message, Vec3, encode
from agent.wire import publish_time_attachment
from swarical.errors import UserError


def parse_dispatchers(text: str) -> tuple[Vec3, ...]:
    """`"0,0,0;1.5,0,0"` -> the dispatcher positions in metres."""
    rows = []
    for part in text.split(";"):
        values = part.split(",")
        try:
            row = [float(v) for v in values]
        except ValueError:
            row = []
        if len(row) != 3 or not all(np.isfinite(row)):
            raise UserError(f"--dispatchers {text!r}: {part!r} is not x,y,z in metres")
        rows.append((row[0], row[1], row[2]))
    return tuple(rows)


class ShowControl:
    """Publishes the hub's commands to every FLS of the show, and its `Fault` and `Takeover` records (reliably: BLOCK
    congestion control)."""

    def __init__(self, session, show: str, technique: str, rate_hz: float) -> None:
        self._session = session
        self._show = show
        self._technique = technique
        self._rate_hz = rate_hz
        self._seq = 0

    def send(self, cmd: str) -> None:
        self.put(Control(src=HUB_ID, seq=self.next_seq(), cmd=cmd, technique=self._technique, rate_hz=self._rate_hz))

    def fault(self, fid: int, failed: bool) -> None:
        """FLS `fid` failed (its token went away during the show) or came back: on `fault/<fid>`, for the record."""
        self.put(Fault(src=HUB_ID, seq=self.next_seq(), fid=fid, failed=failed,
                       reason="left" if failed else "rejoined"))

    def next_seq(self) -> int:
        """The hub's next message sequence number."""
        self._seq += 1
        return self._seq

    def put(self, message: Message) -> None:
        """Publish one hub message on its key (a `Takeover`, orchestrator.standby, and SwarMer's thaw,
        orchestrator.swarmer_thaw, come this way too)."""
        import zenoh

        self._session.put(keys.key_for(self._show, message), encode(message),
                          congestion_control=zenoh.CongestionControl.BLOCK, attachment=publish_time_attachment())
