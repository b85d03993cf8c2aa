"""The body: the reference's trapezoidal flight times and 5° dead-reckoning model, and both RNG policies."""

import math

import numpy as np
import pytest

from agent.body import Body, IndependentDraws, SharedDraws, flight_time, make_draws, perturb


@pytest.mark.parametrize(("length_m", "seconds"), [(0.07, 0.374), (0.01, 0.141), (2.0, 2.0), (3.0, 2.5)])
def test_flight_time_follows_the_reference_trapezoid(length_m, seconds):
    assert flight_time(length_m) == pytest.approx(seconds, abs=1e-3)


def test_dead_reckoning_keeps_the_length_and_deviates_at_most_five_degrees():
    rng = np.random.default_rng(1)
    worst = 0.0
    for _ in range(2000):
        v = tuple(rng.normal(size=3))
        w = perturb(v, 2 * math.pi * rng.random(), rng.random())
        assert np.linalg.norm(w) == pytest.approx(np.linalg.norm(v))
        cos = np.dot(v, w) / (np.linalg.norm(v) * np.linalg.norm(w))
        worst = max(worst, math.degrees(math.acos(min(1.0, cos))))
    assert 4.5 < worst <= 5.0 + 1e-9


def test_vertical_moves_use_the_reference_fallback_basis():
    w = perturb((0.0, 0.0, 3.0), 0.3, 1.0)
    assert np.linalg.norm(w) == pytest.approx(3.0)
    assert 2 * 3.0 * math.sin(math.radians(5) / 2) == pytest.approx(np.linalg.norm(np.subtract(w, (0, 0, 3.0))),
                                                                    rel=1e-6)


def test_shared_draws_give_every_fls_the_same_kth_move_and_independent_ones_do_not():
    shared, own = SharedDraws(7, 3), IndependentDraws(7, 3)
    assert shared.draw(0, 4) == shared.draw(2, 4) != shared.draw(2, 5)
    assert own.draw(0, 0) != own.draw(1, 0)
    with pytest.raises(ValueError):
        make_draws("forked", 0, 1)


def test_a_body_lands_at_its_perturbed_destination_and_counts_the_commanded_length():
    body = Body(0, (0.0, 0.0, 0.0), SharedDraws(3, 1))
    t = body.start_move((0.0, 3.0, 0.0))
    assert t == pytest.approx(2.5) and body.moving
    end = body.finish_move()
    assert not body.moving and body.distance_m == pytest.approx(3.0)
    assert 0 < np.linalg.norm(np.subtract(end, (0, 3.0, 0))) <= 0.0873 * 3.0 + 1e-9
