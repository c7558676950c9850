"""Anti-windup integrator update (issue 14 item 2)."""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vsatctl.control.antiwindup import AntiWindupPI, AntiWindupSpec, integrator_update
from vsatctl.control.pid import PIController
from vsatctl.errors import ConfigError

#: the blocks' fixed-point formats (scale, rate): floating point, and x100 at 100 Hz
FLOAT, FIXED = (0.0, 100.0), (100.0, 100.0)


def test_none_is_the_firmware_pi_while_unsaturated():
    ref, pi = PIController(2.4, 5.0), AntiWindupPI(2.4, 5.0, anti_windup=AntiWindupSpec("none"))
    for e in (10.0, 5.0, -3.0, 0.5, 20.0):
        assert pi.step(e) == ref.step(e)  # |u| < 255 here: same u and same accumulated error
        assert pi.acc == ref.acc


def test_clamp_sum_is_the_accumulated_error_limit():
    ref = PIController(2.4, 5.0, acc_limit=100.0)
    pi = AntiWindupPI(2.4, 5.0, anti_windup=AntiWindupSpec("clamp-sum", acc_limit=100.0))
    for e in [40.0] * 10:
        assert pi.step(e) == ref.step(e)
    assert pi.acc == 100.0


def test_conditional_freezes_while_saturated_in_the_error_direction():
    pi = AntiWindupPI(2.4, 5.0, anti_windup=AntiWindupSpec("conditional"))
    for _ in range(50):
        assert pi.step(3000.0) == 255.0
    assert pi.acc == 0.0  # saturated all along: nothing integrated
    pi.step(-3000.0)  # saturated the other way by the same error: frozen too
    assert pi.acc == 0.0
    # still saturated up, but the error now opposes the command: it integrates (unwinds)
    assert integrator_update(1000.0, -50.0, 400.0, 255.0, 2, 5100.0, 0.0, FLOAT) == 950.0


def test_integral_contribution_never_exceeds_the_input_limit():
    for mode in ("conditional", "back-calculation"):
        pi = AntiWindupPI(0.0, 5.0, anti_windup=AntiWindupSpec(mode))
        for _ in range(2000):
            pi.step(100.0)
        assert 0.05 * pi.acc <= 255.0 + 1e-9


def test_back_calculation_pulls_the_integral_back_by_the_excess():
    acc = integrator_update(100.0, 10.0, 400.0, 255.0, 3, math.inf, 0.5, FLOAT)
    assert acc == pytest.approx(100 + 10 + 0.5 * (255 - 400))


def test_windup_recovers_faster_than_without_anti_windup():
    # a long saturated approach, then the error reverses: how long until u leaves saturation
    def recovery(mode):
        pi = AntiWindupPI(2.4, 5.0, anti_windup=AntiWindupSpec(mode))
        for _ in range(500):
            pi.step(200.0)
        for k in range(5000):
            if pi.step(-5.0) < 255.0:
                return k
        return 5000

    assert recovery("conditional") < recovery("none") / 10


@settings(max_examples=300, deadline=None)
@given(
    st.sampled_from(["none", "conditional", "back-calculation"]),
    st.lists(st.integers(-3000, 3000), min_size=1, max_size=60),
)
def test_fixed_point_against_the_float_form(mode, errors):
    # fixed point: integer errors, coefficients to 0.01 -> u differs by <= 0.5 + the
    # quantisation of Ki T (0.05 exact here) and Kp (2.4 exact); integer accumulators equal
    spec = AntiWindupSpec(mode)
    fl = AntiWindupPI(2.4, 5.0, anti_windup=spec)
    fp = AntiWindupPI(2.4, 5.0, anti_windup=spec, fixed_point=True)
    for e in errors:
        uf, ux = fl.step(float(e)), fp.step(float(e))
        assert ux == round(ux)
        if mode != "back-calculation":
            assert abs(ux - uf) <= 1.0 + 1e-9  # two roundings (PI, then PI + u_ff)
            assert abs(fp.acc - fl.acc) <= 1e-9 or abs(uf) >= 254  # equal unless at the edge
        else:
            assert abs(fp.acc - round(fp.acc)) == 0.0


def test_bad_settings():
    with pytest.raises(ConfigError):
        AntiWindupSpec("wind")
    with pytest.raises(ConfigError):
        AntiWindupSpec("clamp-sum")
    with pytest.raises(ConfigError):
        AntiWindupSpec("conditional", acc_limit=10)
    with pytest.raises(ConfigError):
        AntiWindupSpec("back-calculation", kt_per_s=-1)


def test_clamp_sum_caps_the_integral_where_conditional_does_not():
    # issue 14: --acc-limit clamps the error sum, so the integral supplies at most Ki T limit
    # bits (5 bits with limit 100); the cruise needs ~185 bits, which conditional integration
    # (whose bound is on the integral itself, u_max) can hold
    clamp = AntiWindupPI(0.0, 5.0, anti_windup=AntiWindupSpec("clamp-sum", acc_limit=100.0))
    cond = AntiWindupPI(0.0, 5.0, anti_windup=AntiWindupSpec("conditional"))
    for _ in range(5000):
        clamp.step(1.0)
        cond.step(1.0)
    assert 0.05 * clamp.acc == pytest.approx(5.0)
    assert 0.05 * cond.acc >= 185.0


@settings(max_examples=300, deadline=None)
@given(st.integers(-5000, 5000), st.integers(-3000, 3000), st.integers(-3000, 3000))
def test_back_calculation_fixed_point_update_bound(acc, e, u):
    spec = AntiWindupSpec("back-calculation")
    fl = spec.parameters(2.4, 5.0, 0.01, 255.0)
    fx = spec.parameters(2.4, 5.0, 0.01, 255.0, fixed_point=True)
    sat = max(-255.0, min(255.0, float(u)))
    a = integrator_update(float(acc), float(e), float(u), sat, fl[0], math.inf, fl[2], FLOAT)
    b = integrator_update(float(acc), float(e), float(u), sat, fx[0], math.inf, fx[2], FIXED)
    assert b == round(b)
    assert abs(a - b) <= 0.5 + 0.005 * abs(sat - u) + 1e-9
