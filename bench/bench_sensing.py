"""Sensing speed on this machine: detection + pose on a full 1280×720 frame and on a tracked region, PnP alone,
rendering, and the sensor model's vectorised measure. Prints milliseconds (median of repeated runs).

    .venv/bin/python bench/bench_sensing.py [--repeat 200] [--threads 1]
"""

from __future__ import annotations

import argparse
import statistics
import time

import cv2
import numpy as np

from sensing.cameras import CAMERAS
from sensing.error_models import make_sensor
from sensing.pose import MarkerTracker, PoseEstimator
from sensing.render import MarkerPlacement, RenderOptions, facing_pose, render_marker


def _median_ms(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return 1000.0 * statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=200)
    parser.add_argument("--threads", type=int, default=1, help="OpenCV threads (default 1, as one FLS core)")
    args = parser.parse_args()
    cv2.setNumThreads(args.threads)
    rng = np.random.default_rng(0)
    camera = CAMERAS["wide"].undistorted()
    print(f"OpenCV {cv2.__version__}, {args.threads} thread(s), median of {args.repeat} runs, wide lens 1280x720")
    for side_mm, distance_mm in ((4.7, 70.0), (20.0, 100.0)):
        rotation, translation = facing_pose(distance_mm / 1000, yaw_deg=90)
        placement = MarkerPlacement(0, side_mm / 1000, rotation, translation)
        image = render_marker(camera, placement, RenderOptions(), rng)
        estimator = PoseEstimator(camera, side_mm / 1000)
        tracker = MarkerTracker(estimator)
        assert len(tracker.update(image)) == 1, "the benchmark marker must be detected"
        full = _median_ms(lambda e=estimator, i=image: e.detect(i), args.repeat)
        tracked = _median_ms(lambda t=tracker, i=image: t.update(i), args.repeat)
        region = tracker.region_of(0, image.shape)
        print(f"  {side_mm:4.1f} mm marker at {distance_mm:.0f} mm ({camera.fx * side_mm / distance_mm:.0f} px): "
              f"detect+pose full frame {full:.2f} ms, tracked region {tracked:.3f} ms "
              f"({region[2] - region[0]}x{region[3] - region[1]} px)")
        authors = PoseEstimator(camera, side_mm / 1000, refinement="authors")
        print(f"      authors' pipeline (fixed 11x11 cornerSubPix), full frame: "
              f"{_median_ms(lambda e=authors, i=image: e.detect(i), args.repeat):.2f} ms")
    corners = estimator.detect(image)[0].corners_px
    pnp = _median_ms(lambda: estimator.pose_from_corners(0, corners), args.repeat * 10)
    print(f"  solvePnPGeneric IPPE_SQUARE (both solutions) alone: {pnp * 1000:.1f} us")
    render = _median_ms(lambda: render_marker(camera, placement, RenderOptions(), rng), max(10, args.repeat // 10))
    print(f"  render one 1280x720 frame (with noise): {render:.1f} ms")
    sensor = make_sensor("model")
    vectors = rng.normal(size=(10000, 3)) * 0.07
    cams = rng.integers(0, 3, 10000)
    measure = _median_ms(lambda: sensor.measure(vectors, cams, rng), args.repeat)
    print(f"  sensor model 'model': measure 10,000 pairs {measure:.2f} ms ({measure * 100:.1f} ns a pair)")


if __name__ == "__main__":
    main()
