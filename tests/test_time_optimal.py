"""Time-optimal bound (issue 14 item 5)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vsatctl import load_profile
from vsatctl.errors import ConfigError
from vsatctl.plant.time_optimal import ActuatorLimits, bang_bang, time_optimal_s

LIM = ActuatorLimits.from_profile(load_profile(), correction=1.5)


def _oracle(distance, lim, dt=2e-4):
    """Brute force: simulate y'' = -a y' + c a (u - f) with full drive then full reverse for a
    grid of switch times; the fastest switch that stops within 0.5 BIT of the target."""
    d = abs(distance)
    sgn = 1.0 if distance > 0 else -1.0
    f = lim.friction_up_bits if sgn > 0 else -lim.friction_down_bits
    c, a, u = lim.c_bits_per_bit_s, lim.a_per_s, lim.u_max_bits
    best = np.inf
    for ts in np.linspace(0.0, d / (c * (u - f)) + 0.3, 1500):
        y = v = t = 0.0
        while True:
            drive = (u - f) if t < ts else -(u + f)
            v += dt * (-a * v + c * a * drive)
            y += dt * v
            t += dt
            if t >= ts and v <= 0:
                break
        if y >= d - 0.5:
            best = min(best, t)
            break
    return best


def test_benchmark_move_is_about_5_99_s():
    # issue 14: 1000 -> 4000 BITS with correction 1.5, bang-bang minimum 5.99 s
    b = bang_bang(3000.0, LIM)
    assert b.time_s == pytest.approx(5.99, abs=0.005)
    assert b.peak_speed_bits_s == pytest.approx(2.25 * (255 - 30), rel=1e-3)  # 506 BITS/s


@pytest.mark.parametrize("distance", [100.0, -100.0, 3000.0, -3000.0, 7.0])
def test_against_a_brute_force_simulation(distance):
    assert time_optimal_s(distance, LIM) == pytest.approx(_oracle(distance, LIM), abs=0.01)


def test_speed_limit_adds_a_cruise_arc():
    lim = ActuatorLimits(vmax_bits_s=350.0)
    b = bang_bang(3000.0, lim)
    assert b.t_cruise_s > 0 and b.peak_speed_bits_s == 350.0
    assert b.time_s > bang_bang(3000.0, ActuatorLimits()).time_s


@settings(max_examples=100, deadline=None)
@given(st.floats(1, 5000), st.floats(1, 5000))
def test_monotone_in_distance_and_down_is_faster_with_gravity_helping(d1, d2):
    lo, hi = sorted((d1, d2))
    assert time_optimal_s(lo, LIM) <= time_optimal_s(hi, LIM) + 1e-12
    assert time_optimal_s(-hi, LIM) <= time_optimal_s(hi, LIM) + 1e-12  # friction 15 < 30


def test_vectorised_equals_scalar_and_zero_is_zero():
    d = np.array([[0.0, 50.0], [-400.0, 2500.0]])
    out = time_optimal_s(d, LIM)
    assert out.shape == d.shape and out[0, 0] == 0.0
    assert out[1, 1] == time_optimal_s(2500.0, LIM)


def test_bad_input():
    with pytest.raises(ConfigError):
        time_optimal_s(float("nan"), LIM)
    with pytest.raises(ConfigError):
        ActuatorLimits(friction_up_bits=300)


def test_time_ratio_of_the_thesis_loop():
    # issue 14: the thesis's PI settles the benchmark move in 10.8 s against 5.99 s (+80 %)
    from vsatctl.plant.time_optimal import time_ratio

    assert time_ratio(10.8, 1000, 4000, LIM) == pytest.approx(10.8 / 5.992, rel=1e-3)
    assert np.isnan(time_ratio(1.0, 2000, 2000, LIM))
    assert np.isnan(time_ratio(float("nan"), 1000, 4000, LIM))
    r = time_ratio([6.0, 6.0], [1000, 4000], [4000, 1000], LIM)
    assert r[1] > r[0]  # the down move has the lower bound
