"""The message stream of each pinned simulated run (golden_runs.py) is byte-identical to the one recorded before the
core and runtime were restructured: same events, same times, same payloads."""

import json

import pytest
from golden_runs import DIGESTS, RUNS, run_digest

GOLDEN = json.loads(DIGESTS.read_text())


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("golden")


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(RUNS))
def test_simulated_stream_is_byte_identical_to_the_pinned_one(name, folder):
    assert run_digest(name, folder) == GOLDEN[name]
