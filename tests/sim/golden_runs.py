"""Simulated runs whose message streams are pinned: restructuring the core or the runtime must not change one byte.

Each run is a `hub simulate` command line; its digest is SHA-256 over every logged message (key, log time, publish
time, payload) in log order, so it pins what the cores did, not how the MCAP writer chunked it. `python
tests/sim/golden_runs.py` rewrites `golden_digests.json` (only do that for a deliberate change of behaviour, and say
so in the commit).
"""

from __future__ import annotations

import hashlib
import json
import struct
import sys
from pathlib import Path

DIGESTS = Path(__file__).with_name("golden_digests.json")
DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data"
CHESS_100 = DATA / "reference-plans" / "chess_100_50_spanning_2.txt"

# name -> (plan: "chess" for builtin:chess or "chess_100" for the reference plan, simulate flags)
RUNS: dict[str, tuple[str, tuple[str, ...]]] = {
    "chess-isr-exact": ("chess", ("--technique", "isr", "--duration", "8")),
    "chess-hc-exact": ("chess", ("--technique", "hc", "--duration", "8")),
    "chess-rsf-exact": ("chess", ("--technique", "rsf", "--duration", "8")),
    "chess-isr-model": ("chess", ("--technique", "isr", "--sensor", "model", "--duration", "8", "--seed", "1")),
    "chess-hc-model": ("chess", ("--technique", "hc", "--sensor", "model", "--duration", "8")),
    "chess-rsf-model": ("chess", ("--technique", "rsf", "--sensor", "model", "--duration", "8")),
    "chess-isr-loss": ("chess", ("--technique", "isr", "--loss", "0.2", "--latency", "0.01", "--duration", "8")),
    "ref100-isr": ("chess_100", ("--technique", "isr", "--sensor", "reference", "--reference-mode",
                                 "--duration", "8")),
    "ref100-hc": ("chess_100", ("--technique", "hc", "--sensor", "reference", "--reference-mode", "--duration", "8")),
    "ref100-rsf": ("chess_100", ("--technique", "rsf", "--sensor", "reference", "--reference-mode",
                                 "--duration", "8")),
}


def make_plan(which: str, folder: Path) -> Path:
    from orchestrator.cli import main

    path = folder / f"{which}.npz"
    if not path.exists():
        if which == "chess":
            args = ["plan", "builtin:chess", "-o", str(path)]
        else:
            args = ["plan", str(CHESS_100), "--scale", "0.034", "--range", "0.0612", "0.0782", "--dark", "reference",
                    "--cameras", "reference", "-o", str(path)]
        assert main(args) == 0
    return path


def stream_digest(log: Path) -> str:
    from swarical.mcap_log import read_messages

    h = hashlib.sha256()
    for m in read_messages(log):
        key = m.key.encode()
        h.update(struct.pack("<IqqI", len(key), m.log_ns, m.publish_ns, len(m.payload)))
        h.update(key)
        h.update(m.payload)
    return h.hexdigest()


def run_digest(name: str, folder: Path) -> str:
    from orchestrator.cli import main

    which, flags = RUNS[name]
    plan = make_plan(which, folder)
    log = folder / f"{name}.mcap"
    assert main(["simulate", str(plan), "-o", str(log), "--quiet", *flags]) == 0
    return stream_digest(log)


if __name__ == "__main__":
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        digests = {name: run_digest(name, Path(tmp)) for name in RUNS}
    DIGESTS.write_text(json.dumps(digests, indent=1) + "\n")
    json.dump(digests, sys.stdout, indent=1)
