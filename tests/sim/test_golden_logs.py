"""The message stream of each pinned simulated run (golden_runs.py) is byte-identical to the one recorded before the
core and runtime were restructured: same events, same times, same payloads; and on any x86-64 machine."""

import json
import os
import platform
import subprocess
import sys
from pathlib import Path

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


# What a machine of another kind would compute: BLAS's generic SSE3 kernels instead of the ones chosen for this CPU,
# and numpy's own loops without their AVX2/AVX-512 versions (each changes the last bit of what swarical.portable
# replaces). Both settings run on any x86-64 machine.
OTHER_MACHINE = {"OPENBLAS_CORETYPE": "Prescott", "NPY_DISABLE_CPU_FEATURES": "X86_V3 X86_V4 AVX512_ICL AVX512_SPR"}


@pytest.mark.slow
@pytest.mark.skipif(platform.machine() not in ("x86_64", "AMD64"), reason="the pinned streams are x86-64's")
@pytest.mark.parametrize("name", ["chess-isr-model", "ref100-rsf"])
def test_the_pinned_stream_does_not_depend_on_the_cpus_blas_kernel_or_vector_units(name, tmp_path):
    """The planner (a mesh sampled, a chess plan) and the simulator (the model sensor's powers and sigmoids) give
    the same bits on a machine that rounds numpy's and BLAS's arithmetic differently: one run per seed anywhere."""
    probe = ("import sys; from pathlib import Path; from golden_runs import run_digest; "
             f"print(run_digest({name!r}, Path(sys.argv[1])))")
    done = subprocess.run([sys.executable, "-c", probe, str(tmp_path)], cwd=Path(__file__).parent,
                          env={**os.environ, **OTHER_MACHINE}, capture_output=True, text=True, timeout=300, check=True)
    assert done.stdout.split()[-1] == GOLDEN[name]
