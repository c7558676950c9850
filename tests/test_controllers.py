"""Discrete controllers and filters against hand-computed difference equations (SPEC 6)."""

import math
from fractions import Fraction

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vsatctl.control import (
    ControllerSpec,
    LowPassFilter,
    NotchFilter,
    PController,
    PIController,
    PIDController,
    build_controller,
    lowpass_coefficients,
    notch_coefficients,
    pi_gains_from_zero,
    pid_gains_from_zeros,
)
from vsatctl.control.pid import LeadController, pid_zeros_from_gains
from vsatctl.errors import ConfigError

T = 0.01


def test_pi_difference_equation_by_hand():
    # SPEC 6: x(k+1) = x(k) + e(k); u(k) = Kp e(k) + Ki T (e(k) + x(k)).  Kp 2.4, Ki 5.
    pi = PIController(2.4, 5.0, T)
    errors = [10.0, 8.0, -3.0, 0.0]
    # by hand: x = 0, 10, 18, 15
    expected = [
        2.4 * 10 + 0.05 * (10 + 0),
        2.4 * 8 + 0.05 * (8 + 10),
        2.4 * -3 + 0.05 * (-3 + 18),
        0.0 + 0.05 * (0 + 15),
    ]
    got = [pi.step(e) for e in errors]
    assert got == pytest.approx(expected, abs=1e-12)
    assert pi.acc == pytest.approx(15.0)


def test_pi_accumulated_error_limit_clamps_both_ways():
    pi = PIController(1.0, 1.0, T, acc_limit=700)
    for _ in range(100):
        pi.step(20.0)
    assert pi.acc == 700
    for _ in range(200):
        pi.step(-20.0)
    assert pi.acc == -700


def test_pid_difference_equation_by_hand():
    # Appendix B eq. A2.7: u = Kp e + Kd (e/T - xD) + Ki T (e + xI); xD(k+1) = e/T.
    pid = PIDController(2.0, 3.0, 0.25, T)
    e = [4.0, 6.0, 5.0]
    u0 = 2 * 4 + 0.25 * (4 / T - 0) + 0.03 * (4 + 0)
    u1 = 2 * 6 + 0.25 * (6 / T - 4 / T) + 0.03 * (6 + 4)
    u2 = 2 * 5 + 0.25 * (5 / T - 6 / T) + 0.03 * (5 + 10)
    assert [pid.step(v) for v in e] == pytest.approx([u0, u1, u2], abs=1e-9)


def test_pid_with_lowpass_filters_the_differentiated_error():
    pid = PIDController(0.0, 0.0, 1.0, T, lpf=(82.0, 0.7))
    b, a = lowpass_coefficients(82.0, 0.7, T)
    d = [1 / T, 0.0, 0.0]  # differentiated error of a unit step in e
    y1 = b[0] * d[0]
    y2 = b[0] * d[1] - a[1] * y1
    y3 = b[0] * d[2] - a[1] * y2 - a[2] * y1
    got = [pid.step(1.0) for _ in range(3)]
    assert got == pytest.approx([y1, y2, y3], rel=1e-12)


def test_p_and_lead_by_hand():
    assert PController(1.5, T).step(10) == 15
    # backward Euler of 300 (s + 20)/(s + 300): u(k) = [360 e(k) - 300 e(k-1) + u(k-1)] / 4
    lead = LeadController(300, 20, 300, T)
    u0 = lead.step(1.0)
    u1 = lead.step(1.0)
    assert u0 == pytest.approx(90.0)
    assert u1 == pytest.approx((360 - 300 + 90) / 4)


def test_lead_on_a_3000_bit_step_asks_about_1000_times_the_hardware():
    # SPEC 6: on a 3000-BITS step the lead asks for ~300 000 bits (1000x the 255 available);
    # its high-frequency gain K = 300 times 3000 BITS is 900 000 continuous, 270 000 discrete.
    lead = LeadController(300, 20, 300, T)
    assert lead.step(3000.0) == pytest.approx(270000, rel=1e-9)


def test_notch_coefficients_match_spec_6():
    # SPEC 6 (to the 4 decimals printed): 0.7233 r - 1.4 r1 + 0.6944 r2 + 1.6667 y1 - 0.6944 y2.
    b, a = notch_coefficients(16, 0.05, 20, 20, 0.01)
    assert b == pytest.approx([0.7233, -1.4, 0.6944], abs=5e-5)
    assert a == pytest.approx([1.0, -1.6667, 0.6944], abs=5e-5)


def test_lowpass_coefficients_match_spec_6():
    # SPEC 6: 6724/(s^2 + 114.8 s + 6724); y = 0.2384 r + 1.1162 y1 - 0.3546 y2 (4 decimals).
    b, a = lowpass_coefficients(82, 0.7, 0.01)
    assert b[0] == pytest.approx(0.2384, abs=5e-5)
    assert a == pytest.approx([1.0, -1.1162, 0.3546], abs=5e-5)
    tf = LowPassFilter(82, 0.7, 0.01).continuous_tf()
    assert tf.den[0][0] == pytest.approx([1.0, 114.8, 6724.0])


def test_notch_difference_equation_runs_as_printed():
    nf = NotchFilter(16, 0.05, 20, 20, T)
    b, a = nf.b, nf.a
    r = [1.0, 0.5, -0.25, 0.0]
    y, hist_r, hist_y = [], [0.0, 0.0], [0.0, 0.0]
    for v in r:
        out = b[0] * v + b[1] * hist_r[0] + b[2] * hist_r[1] - a[1] * hist_y[0] - a[2] * hist_y[1]
        hist_r, hist_y = [v, hist_r[0]], [out, hist_y[0]]
        y.append(out)
    assert [nf.step(v) for v in r] == pytest.approx(y, abs=1e-12)


def test_notch_dc_gain_is_wn2_over_n1n2_and_it_notches_16_rad_s():
    # G(0) = wn^2 / (n1 n2) = 256 / 400 = 0.64; backward Euler keeps the DC gain exactly.
    nf = NotchFilter(16, 0.05, 20, 20, T)
    assert nf.dc_gain() == pytest.approx(0.64, abs=1e-12)
    # Continuous: |G(j16)| = 2 zeta wn 16 / |j16 + 20|^2 = 0.039.  Backward Euler at T = 0.01 s
    # keeps the notch at 15.8 rad/s (within 0.5 rad/s) but only 0.094 deep (-16.7 dB below DC).
    assert abs(control.evalfr(nf.continuous_tf(), 16j)) == pytest.approx(0.039, abs=5e-4)
    w = np.linspace(5, 30, 2501)
    mag = np.abs([control.evalfr(nf.discrete_tf(), np.exp(1j * x * T)) for x in w])
    assert w[mag.argmin()] == pytest.approx(16.0, abs=0.5)
    assert mag.min() / nf.dc_gain() < 0.16


def test_discrete_tf_matches_the_difference_equation():
    rng = np.random.default_rng(1)
    e = rng.normal(size=200)
    for spec in (
        ControllerSpec("pi"),
        ControllerSpec("pid"),
        ControllerSpec("pid-lpf"),
        ControllerSpec("pi-notch"),
        ControllerSpec("lead"),
        ControllerSpec("p"),
    ):
        c = build_controller(spec, T)
        u = np.array([c.step(v) for v in e])
        _, y = control.forced_response(c.discrete_tf(), T=np.arange(200) * T, U=e)
        assert np.max(np.abs(y - u)) < 1e-6 * max(1.0, np.max(np.abs(u))), spec.kind


def test_fixed_point_pi_is_the_exact_x100_equation_rounded_half_away():
    # The firmware computes u = (240 e + 5 (e + x)) / 100 in integers (Kp 2.4 and Ki T 0.05 are
    # exact at x100) and rounds halves away from zero.  Re-derived for the exact fixed point:
    # the earlier float evaluation gave -245.49999999999997 for the exact -245.5 (which the
    # firmware rounds to -246), so the reference is now the exact rational, not the float.
    f, q = PIController(2.4, 5, T), PIController(2.4, 5, T, fixed_point=True)
    rng = np.random.default_rng(0)
    acc, halves = 0, 0
    for e in rng.integers(-300, 300, 500).tolist():
        exact = Fraction(240 * e + 5 * (e + acc), 100)
        acc += e
        uf, uq = f.step(float(e)), q.step(float(e))
        away = math.floor(abs(exact) + Fraction(1, 2))
        assert uq == math.copysign(away, exact) and abs(uq - exact) <= Fraction(1, 2)
        assert abs(uf - float(exact)) < 1e-9  # the float mode: the same equation, unrounded
        halves += exact.denominator == 2
    assert halves > 0  # exact halves occur on whole counts (and are rounded away from zero)


@settings(max_examples=80, deadline=None)
@given(
    errors=st.lists(st.integers(-8191 * 10_000, 8191 * 10_000), min_size=1, max_size=60),
    kp=st.integers(1, 3000),
    kit=st.integers(0, 500),
    kd=st.integers(0, 200),
)
def test_fixed_point_pid_equals_exact_integer_arithmetic(errors, kp, kit, kd):
    # errors on the firmware's grid (1/10 000 count at 100 Hz), gains x100: every output is
    # the exact quotient rounded half away from zero (no binary-float misrounding)
    c = PIDController(kp / 100, kit / 100 / T, kd / 100, T, fixed_point=True)
    acc = xd = 0
    for eq in errors:
        d = eq * 100 - xd
        exact = Fraction(kp * eq + kd * d + kit * (eq + acc), 100 * 10_000)
        away = math.floor(abs(exact) + Fraction(1, 2))
        assert c.step(eq / 10_000) == math.copysign(away, exact)
        xd, acc = eq * 100, acc + eq


def test_fixed_point_trapezoid_is_on_the_integer_grid():
    # V 350 BITS/s = 35 000 q per period, A = D = 350 q per period^2 at 100 Hz (q = 1e-4
    # count): every position is a whole number of q; the float mode's 3935.4499999999998
    # (exact 3935.45) is 39 354 500 q in fixed point
    from vsatctl.control import TrajectorySpec, TrapezoidTrajectory

    spec = TrajectorySpec(350.0, 350.0)
    p = TrapezoidTrajectory(spec, T, fixed_point=True).sample(1000, 4000).position_bits
    whole_q = np.rint(p * 10_000)
    assert np.array_equal(p, whole_q / 10_000) and p[-1] == 4000.0  # n q, as a float n / 1e4
    assert 39_354_500 in whole_q.astype(np.int64)
    pf = TrapezoidTrajectory(spec, T).sample(1000, 4000).position_bits
    assert np.max(np.abs(pf - p[: len(pf)])) < 1e-6  # the same trapezoid


def test_fixed_point_notch_quantises_its_coefficients_and_loses_dc_gain():
    # x100 coefficients: 0.72, -1.40, 0.69 / 1, -1.67, 0.69 -> DC gain 0.01/0.02 = 0.5 instead
    # of 0.64: the measurable cost of the firmware's resolution on a notch this close to z = 1.
    q = NotchFilter(16, 0.05, 20, 20, T, fixed_point=True)
    assert list(q.b) == pytest.approx([0.72, -1.40, 0.69])
    assert q.dc_gain() == pytest.approx(0.5, abs=1e-9)


def test_gain_helpers_round_trip():
    assert pi_gains_from_zero(5.0, 5.0) == (5.0, 25.0)  # thesis 4.2: zero at -5
    # Appendix B case 1: zeros -5 and -25 with Kd 1 -> Kp 30, Ki 125.
    kp, ki, kd = pid_gains_from_zeros(5, 25, 1.0)
    assert (kp, ki, kd) == (30, 125, 1.0)
    z = sorted(v.real for v in pid_zeros_from_gains(kp, ki, kd))
    assert z == pytest.approx([-25, -5])


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"kind": "pi", "kp": -1}, "kp must be a finite number >= 0"),
        ({"kind": "pi", "ki": math.nan}, "ki must be"),
        ({"kind": "banana"}, "controller must be one of"),
        ({"kind": "pi", "kp": 0, "ki": 0}, "never move"),
        ({"kind": "pi", "acc_limit": 0.0}, "acc_limit must be > 0"),
        ({"kind": "lead", "lead": (300, -20, 300)}, "lead K,Z,P"),
        ({"kind": "pi-notch", "notch": (16, 1.5)}, "notch WN,ZETA"),
        ({"kind": "pid-lpf", "lpf": (0, 0.7)}, "lpf WC,ZETA"),
    ],
)
def test_impossible_controller_specs_are_refused(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        ControllerSpec(**kwargs)


def test_reprs_read_well():
    assert repr(PIController(2.4, 5, T, acc_limit=2500)) == (
        "<PIController kp=2.4 ki=5 T=0.01 s acc_limit=2500>"
    )


def test_a_filter_given_to_its_base_controller_is_an_error_naming_the_filtered_kind():
    # issue 19: no silent switch from pi to pi-notch or pid to pid-lpf
    with pytest.raises(ConfigError, match="lpf needs the pid-lpf controller"):
        ControllerSpec("pid", lpf=(82, 0.7))
    with pytest.raises(ConfigError, match="notch needs the pi-notch controller"):
        ControllerSpec("pi", notch=(16, 0.05))
    with pytest.raises(ConfigError, match="notch-poles needs the pi-notch controller"):
        ControllerSpec("pi", notch_poles=(20, 20))
    assert ControllerSpec("pid-lpf", lpf=(82, 0.7)).kind == "pid-lpf"
    assert ControllerSpec("notch").label() == "NOTCH wn=16 zeta=0.05 poles=20,20"


@pytest.mark.parametrize("kwargs, message", [
    ({"kind": "p", "ki": 2.0}, "ki does not apply to a p controller"),
    ({"kind": "lead", "kp": 2.0}, "kp does not apply to a lead controller"),
    ({"kind": "pi", "kd": 0.1}, "kd does not apply to a pi controller"),
    ({"kind": "pi", "lead": (1, 2, 3)}, "lead does not apply"),
])
def test_settings_a_controller_does_not_use_are_refused(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        ControllerSpec(**kwargs)


def test_filters_above_nyquist_are_refused_at_the_real_period():
    with pytest.raises(ConfigError, match="Nyquist"):
        build_controller(ControllerSpec("pi-notch", notch=(400.0, 0.05)), 0.01)
    build_controller(ControllerSpec("pi-notch", notch=(400.0, 0.05)), 0.001)  # fine at 1 kHz


def test_discretising_an_improper_pid_is_a_clear_error():
    from vsatctl.control.pid import discretize

    with pytest.raises(ConfigError, match="improper"):
        discretize(PIDController(2, 3, 0.25, T).continuous_tf(), T, "tustin")


def test_fixed_point_gains_that_could_overflow_64_bits_are_refused():
    # Kd 1e6 -> 10^8 x scale, times a derivative of 2 x 2^16 counts x 10^4 q x 100 Hz: ~1e19,
    # beyond the 2^62 headroom of the firmware's (and the blocks') 64-bit integers
    from vsatctl.control.pid import kernel_columns

    with pytest.raises(ConfigError, match="too large for the firmware's 64-bit fixed point"):
        kernel_columns(ControllerSpec("pid", kp=1.0, ki=1.0, kd=1e6, fixed_point=True), T)
    assert kernel_columns(ControllerSpec("pid", kp=1.0, ki=1.0, kd=1e6), T)["kd"] == 1e6
    assert kernel_columns(ControllerSpec("pid", kd=100.0, fixed_point=True), T)["kd"] == 100.0
