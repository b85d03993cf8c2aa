"""The shared MCAP layout: what is written is read back, and a failed run leaves no file behind."""

import pytest

from orchestrator.mcap_log import McapLog, read_manifest, read_messages, read_plan_bytes
from swarical.errors import UserError


def test_messages_plan_and_manifest_round_trip(tmp_path):
    path = tmp_path / "run.mcap"
    with McapLog(path) as log:
        log.attach_plan(b"plan-bytes")
        log.add_manifest({"seed": 7, "technique": "isr"})
        for i in range(100):
            log.write(f"swarical/t/status/{i % 5}", bytes([i]), log_ns=1000 + i, publish_ns=990 + i)
    messages = list(read_messages(path))
    assert [m.payload for m in messages] == [bytes([i]) for i in range(100)]
    assert messages[7].key == "swarical/t/status/2" and messages[7].log_ns == 1007 and messages[7].publish_ns == 997
    assert read_plan_bytes(path) == b"plan-bytes"
    assert read_manifest(path) == {"seed": "7", "technique": "isr"}


def test_a_run_that_fails_leaves_no_partial_file(tmp_path):
    path = tmp_path / "run.mcap"
    with pytest.raises(RuntimeError), McapLog(path) as log:
        log.write("swarical/t/status/0", b"x", 1, 1)
        raise RuntimeError("simulated crash")
    assert list(tmp_path.iterdir()) == []


def test_reading_a_file_that_is_not_mcap_names_it(tmp_path):
    path = tmp_path / "bogus.mcap"
    path.write_bytes(b"not an mcap file at all")
    with pytest.raises(UserError, match=r"bogus\.mcap"):
        list(read_messages(path))
    with pytest.raises(UserError, match="no such MCAP file"):
        list(read_messages(tmp_path / "missing.mcap"))
