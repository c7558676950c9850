"""Plant models (SPEC 5): transfer functions, linearised coefficients, open-loop roots."""

import control
import numpy as np
import pytest

from vsatctl.errors import ConfigError
from vsatctl.plant import AxisParams, Disturbances, HardwareEffects, make_plant, wind_force_n
from vsatctl.plant.base import Stiction


def advance_body(x, v, mass, damping, force, dt, st):
    return st.advance(x, v, mass, damping, force, dt)


def test_actuator_plant_is_30_over_s_s_plus_20(profile):
    # SPEC 5.1: c a / (s (s + a)) with c = 1.5, a = 20 identified (the LTI design plant)
    tf = make_plant("actuator", profile).transfer_function()
    assert tf.num[0][0] == pytest.approx([30.0])
    assert tf.den[0][0] == pytest.approx([1.0, 20.0, 0.0])


def test_physical_constants_give_the_same_actuator_within_0_2_percent(profile):
    # SPEC 5.1: c a = KM Kamp Kin Kpot / (Rm Jeq) ~ 30; the model's N/bit vs the electrical 8.13.
    p = AxisParams.from_profile(profile)
    assert p.newtons_per_bit == pytest.approx(8.13, rel=0.002)
    assert p.model_gain_ca == pytest.approx(30.0, rel=1e-12)  # the identified model
    # the simulated circuit and mass: KM Kamp Kin Kpot / (Rm Jeq), within 0.2 % of it
    assert p.physical_gain_ca == pytest.approx(30.0, rel=0.002)
    assert p.physical_gain_ca == pytest.approx(556.0 * 0.0468 * 40315.0 / (3.2 * 10945.0),
                                               rel=1e-4)  # fmt: skip
    assert p.physical_pole_a == pytest.approx(20.0, rel=1e-12)


def test_actuator_state_space_matches_its_transfer_function(profile):
    pl = make_plant("actuator", profile)
    tf2 = control.ss2tf(pl.state_space())
    w = np.logspace(-1, 3, 20)
    assert np.allclose(tf2(1j * w), pl.transfer_function()(1j * w), rtol=1e-9)


def test_linearized_coefficients_match_spec_5_2(profile):
    # SPEC 5.2: k ~ 72.74 m^-2, g/(L1 A1) ~ 83.95 s^-2, g k ~ 713.85 (printed to 2 decimals;
    # tolerance 0.1 %, the SPEC rounds g).
    c = make_plant("linearized", profile).coefficients()
    assert c.k_per_m2 == pytest.approx(72.74, rel=1e-3)
    assert c.g_over_l1a1_per_s2 == pytest.approx(83.95, rel=1e-3)
    assert c.gk_per_s2_m == pytest.approx(713.85, rel=1e-3)
    assert c.k3_n_per_m < 0  # SPEC 5.2: negative stiffness with the table's Mm, Ra


def test_linearized_model_reports_its_unstable_open_loop_root(profile):
    poles = make_plant("linearized", profile).open_loop_poles()
    assert np.max(poles.real) > 0  # the model reports it, it does not hide it
    # K3 / K2 with SPEC 5.2's K3 = 83.95 * 9 - 713.85 * 36 * 0.14 = -2842 N/m and
    # K2 = 218900 + 72.74 * 15.32 = 220015 N s/m: s ~ +2842 / 220015 = +0.0129 1/s (the K1 s^2
    # term shifts it by < 1e-6; tolerance 5e-4 covers the SPEC's rounded coefficients).
    assert np.max(poles.real) == pytest.approx(0.0129, abs=5e-4)


def test_flexible_open_loop_numerator_is_the_thesis_one(profile):
    # SPEC 5.4: G(s) = (30 s^2 + 12.77 s + 7680) / (s (s^3 + 20 s^2 + 264.3 s + 5011)) with the
    # at-rest damping 0.0133.  Numerator to the printed 4 digits; the denominator is the exact
    # two-mass one, (s^3 + 20.43 s^2 + 265.4 s + 5120): the thesis's 20 / 264.3 / 5011 differ by
    # up to 2 %, see the analysis tables.
    pl = make_plant("flexible", profile)
    tf = control.ss2tf(pl.state_space(zeta=0.0133))
    num = np.trim_zeros(np.where(np.abs(tf.num[0][0]) < 1e-6, 0, tf.num[0][0]), "f")
    assert num == pytest.approx([30.0, 12.77, 7680.0], rel=2e-3)
    den = tf.den[0][0]
    assert den[:4] == pytest.approx([1.0, 20.43, 265.4, 5120.0], rel=2e-3)
    assert abs(den[4]) < 1e-6  # the integrator


def test_flexible_closed_loop_has_the_lightly_damped_pair_near_16_rad_s(profile):
    # SPEC 5.4: closed loop ~ (s + 1.6)(s + 18.4)(s + 0.2 +/- j16).
    pl = make_plant("flexible", profile)
    cl = control.feedback(control.ss2tf(pl.state_space(zeta=0.0133)), 1).poles()
    reals = sorted(p.real for p in cl if abs(p.imag) < 1e-6)
    assert reals == pytest.approx([-18.4, -1.6], abs=0.1)
    pair = [p for p in cl if p.imag > 1]
    assert pair[0].imag == pytest.approx(16.0, abs=0.1)
    assert pair[0].real == pytest.approx(-0.2, abs=0.05)


def test_unknown_plant_is_refused(profile):
    with pytest.raises(ConfigError, match="plant must be one of"):
        make_plant("rigid", profile)


def test_wind_force_formula(profile):
    # SPEC 5: F_w = 1/2 rho V^2 c_d A = 0.5 * 1.225 * 1.28 * 1.5 * V^2: 7 m/s -> 57.6 N, 15 m/s
    # -> 264.6 N (one wind model: plant.wind; the thesis's 1/2-less formula is not kept)
    assert wind_force_n(7.0, profile) == pytest.approx(57.62, abs=0.01)
    assert wind_force_n(15.0, profile) == pytest.approx(264.6, abs=0.05)


def test_stiction_holds_inside_the_band_and_breaks_away_outside():
    st = Stiction(244.0, -122.0, 115.0, 0.0)
    assert advance_body(0.1, 0.0, 10945, 218900, 200.0, 0.01, st) == (0.1, 0.0)
    assert advance_body(0.1, 0.0, 10945, 218900, -100.0, 0.01, st) == (0.1, 0.0)
    x, v = advance_body(0.1, 0.0, 10945, 218900, 300.0, 0.01, st)
    assert x > 0.1 and v > 0
    x, v = advance_body(0.1, 0.0, 10945, 218900, -130.0, 0.01, st)
    assert x < 0.1 and v < 0


def test_a_moving_body_stops_exactly_and_does_not_reverse_inside_the_band():
    st = Stiction(244.0, -122.0, 115.0, 0.0)
    x, v = advance_body(0.1, 0.002, 10945, 218900, 0.0, 1.0, st)
    assert v == 0.0
    # it coasted the exact distance of the exponential decay with coulomb braking
    assert 0.1 < x < 0.1 + 0.002 / 20


def test_exact_integration_matches_fine_euler():
    st = Stiction(0, 0, 0, 0)
    x, v = advance_body(0.0, 0.0, 10945, 218900, 1000.0, 0.5, st)
    xe, ve, h = 0.0, 0.0, 1e-5
    for _ in range(50000):
        ve += h * (1000.0 - 218900 * ve) / 10945
        xe += h * ve
    assert x == pytest.approx(xe, rel=1e-3) and v == pytest.approx(ve, rel=1e-3)


def test_end_stops_cannot_be_switched_off():
    with pytest.raises(ConfigError, match="never passes its lock"):
        HardwareEffects(end_stops=False)


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: Disturbances(load_kg=True), "load_kg must be within"),
        (lambda: HardwareEffects(stall_stop_s=True), "stall_stop_s must be within"),
        (lambda: HardwareEffects(correction=True), "correction must be within"),
    ],
)
def test_booleans_are_not_numbers(make, message):
    with pytest.raises(ConfigError, match=message):
        make()
