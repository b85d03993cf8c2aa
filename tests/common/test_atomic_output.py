"""Files appear whole or not at all."""

import os

import pytest

from swarical.files import atomic_output


def test_output_appears_only_after_success(tmp_path):
    target = tmp_path / "sub" / "plan.npz"
    with atomic_output(target) as tmp:
        tmp.write_bytes(b"data")
        assert not target.exists()
        assert tmp.suffix == ".npz" and tmp.parent == target.parent
    assert target.read_bytes() == b"data"


def test_failure_keeps_the_previous_file_and_removes_the_temporary(tmp_path):
    target = tmp_path / "plan.npz"
    target.write_bytes(b"old")
    with pytest.raises(ValueError), atomic_output(target) as tmp:
        tmp.write_bytes(b"half")
        raise ValueError("boom")
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.npz"]


def test_output_gets_the_usual_file_mode_not_mkstemps_private_one(tmp_path):
    target = tmp_path / "report.png"
    with atomic_output(target) as tmp:
        tmp.write_bytes(b"png")
    mask = os.umask(0)
    os.umask(mask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~mask
