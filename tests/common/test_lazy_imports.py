"""`hub --help` and `hub plan` of a point cloud load only what they use (their start-up time is the imports)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np

HEAVY = ("numpy", "scipy", "sklearn", "trimesh", "matplotlib", "zenoh", "cv2", "mcap", "msgspec", "agent.core",
         "agent.show_config", "planner.pipeline")


def _loaded_after(code: str) -> set[str]:
    """Top-level modules of HEAVY that a fresh interpreter holds after running `code`."""
    probe = (f"import sys\n{code}\n"
             f"print('loaded:', *(m for m in {HEAVY!r} if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    return set(done.stdout.splitlines()[-1].split()[1:])


def test_hub_help_imports_nothing_heavy():
    code = ("import contextlib\nfrom orchestrator.cli import main\n"
            "with contextlib.suppress(SystemExit):\n    main(['--help'])")
    loaded = _loaded_after(code)
    assert loaded == set()


def test_hub_plan_of_a_point_cloud_needs_no_mesh_plot_network_or_fls_core_library(tmp_path):
    cloud = tmp_path / "tiny.xyz"
    np.savetxt(cloud, np.random.default_rng(0).uniform(0, 0.3, size=(60, 3)))
    loaded = _loaded_after(f"from orchestrator.cli import main\n"
                           f"main(['plan', {str(cloud)!r}, '-o', {str(tmp_path / 'tiny.plan')!r}, '-G', '20'])")
    assert {"numpy", "scipy", "sklearn", "planner.pipeline"} <= loaded
    assert not loaded & {"trimesh", "matplotlib", "zenoh", "cv2", "mcap", "msgspec", "agent.core", "agent.show_config"}
