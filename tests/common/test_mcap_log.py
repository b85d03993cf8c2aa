"""The shared MCAP layout: what is written is read back, and a failed run leaves no file behind."""

import pytest

from swarical.errors import UserError
from swarical.mcap_log import McapLog, read_manifest, read_messages, read_plan_bytes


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
    for in_log_time_order in (True, False):
        with pytest.raises(UserError, match=r"bogus\.mcap"):
            list(read_messages(path, log_time_order=in_log_time_order))
    with pytest.raises(UserError, match="no such MCAP file"):
        list(read_messages(tmp_path / "missing.mcap"))


@pytest.mark.parametrize("fast_path", [True, False])
def test_write_puts_the_same_bytes_in_the_file_as_the_mcap_writers_add_message(tmp_path, monkeypatch, fast_path):
    """`McapLog.write` bypasses `Writer.add_message` for speed (or not, where mcap's internals are missing); the file
    must not tell the difference."""
    import random

    from swarical import mcap_log

    monkeypatch.setattr(mcap_log, "FAST_PATH", fast_path)

    from mcap.writer import CompressionType, Writer

    from swarical import __version__
    from swarical.mcap_log import ENCODING, PROFILE

    rng = random.Random(3)
    records = [(f"swarical/t/k/{rng.randrange(7)}", rng.randbytes(rng.randrange(1, 3000)), rng.randrange(10**12))
               for _ in range(2000)]  # ~3 MB: several chunks, log times out of order
    ours = tmp_path / "ours.mcap"
    with McapLog(ours) as log:
        for key, payload, t in records:
            log.write(key, payload, log_ns=t, publish_ns=t // 2)
    theirs = tmp_path / "theirs.mcap"
    with open(theirs, "wb") as stream:
        writer = Writer(stream, compression=CompressionType.ZSTD)
        writer.start(profile=PROFILE, library=f"swarical/{__version__}")
        channels: dict[str, int] = {}
        for sequence, (key, payload, t) in enumerate(records, start=1):
            if key not in channels:
                channels[key] = writer.register_channel(topic=key, message_encoding=ENCODING, schema_id=0)
            writer.add_message(channel_id=channels[key], log_time=t, data=payload, publish_time=t // 2,
                               sequence=sequence)
        writer.finish()
    assert ours.read_bytes() == theirs.read_bytes()
    assert [m.payload for m in read_messages(ours)] == [p for _, p, _ in sorted(records, key=lambda r: r[2])]


@pytest.mark.parametrize("fast_path", [True, False])
def test_more_keys_than_mcap_has_channel_ids_read_back_under_their_own_keys(tmp_path, monkeypatch, fast_path):
    """MCAP's channel ids are 16 bits; a 100,000-FLS show has ~300,000 keys. Past KEYED_CHANNEL_FROM (65,000; 100
    here, so that the test is quick) they share one channel. bench/bench_simulator.py's 100k run writes the real one."""
    from swarical import mcap_log

    monkeypatch.setattr(mcap_log, "FAST_PATH", fast_path)
    monkeypatch.setattr(mcap_log, "KEYED_CHANNEL_FROM", 100)
    keys = [f"swarical/t/world/{i}" for i in range(250)]
    path = tmp_path / "big.mcap"
    with McapLog(path) as log:
        for t, key in enumerate(keys + keys[::-1]):  # every key twice: registered ones and shared ones again
            log.write(key, key[-3:].encode(), log_ns=t, publish_ns=t)
    messages = list(read_messages(path))
    assert [m.key for m in messages] == keys + keys[::-1]
    assert all(m.payload == m.key[-3:].encode() for m in messages)
    assert len({m.log_ns for m in messages}) == 500
