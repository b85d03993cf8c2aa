"""The compiled camera frame gives the numpy model's vectors bit for bit from the same draws (agent.compiled_camera)."""

from __future__ import annotations

import numpy as np
import pytest

from agent.camera_emulation import camera_for
from agent.compiled_camera import CompiledMarkerSensor
from agent.config import WorldConfig
from sensing.error_models import make_sensor


def frames(seed: int, count: int = 600) -> list[np.ndarray]:
    """Frames of 1–30 targets from a few mm to 40 cm in every direction, with exact zeros, axis-aligned rows and
    targets straight above and below among them (the edges of the field-of-view rules)."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(count):
        n = int(rng.integers(1, 31))
        v = rng.normal(size=(n, 3)) * rng.uniform(0.003, 0.4, size=(n, 1))
        if k % 5 == 0:
            v[0] = 0.0
            v[-1, :2] = 0.0
        if k % 7 == 0:
            v[rng.integers(n), rng.integers(3)] = 0.0
        out.append(v)
    return out


SENSORS = {
    "model": {},
    "paper": {},
    "model, regular lens": {"camera": "regular"},
    "model, 8 cm cap": {"max_range_m": 0.08},
    "model, no field of view": {"visibility": "unlimited"},
    "model, mean errors": {"mean": True},
    "model, 2 mm marker": {"marker_mm": 2.0},
}


@pytest.mark.parametrize("label", SENSORS)
@pytest.mark.parametrize("cameras", ["top", "side", "bottom", np.int8(2), "per row"])
def test_compiled_frame_is_the_numpy_model_bit_for_bit(label: str, cameras) -> None:
    options = SENSORS[label]
    sensor = make_sensor("paper" if label == "paper" else "model", **options)
    compiled = CompiledMarkerSensor(sensor)
    numpy_rng, compiled_rng = np.random.default_rng(5), np.random.default_rng(5)
    code_rng = np.random.default_rng(6)
    seen = 0
    for v in frames(3):
        kinds = code_rng.integers(0, 3, v.shape[0]).astype(np.int8) if cameras == "per row" else cameras
        expected, expected_visible = sensor.measure(v, kinds, numpy_rng)
        got, got_visible = compiled.measure(v, kinds, compiled_rng)
        assert np.array_equal(got_visible, expected_visible)
        assert np.array_equal(got.view(np.int64), expected.view(np.int64))  # the same bits, NaN where not seen
        seen += int(expected_visible.sum())
    assert seen > 50  # the frames test measurements, not only refusals


def test_the_emulated_camera_measures_through_the_compiled_frame() -> None:
    camera = camera_for(WorldConfig(sensor="model"), "wide", 0)
    own = np.array([0.1, 0.2, 0.3])
    targets = own + np.array([[0.0, 0.0, 0.05], [0.04, 0.0, 0.06], [0.0, 0.0, -0.05]])
    numpy_sensor = make_sensor("model", camera="wide")
    rng = np.random.default_rng(np.random.SeedSequence(0, spawn_key=(0, 4)))
    expected, _ = numpy_sensor.measure(targets - own, "top", rng)
    assert np.array_equal(camera.measure(4, own, targets, "top"), expected, equal_nan=True)
    assert not np.isnan(expected[0]).any()
