"""Jerk-limited S-curve trajectory (issue 14 item 3)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vsatctl.control.scurve import (
    FIXED_POINT_BOUND_BITS,
    SCurveSpec,
    SCurveTrajectory,
    largest_speed,
    stop_units,
)
from vsatctl.errors import ConfigError

T = 0.01
TOL = 1e-6  # relative slack on the limits for floating-point round-off
# the jerk is a third difference (over T^3) of the mean of a window of N positions up to 8192
# BITS: a worst-case round-off of 8 (N + 1) ulps of 8192 / T^3 -- 2.2e-3 BITS/s^3 at N = 150,
# T = 0.01 s (hypothesis found 1.34e-5 at N = 8, and 1.19e-4 at N = 150 over a 96-s move)
def _jerk_roundoff(spec) -> float:
    n = spec.window(T)
    return 8.0 * (n + 1) * np.finfo(float).eps * 8192.0 / T**3


def _limits_hold(smp, spec, q=0.0):
    v, a = spec.vmax_bits_s + q, spec.accel_bits_s2 + q
    jerk = np.diff(smp.acceleration_bits_s2) / T
    assert np.abs(smp.velocity_bits_s).max() <= v * (1 + TOL)
    assert np.abs(smp.acceleration_bits_s2).max() <= a * (1 + TOL)
    assert np.abs(jerk).max() <= spec.jerk_bits_s3 * (1 + TOL) + _jerk_roundoff(spec) + (
        q / T if q else 0.0
    )


def test_long_move_duration_is_the_time_optimal_s_curve_in_whole_periods():
    # D/V + V/A + A/J = 3000/350 + 1 + 0.1 = 9.671 s (reaches V and A)
    tr = SCurveTrajectory(SCurveSpec(350, 350, 3500))
    assert tr.duration_s(1000, 4000) == pytest.approx(3000 / 350 + 1 + 0.1, abs=2 * T)


@settings(max_examples=150, deadline=None)
@given(
    st.floats(20, 600), st.floats(20, 600), st.floats(0.02, 1.5),
    st.floats(0, 8000), st.floats(-4000, 4000).filter(lambda d: abs(d) > 1e-3),
)  # fmt: skip
def test_never_exceeds_v_a_j_arrives_exactly_and_is_monotone(v, a, tj, start, dist):
    spec = SCurveSpec(v, a, a / tj)
    tr = SCurveTrajectory(spec)
    smp = tr.sample(start, start + dist, max_time_s=abs(dist) / v + v / a + tj + 5)
    assert smp.position_bits[-1] == start + dist  # exact arrival
    assert tr.done
    steps = np.diff(smp.position_bits) * np.sign(dist)
    assert steps.min() >= -1e-9  # monotone
    _limits_hold(smp, spec)


def test_short_moves_reach_neither_vmax_nor_amax():
    spec = SCurveSpec(350, 350, 3500)
    smp = SCurveTrajectory(spec).sample(2000, 2003)
    assert smp.position_bits[-1] == 2003
    assert np.abs(smp.velocity_bits_s).max() < 350 * 0.2
    assert np.abs(smp.acceleration_bits_s2).max() < 350
    _limits_hold(smp, spec)


def test_both_directions_are_mirror_images():
    tr = SCurveTrajectory(SCurveSpec(300, 200, 1000))
    up = tr.sample(1000, 2500).position_bits - 1000
    down = 2500 - tr.sample(2500, 1000).position_bits
    assert np.allclose(up, down, atol=1e-9)


def test_retarget_mid_move_keeps_the_limits_and_arrives():
    spec = SCurveSpec(350, 350, 3500)
    tr = SCurveTrajectory(spec)
    tr.reset(1000, 4000)
    p, v, a = [], [], []
    for k in range(3000):
        if k == 300:
            tr.retarget(1500)  # reverse while cruising up
        p.append(tr.step())
        v.append(tr.velocity)
        a.append(tr.acceleration)
    assert p[-1] == 1500
    assert max(map(abs, v)) <= 350 * (1 + TOL)
    assert max(map(abs, a)) <= 350 * (1 + TOL)
    assert np.abs(np.diff(a) / T).max() <= 3500 * (1 + TOL)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 8000), st.integers(-3000, 3000).filter(lambda d: d != 0))
def test_fixed_point_within_its_bound_of_the_float_form(start, dist):
    spec = dict(vmax_bits_s=350, accel_bits_s2=350, jerk_bits_s3=3500)
    fl = SCurveTrajectory(SCurveSpec(**spec)).sample(start, start + dist)
    fx = SCurveTrajectory(SCurveSpec(**spec, fixed_point=True)).sample(start, start + dist)
    assert len(fl.time_s) == len(fx.time_s)  # V, A exact in 0.01: same generator
    assert np.abs(fx.position_bits - fl.position_bits).max() <= FIXED_POINT_BOUND_BITS + 1e-9
    assert np.allclose(fx.position_bits * 100, np.round(fx.position_bits * 100), atol=1e-6)
    assert fx.position_bits[-1] == start + dist


@settings(max_examples=60, deadline=None)
@given(
    st.floats(20, 600), st.floats(20, 600), st.floats(0.02, 1.0),
    st.integers(0, 8000), st.integers(-3000, 3000).filter(lambda d: d != 0),
)  # fmt: skip
def test_fixed_point_runs_on_whole_numbers_within_the_limits(v, a, tj, start, dist):
    spec = SCurveSpec(v, a, a / tj, fixed_point=True)
    tr = SCurveTrajectory(spec)
    tr.reset(start, start + dist)
    for _ in range(int((abs(dist) / v + v / a + tj + 5) / T)):
        tr.step()
        assert tr._s[0] == round(tr._s[0]) and tr._s[1] == round(tr._s[1])  # 1e-4 BIT, 0.01 BIT/s
        if tr.done:
            break
    smp = tr.sample(start, start + dist, max_time_s=abs(dist) / v + v / a + tj + 5)
    assert smp.position_bits[-1] == start + dist
    assert np.diff(smp.position_bits * np.sign(dist)).min() >= 0
    # v and a are handed over on the feed-forward's grid 1/R^2 = 1e-4 BIT/s (/s^2): each within
    # half a step of the exact average's, so the jerk of the rounded a within 1e-4 / T
    _limits_hold(smp, spec, q=1e-4)


def _brute_largest(lo, hi, periods, lim, at):
    best = lo
    for v in range(lo, hi + 1):
        if periods * v + stop_units(v, at) <= lim:
            best = v
    return best


@settings(max_examples=400, deadline=None)
@given(st.integers(0, 3000), st.integers(0, 3000), st.integers(1, 60), st.integers(0, 10**6),
       st.integers(1, 400))  # fmt: skip
def test_closed_form_largest_speed_equals_the_search(lo, span, periods, lim, at):
    """The fixed point's closed form (integer square root, +-1 correction, one division)
    finds the largest whole speed with periods v + E(v) <= lim, as a search over every speed
    does."""
    hi = lo + span
    assert largest_speed(lo, hi, periods, lim, at) == _brute_largest(lo, hi, periods, lim, at)


def _rdiv(num: int, den: int) -> int:
    m = (2 * abs(num) + den) // (2 * den)
    return m if num >= 0 else -m


@pytest.mark.parametrize("dt_s", [0.01, 0.02, 0.04, 0.005, 1 / 30])
@pytest.mark.parametrize(
    "spec",
    [SCurveSpec(500, 2000, 8000, True, 460), SCurveSpec(350, 350, 3500, True),
     SCurveSpec(123, 457, 3001, True)],
)  # fmt: skip
def test_fixed_point_is_integer_arithmetic_at_any_rate(spec, dt_s):
    """Positions, speeds and the window sum are whole numbers; the reference is the window
    sum / (100 N) rounded half away (0.01 BIT); v and a are the exact rationals dS R^3/(1e4 N)
    and ddS R^4/(1e4 N) rounded half away on the grid 1/R^2 (an exact-integer oracle from the
    window sums); the move arrives exactly, monotone, within the limits."""
    tr = SCurveTrajectory(spec, dt_s)
    rate, n = round(1 / dt_s), tr.window
    for start, target in ((1000, 4000), (4000, 1000), (2000, 2100), (3000, 2999)):
        tr.reset(start, target)
        sums = [int(tr._s[4])] * 2
        out, vel, acc = [], [], []
        for _ in range(int((abs(target - start) / 100 + 15) / dt_s)):
            p = tr.step()
            s = tr._s
            assert s[0] == int(s[0]) and s[1] == int(s[1]) and s[4] == int(s[4])
            total = int(s[4])
            assert total == sum(int(x) for x in s[16 : 16 + n])
            ref = _rdiv(total, 100 * n) if not tr.done else _rdiv(int(s[6]), 100)
            assert p == ref / 100
            ds, dds = total - sums[-1], total - 2 * sums[-1] + sums[-2]
            r2 = rate * rate
            assert round(tr.velocity * r2) == _rdiv(ds * rate * r2, 10_000 * n)
            assert round(tr.acceleration * r2) == _rdiv(dds * r2 * r2, 10_000 * n)
            assert abs(tr.velocity * r2 - round(tr.velocity * r2)) < 1e-6  # on the grid
            sums.append(total)
            out.append(p)
            vel.append(abs(tr.velocity))
            acc.append(abs(tr.acceleration))
            if tr.done:
                break
        assert tr.done and out[-1] == target
        assert np.diff(np.array(out) * np.sign(target - start)).min() >= 0
        if 100 % rate == 0:  # a period's step 100 v / R is exact (the firmware's rates)
            # the limits: v, a on the grid 1/R^2, half a step each beyond the exact mean's
            assert max(vel) <= max(spec.vmax_bits_s, spec.vmax_down) + 0.5 / rate**2
            assert max(acc) <= spec.accel_bits_s2 + 0.5 / rate**2
        # else the steps are rounded to 1e-4 BIT and the stopping distances planned without
        # that rounding: it arrives exactly and monotone, but a few % over A on the last step
        # (measured 353.4 for A = 350 at 200 Hz); the firmware refuses such rates


def test_too_low_a_jerk_and_bad_limits_are_errors():
    with pytest.raises(ConfigError, match="jerk must be >="):
        SCurveTrajectory(SCurveSpec(350, 350, 1.0))
    with pytest.raises(ConfigError):
        SCurveSpec(vmax_bits_s=-1)


def test_faster_down_than_up_when_asked():
    spec = SCurveSpec(500, 2000, 20000, vmax_down_bits_s=530)
    tr = SCurveTrajectory(spec)
    up, down = tr.sample(1000, 4000), tr.sample(4000, 1000)
    assert np.abs(up.velocity_bits_s).max() == pytest.approx(500)
    assert np.abs(down.velocity_bits_s).max() == pytest.approx(530)
    assert down.position_bits[-1] == 1000 and len(down.time_s) < len(up.time_s)
