"""One emulated camera frame with the model sensor (`EmulatedCamera.measure`, once the largest share of a model-sensor
simulation): process time per frame through the compiled frame (agent.compiled_camera, what the simulator and the
agents use), with the observer's camera type as the plan's int8 code, as a name and as per-row codes, against the numpy
model (`sensing.error_models.MarkerSensor`) in the same process. All give the same vectors; this prints the best of
several repeats of each.

    .venv/bin/python bench/bench_camera_frame.py [--targets 14] [--frames 500] [--repeats 7]
"""

from __future__ import annotations

import argparse
import os
import time
from functools import partial

import numpy as np

from agent.camera_emulation import EmulatedCamera, camera_for
from agent.config import WorldConfig
from sensing.error_models import make_sensor


def best_us_per_frame(make_camera, camera_type, frames: list[np.ndarray], own: np.ndarray,
                      repeats: int) -> tuple[float, list]:
    best, out = float("inf"), []
    for _ in range(repeats):
        camera = make_camera()  # fresh draws: every variant sees the same
        t0 = time.process_time()
        out = [camera.measure(k % 50, own, frame, camera_type) for k, frame in enumerate(frames)]
        best = min(best, (time.process_time() - t0) / len(frames) * 1e6)
    return best, out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=14, help="swarm-mates in a frame (skateboard mean: 14)")
    parser.add_argument("--frames", type=int, default=500)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    rng = np.random.default_rng(1)
    own = np.array([0.1, 0.2, 0.3])
    frames = [own + rng.normal(0.0, 0.06, (args.targets, 3)) for _ in range(args.frames)]
    compiled = partial(camera_for, WorldConfig(sensor="model"), "wide", 0)
    numpy_model = partial(EmulatedCamera, make_sensor("model", camera="wide"), 0)
    variants = {"numpy model, int8 code (baseline)": (numpy_model, np.int8(1)),
                "compiled, int8 code": (compiled, np.int8(1)), "compiled, name 'side'": (compiled, "side"),
                "compiled, per-row codes": (compiled, np.full(args.targets, 1, dtype=np.int8))}
    results = {label: best_us_per_frame(make, kind, frames, own, args.repeats)
               for label, (make, kind) in variants.items()}
    baseline_us, reference = results["numpy model, int8 code (baseline)"]
    for label, (us, out) in results.items():
        same = all(np.array_equal(a, b, equal_nan=True) for a, b in zip(out, reference, strict=True))
        print(f"{label}: {us:.1f} us per frame of {args.targets} targets (same vectors as the baseline: {same})")
    print(f"compiled against numpy, int8 code: {baseline_us / results['compiled, int8 code'][0]:.2f}x "
          f"(load average {os.getloadavg()[0]:.2f})")


if __name__ == "__main__":
    main()
