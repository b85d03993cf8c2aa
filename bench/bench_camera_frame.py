"""One emulated camera frame with the model sensor (`EmulatedCamera.measure`, the largest share of a model-sensor
simulation): process time per frame when the observer's camera type is one value (a name, or the plan's int8 code as
the simulator passes it) against the per-row selection of an array of codes (what an int8 code cost before it took
the one-value path). All three give the same vectors; this prints the best of several repeats of each, in one process.

    .venv/bin/python bench/bench_camera_frame.py [--targets 14] [--frames 500] [--repeats 7]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from agent.camera_emulation import camera_for
from agent.config import WorldConfig


def best_us_per_frame(camera_type, frames: list[np.ndarray], own: np.ndarray, repeats: int) -> tuple[float, list]:
    best, out = float("inf"), []
    for _ in range(repeats):
        camera = camera_for(WorldConfig(sensor="model"), "wide", 0)  # fresh draws: every variant sees the same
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
    variants = {"name 'side'": "side", "int8 code": np.int8(1),
                "per-row codes (baseline)": np.full(args.targets, 1, dtype=np.int8)}
    results = {label: best_us_per_frame(value, frames, own, args.repeats) for label, value in variants.items()}
    reference = results["per-row codes (baseline)"][1]
    for label, (us, out) in results.items():
        same = all(np.array_equal(a, b, equal_nan=True) for a, b in zip(out, reference, strict=True))
        print(f"{label}: {us:.1f} us per frame of {args.targets} targets (same vectors as the baseline: {same})")
    baseline = results["per-row codes (baseline)"][0]
    print(f"int8 code against per-row codes: {baseline / results['int8 code'][0]:.2f}x "
          f"(load average {os.getloadavg()[0]:.2f})")


if __name__ == "__main__":
    main()
