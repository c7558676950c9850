"""Filter design and gain helpers (vsatctl.analysis.filter_design) against SPEC 6, thesis
5.1-5.2 and Appendix B, cross-checked with python-control."""

import control
import numpy as np
import pytest

from vsatctl import ConfigError
from vsatctl.analysis import (
    design_lowpass,
    design_notch,
    filter_response,
    pi_from_gains,
    pi_from_zero,
    pid_from_gains,
    pid_from_zeros,
)
from vsatctl.control.pid import discretize

C4 = 5e-5  # SPEC 6 prints the coefficients to 4 decimals: half a unit


def test_notch_coefficients_match_spec_6():
    # SPEC 6 / eq. 5.9: y = 0.7233 r - 1.4 r1 + 0.6944 r2 + 1.6667 y1 - 0.6944 y2
    d = design_notch(16, 0.05, 20, 20, 0.01)
    assert d.b == pytest.approx((0.7233, -1.4, 0.6944), abs=C4)
    assert d.a == pytest.approx((1.0, -1.6667, 0.6944), abs=C4)
    assert d.a[0] == 1.0
    # eq. 5.9 as the thesis rounds it (1 decimal): 0.7, 1.4, 0.7, 1.7, 0.7
    assert np.abs(np.array(d.b + d.a[1:])) == pytest.approx([0.7, 1.4, 0.7, 1.7, 0.7], abs=0.05)
    assert d.continuous_num == pytest.approx((1.0, 1.6, 256.0))
    assert d.continuous_den == pytest.approx((1.0, 40.0, 400.0))


def test_lowpass_coefficients_match_spec_6():
    # SPEC 6 / eqs 5.11-5.12: 6724/(s^2 + 114.8 s + 6724); y = 0.2384 r + 1.1162 y1 - 0.3546 y2
    d = design_lowpass(82, 0.7, 0.01)
    assert d.continuous_num == pytest.approx((6724.0,))
    assert d.continuous_den == pytest.approx((1.0, 114.8, 6724.0), abs=1e-9)
    assert d.b[0] == pytest.approx(0.2384, abs=C4)
    assert -d.a[1] == pytest.approx(1.1162, abs=C4)
    assert d.a[2] == pytest.approx(0.3546, abs=C4)  # y = ... - 0.3546 y2
    assert d.dc_gain == pytest.approx(1.0)


@pytest.mark.parametrize(
    "design",
    [design_notch(16, 0.05, 20, 20, 0.01), design_notch(16, 0.05, 16, 30, 0.01),
     design_lowpass(82, 0.7, 0.01), design_lowpass(40, 1.0, 0.005)],
    ids=["notch 20/20", "notch 16/30", "lpf 82/0.7", "lpf 40/1 T5ms"],
)  # fmt: skip
def test_difference_equation_is_python_controls_backward_euler(design):
    # python-control sample_system(..., 'gbt', alpha=1) == s = (z - 1)/(T z)
    ref = discretize(design.continuous_tf(), design.dt_s, "backward_euler")
    num, den = ref.num[0][0], ref.den[0][0]
    num = np.concatenate([np.zeros(len(den) - len(num)), num]) / den[0]
    assert num == pytest.approx(design.b, abs=1e-12)
    assert den / den[0] == pytest.approx(design.a, abs=1e-12)


def test_notch_dc_gain_is_wn2_over_n1n2():
    # the notch (SPEC 6) has DC gain wn^2 / (n1 n2) = 256/400: -3.9 dB
    d = design_notch(16, 0.05, 20, 20, 0.01)
    assert d.dc_gain == pytest.approx(0.64)
    r = filter_response(d)
    k = np.argmin(np.abs(r.omega_rad_s - 16))
    assert 20 * np.log10(r.continuous_magnitude[k]) < -20  # the notch at 16 rad/s


def test_filter_to_dict_has_the_cli_contract():
    d = design_notch(16, 0.05, 20, None, 0.01).to_dict()
    assert {"b", "a", "continuous"} <= set(d) and set(d["continuous"]) == {"num", "den"}
    assert d["params"]["n2"] == 20  # n2 defaults to n1
    assert "0.7233 r" in d["difference_equation"]


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: design_notch(-16, 0.05, 20), "wn_rad_s must be > 0"),
        (lambda: design_notch(16, 1.5, 20), "zeta of a notch"),
        (lambda: design_notch(16, 0.05, 0), "n1 must be > 0"),
        (lambda: design_notch(400, 0.05, 20, 20, 0.01), "Nyquist"),
        (lambda: design_lowpass(82, 0.0), "zeta must be > 0"),
        (lambda: design_lowpass(82, 0.7, 0.0), "T must be > 0"),
        (lambda: design_lowpass("x", 0.7), "must be a number"),
    ],
)
def test_bad_filter_parameters(call, message):
    with pytest.raises(ConfigError, match=message):
        call()


# (zero a1, Kp, Ki) -- thesis Table 4-1: the PI zero is Ki/Kp
@pytest.mark.parametrize("a1, kp, ki", [(5.0, 5.0, 25.0), (1.0 / 0.29, 1.45, 5.0), (2.0, 2.5, 5.0)])
def test_pi_gains_from_zero_and_back(a1, kp, ki):
    g = pi_from_zero(a1, kp)
    assert (g.kp, g.ki) == pytest.approx((kp, ki), rel=1e-9)
    back = pi_from_gains(kp, ki)
    assert back.zero_a1 == pytest.approx(a1)
    z = control.zeros(control.tf([g.kp, g.ki], [1, 0]))
    assert z[0].real == pytest.approx(-a1)


# Appendix B: zeros with Kd 1 -> (Kp, Ki)
@pytest.mark.parametrize(
    "z1, z2, kp, ki", [(5, 25, 30, 125), (25, 35, 60, 875), (2, 3, 5, 6)],
    ids=["App B case 1", "App B case 2", "App B case 3"],
)  # fmt: skip
def test_pid_gains_from_zeros_appendix_b(z1, z2, kp, ki):
    g = pid_from_zeros(z1, z2, 1.0)
    assert (g.kp, g.ki, g.kd) == (kp, ki, 1.0)  # exact: integers in the thesis
    back = pid_from_gains(g.kp, g.ki, g.kd)
    assert sorted(z.real for z in back.zeros) == pytest.approx(sorted([-z1, -z2]))
    # python-control agrees on the zeros of Kd s^2 + Kp s + Ki
    pidtf = control.tf([g.kd, g.kp, g.ki], [1, 0])
    assert sorted(control.zeros(pidtf).real) == pytest.approx(sorted([-z1, -z2]))


def test_gain_helper_errors_name_the_sign_convention():
    with pytest.raises(ConfigError, match="s = -5"):
        pi_from_zero(-5, 1.0)
    with pytest.raises(ConfigError, match="kp must be > 0"):
        pi_from_zero(5, 0)
    with pytest.raises(ConfigError, match="kd must be > 0"):
        pid_from_zeros(5, 25, -1)


def test_gains_make_controller_specs():
    spec = pid_from_zeros(2, 3, 1.0).spec()
    assert (spec.kind, spec.kp, spec.ki, spec.kd) == ("pid", 5.0, 6.0, 1.0)
    assert pi_from_zero(2.0, 2.5).spec().ki == 5.0
