"""Failure detection at the hub: an FLS whose liveliness token goes away while the show runs has failed.

A tap sink. Zenoh drops a process's tokens when its session closes, when its TCP link breaks (a killed process: at
once) and when it stays silent past its link lease (`--lease`, 2 s by default: agent.zenoh_config), so one signal
covers a crash, a hang and a cut link. Only the show's running part counts (armed at deploy, disarmed at stop): a leave
before deploy is "missing", one after the stop is the normal end. A failed FLS whose token comes back (a restored
link, a restarted agent process) is no longer failed. Every change is handed to `publish` as a `Fault` record, which
the hub puts on `fault/<fid>` so recordings and metrics know who lit nothing from when.
"""

from __future__ import annotations

import threading
from collections.abc import Callable

from orchestrator.tap import ALIVE_PUT, TapSample


class FailureDetector:
    """The FLSs that failed during the show, and the changes not yet announced (`take_news`)."""

    def __init__(self, alive_prefix: str) -> None:
        self._prefix = alive_prefix.rstrip("/") + "/"
        self._lock = threading.Lock()
        self._armed = False
        self._failed: set[int] = set()
        self._ever_failed: set[int] = set()
        self._news: list[tuple[int, bool]] = []  # (fid, failed) in the order they happened

    def arm(self) -> None:
        """The show runs (deploy went out): from now on a leave is a failure."""
        with self._lock:
            self._armed = True

    def disarm(self) -> None:
        """The show ends (stop goes out): leaving is normal now."""
        with self._lock:
            self._armed = False

    def on_sample(self, sample: TapSample) -> None:
        if not sample.key.startswith(self._prefix):
            return
        fid_text = sample.key[len(self._prefix):]
        if not fid_text.isdigit():
            return  # the live view counts it as malformed
        fid = int(fid_text)
        with self._lock:
            if sample.payload == ALIVE_PUT:
                if fid in self._failed:
                    self._failed.discard(fid)
                    self._news.append((fid, False))
            elif self._armed and fid not in self._failed:
                self._failed.add(fid)
                self._ever_failed.add(fid)
                self._news.append((fid, True))

    def take_news(self) -> list[tuple[int, bool]]:
        """The changes since the last call: (fid, True) failed, (fid, False) came back."""
        with self._lock:
            news, self._news = self._news, []
            return news

    def failed(self) -> frozenset[int]:
        """Failed now."""
        with self._lock:
            return frozenset(self._failed)

    def ever_failed(self) -> frozenset[int]:
        """Failed at some time during the show (come back or not)."""
        with self._lock:
            return frozenset(self._ever_failed)


def announce(detector: FailureDetector, publish: Callable[[int, bool], None],
             say: Callable[[str], None]) -> list[int]:
    """Publish the detector's news as `Fault` records and say them in one line each (failed ones, back ones); returns
    the FLSs that failed in this news (for hot standbys, orchestrator.standby)."""
    from agent.id_ranges import format_ids

    news = detector.take_news()
    for fid, failed in news:
        publish(fid, failed)
    down = [fid for fid, failed in news if failed]
    back = [fid for fid, failed in news if not failed]
    if down:
        say(f"failed: {len(down)} FLS(s) left during the show: {format_ids(down)}")
    if back:
        say(f"back: {len(back)} failed FLS(s) re-joined: {format_ids(back)}")
    return down
