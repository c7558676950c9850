"""Trajectory feed-forward (issue 14 item 1)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vsatctl import load_profile
from vsatctl.control.feedforward import (
    FeedForward,
    FeedForwardSpec,
    feedforward_bits,
    fixed_point_bound,
)
from vsatctl.errors import ConfigError


def test_model_inverse_drives_the_actuator_model_along_the_trajectory():
    # c a / (s (s + a)): y'' + a y' = c a u, so u = v/c + acc/(c a) reproduces (v, acc)
    spec = FeedForwardSpec(1.0, 2.25, 20.0, 0.0, 0.0)
    v, acc = 350.0, -175.0
    u = FeedForward(spec).step(v, acc)
    assert -20.0 * v + 2.25 * 20.0 * u == pytest.approx(acc, rel=1e-12)


def test_profile_values_and_direction_of_the_dead_zone():
    spec = FeedForwardSpec.from_profile(load_profile(), correction=1.5)
    ff = FeedForward(spec)
    assert spec.c_bits_per_bit_s == pytest.approx(2.25)  # SPEC 2: c 1.5 x correction 1.5
    assert ff.step(350.0, 0.0) == pytest.approx(350 / 2.25 + 30)  # up: +30
    assert ff.step(-350.0, 0.0) == pytest.approx(-350 / 2.25 - 15)  # down: -15
    assert ff.step(0.0, 350.0) == pytest.approx(350 / 45 + 30)  # starting up
    assert ff.step(0.0, 0.0) == 0.0  # at rest: no push


def test_gain_zero_is_off_and_gain_scales():
    base = FeedForwardSpec()
    assert FeedForward(FeedForwardSpec(gain=0.0)).step(300, 100) == 0.0
    assert FeedForward(FeedForwardSpec(gain=0.5)).step(300, 100) == pytest.approx(
        0.5 * FeedForward(base).step(300, 100)
    )


@settings(max_examples=300, deadline=None)
@given(st.floats(-600, 600), st.floats(-2000, 2000), st.floats(0, 3), st.booleans())
def test_fixed_point_within_its_stated_bound_of_the_float_form(v, a, k, comp):
    fl = FeedForwardSpec(gain=k, deadzone_compensation=comp)
    fp = FeedForwardSpec(gain=k, deadzone_compensation=comp, fixed_point=True)
    uf, ux = FeedForward(fl).step(v, a), FeedForward(fp).step(v, a)
    assert ux == round(ux)  # an integer PWM value
    assert abs(ux - uf) <= fixed_point_bound(v, a, fp)


def test_vectorised_equals_scalar_calls():
    spec = FeedForwardSpec()
    v, a = np.linspace(-400, 400, 7), np.linspace(300, -300, 7)
    ff = FeedForward(spec)
    assert np.array_equal(
        feedforward_bits(v, a, spec), [ff.step(x, y) for x, y in zip(v, a, strict=True)]
    )


@pytest.mark.parametrize("kw", [{"gain": -1}, {"gain": float("nan")}, {"a_per_s": 0},
                                {"deadzone_down_bits": 5}])  # fmt: skip
def test_bad_settings_are_one_clear_error(kw):
    with pytest.raises(ConfigError):
        FeedForwardSpec(**kw)
