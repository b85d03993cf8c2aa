"""Files appear whole or not at all."""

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
