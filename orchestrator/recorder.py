"""The recorder: every sample of a show into one MCAP file (the layout of swarical.mcap_log), off Zenoh's threads.

Samples arrive on Zenoh's threads and go into an unbounded queue; one writer thread (the mcap writer is not
thread-safe) drains it. On close the recorder writes the manifest with what it saw and what it could not write, so a
reader can tell a complete log from a lossy one. A recording that cannot be completed (its folder vanished during
the show, the disk is full) is dropped whole and `stop()` says so with `RecordingLost`, at once: the caller still
closes its session and exits instead of tripping over a half-closed writer.
"""

from __future__ import annotations

import os
import queue
import threading
from pathlib import Path

from orchestrator.tap import TapSample
from swarical.mcap_log import McapLog

_CLOSE = None


class RecordingLost(Exception):
    """The recording could not be completed and nothing of it was kept; the message is one line naming the file."""


class Recorder:
    """A tap sink with a start/stop lifecycle writing `path`; the file appears only once `stop()` succeeded."""

    def __init__(self, path: str | os.PathLike[str], plan_bytes: bytes | None, manifest: dict[str, str]) -> None:
        self.path = path
        self._plan_bytes = plan_bytes
        self._manifest = dict(manifest)
        self._queue: queue.SimpleQueue[TapSample | None] = queue.SimpleQueue()
        self._thread: threading.Thread | None = None
        self._log: McapLog | None = None
        self.written = 0
        self.unwritable = 0
        self._counts: dict[str, int] | None = None

    def start(self) -> None:
        self._log = McapLog(self.path)
        self._thread = threading.Thread(target=self._write_loop, name="recorder", daemon=True)
        self._thread.start()

    def set_plan(self, plan_bytes: bytes) -> None:
        """The plan to attach (written at `stop()`, so it may be learnt after recording began)."""
        self._plan_bytes = plan_bytes

    def add_manifest(self, **entries: str) -> None:
        """More manifest entries (written at `stop()`)."""
        self._manifest.update(entries)

    def on_sample(self, sample: TapSample) -> None:
        self._queue.put(sample)  # counted by the writer thread, the only one that touches the counts

    def _write_loop(self) -> None:
        assert self._log is not None
        while (sample := self._queue.get()) is not _CLOSE:
            try:
                self._log.write(sample.key, sample.payload, sample.log_ns, sample.publish_ns)
                self.written += 1
            except Exception:  # e.g. disk full: count it, keep the rest of the show
                self.unwritable += 1

    def stop(self) -> dict[str, int]:
        """Flush, write the manifest (with the counts) and close the file; returns the counts. A second call returns
        the same counts. Raises `RecordingLost` if the file could not be completed (then nothing is left of it).

        Stop the tap first: what arrives after this call is not recorded.
        """
        if self._counts is not None:
            return self._counts
        assert self._log is not None and self._thread is not None
        self._queue.put(_CLOSE)
        self._thread.join()
        counts = {"seen": self.written + self.unwritable, "written": self.written, "unwritable": self.unwritable}
        self._counts = counts
        log, self._log = self._log, None
        try:
            if self._plan_bytes is not None:
                log.attach_plan(self._plan_bytes)
            log.add_manifest({**self._manifest, **{f"recorder_{k}": str(v) for k, v in counts.items()}})
            log.close()
        except (OSError, ValueError) as exc:
            log.abort()
            folder = Path(self.path).parent
            reason = (f"its folder {folder} disappeared during the show" if not folder.is_dir()
                      else getattr(exc, "strerror", None) or str(exc))
            raise RecordingLost(f"{self.path}: the recording was lost ({reason}); "
                                f"{counts['seen']} messages not kept") from None
        return counts
