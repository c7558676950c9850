"""Rigid-body dynamics by Lagrange in the stroke (plant/lagrange.py, SPEC 5.3, issue 13)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from _potential import potential_energy_j
from vsatctl import linkage_math as lm
from vsatctl.errors import ConfigError, OutOfRangeError
from vsatctl.plant import lagrange as L
from vsatctl.plant import make_plant
from vsatctl.plant.lagrange import NonlinearDynamics

BITS_PER_M = 1024 * 100 / 2.54  # SPEC 4


@pytest.fixture(scope="module")
def dyn(profile):
    return NonlinearDynamics(profile)


@pytest.fixture(scope="module")
def thesis(profile):
    return NonlinearDynamics(profile, moment_arm="thesis-eq-3.18")


# --- kinematic derivatives ---------------------------------------------------------------------
@settings(max_examples=60, deadline=None)
@given(st.floats(0.0005, 0.199))
def test_crank_derivatives_equal_numerical_derivatives_of_the_forward_kinematics(dyn, x):
    # theta1' = 1/(L1 sin(theta1 - thetaA)) and theta1'' against central differences of
    # linkage_math's crank angle (steps 1e-7 m for the slope, 1e-5 m for the curvature: their
    # truncation stays below the tolerances up to 2.7 mm from the lock).
    g = dyn.linkage.geometry

    def th(x):
        return float(lm.crank_angle_rad(g, x))

    h1, h2 = 1e-7, 1e-5
    d1 = (th(x + h1) - th(x - h1)) / (2 * h1)
    d2 = (th(x + h2) - 2 * th(x) + th(x - h2)) / h2**2
    assert dyn.crank_rate_per_stroke_rad_per_m(x) == pytest.approx(d1, rel=1e-6)
    # where theta1'' crosses zero the difference quotient's round-off (~4 eps |theta1| / h2^2,
    # about 2e-5 rad/m^2) dominates: an absolute floor of 5e-5 beside the relative 1e-3
    assert dyn.crank_curvature_rad_per_m2(x) == pytest.approx(d2, rel=1e-3, abs=5e-5)


@settings(max_examples=200, deadline=None)
@given(st.floats(0.0, 0.2012))
def test_the_trig_free_pose_equals_the_angle_form_of_the_kinematics(dyn, x):
    # the simulator's pose (plant.body.pose: one sqrt, the angle sum, the actuator vector) and
    # its angle identities (pose_arms) against linkage_math's acos/atan2 angles and libm
    from vsatctl.plant.body import crank_angle, pose, pose_arms

    g, p = dyn.linkage.geometry, dyn.params
    th1, tha = lm.crank_and_coupler_rad(g, x)
    ct, st_, ca, sa = pose(x, g.actuator_chassis_m, g.crank_m, p[L.L0], p[L.COS_T0],
                           p[L.SIN_T0], g.c1, g.c2)  # fmt: skip
    for got, want in ((ct, math.cos(th1)), (st_, math.sin(th1)), (ca, math.cos(tha)),
                      (sa, math.sin(tha))):  # fmt: skip
        assert got == pytest.approx(want, abs=1e-12)
    assert crank_angle(ct, st_) == pytest.approx(th1, abs=1e-12)  # also past 180 deg
    ref = p[L.TH1_REF]
    sphi, cphi, stb, cab = pose_arms(ct, st_, ca, sa, math.cos(ref), math.sin(ref))
    assert sphi == pytest.approx(math.sin(th1 - tha), abs=1e-12)
    assert cphi == pytest.approx(math.cos(th1 - tha), abs=1e-12)
    assert stb == pytest.approx(math.sin(th1 - ref), abs=1e-12)
    assert cab == pytest.approx(math.cos(tha + th1 - ref), abs=1e-12)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(0.0, 0.2012), min_size=1, max_size=8))
def test_vectorised_wrappers_equal_the_scalar_primitives(dyn, xs):
    arr = np.array(xs)
    for i, x in enumerate(xs):
        m, dm, q, arm, b = L.lagrange_terms(x, dyn.params)
        assert dyn.effective_mass_kg(arr)[i] == m
        assert dyn.mass_derivative_kg_per_m(arr)[i] == dm
        assert dyn.gravity_force_n(arr)[i] == q
        assert dyn.arm_rad_per_m(arr)[i] == arm
        assert dyn.damping_n_s_per_m(arr)[i] == b
    assert isinstance(dyn.gravity_force_n(xs[0]), float)


# --- (b) gravity = -dU/dx of the potential from the forward kinematics --------------------------
def test_gravity_is_minus_the_derivative_of_the_potential_energy_at_50_strokes(dyn):
    # U from the heights of Ma (on the crank body) and Mm (at (LR + x) e^(j thetaA), the
    # coupler angle) by the forward kinematics; central difference h = 1e-6 m (error ~1e-9 N).
    xs = np.linspace(0.001, 0.2005, 50)
    h = 1e-6
    numeric = -(potential_energy_j(dyn, xs + h) - potential_energy_j(dyn, xs - h)) / (2 * h)
    np.testing.assert_allclose(dyn.gravity_force_n(xs), numeric, rtol=1e-6, atol=1e-4)


def test_gravity_sign_the_top_heavy_mass_falls_away_from_the_vertical(dyn, profile):
    # Ma Ra (5.04 kg m) outweighs Mm L1 (1.06 kg m) above the axis: below x_m0 gravity
    # retracts the actuator, above it extends it, and x_m0 is an unstable rest point.
    x0 = profile.linkage.lumped_mass_stroke_m
    assert dyn.gravity_force_n(x0 - 0.02) < 0 < dyn.gravity_force_n(x0 + 0.02)
    assert abs(dyn.gravity_force_n(x0)) < 0.05  # theta1(x_m0) = 90.0087 deg: Mm off by 0.0087
    # lifting the stroke where gravity retracts raises the potential energy
    assert potential_energy_j(dyn, x0 - 0.01) > potential_energy_j(dyn, x0 - 0.02)


def test_gravity_reference_values(dyn, thesis, linkage):
    # issue 13 quotes 790 N at 118 deg: that is the printed eq. 3.18 (791.1 N); the virtual-work
    # arm gives 695.4 N.  Both beat the 366 N dead-zone breakaway (30 bits x 12.2 N).
    x = linkage.stroke_m(118.0)
    assert thesis.gravity_force_n(x) == pytest.approx(791.1, abs=0.1)
    assert dyn.gravity_force_n(x) == pytest.approx(695.4, abs=0.1)
    # at the dead zone's position (2100 BITS, 37.3 deg): -86.4 N (Lagrange), -91.7 N (3.18)
    assert dyn.gravity_force_n(2100 / BITS_PER_M) == pytest.approx(-86.45, abs=0.01)
    assert thesis.gravity_force_n(2100 / BITS_PER_M) == pytest.approx(-91.66, abs=0.01)


# --- (a) energy conservation over a free swing --------------------------------------------------
def _free_swing(dyn, x0, v0, t_end, with_velocity_term=True):
    p = dyn.params

    def rhs(t, y):
        m, dm, q, _, _ = L.lagrange_terms(y[0], p)
        dm = dm if with_velocity_term else 0.0
        return [y[1], (q - 0.5 * dm * y[1] ** 2) / m]

    def out(t, y):
        return min(y[0] - 0.0005, 0.2010 - y[0])

    out.terminal = True
    sol = solve_ivp(
        rhs,
        (0, t_end),
        [x0, v0],
        method="DOP853",
        rtol=1e-11,
        atol=1e-14,
        events=out,
        dense_output=False,
        max_step=0.05,
    )
    x, v = sol.y
    energy = 0.5 * dyn.effective_mass_kg(x) * v**2 + potential_energy_j(dyn, x)
    return sol, energy


def test_free_swing_conserves_energy_sf1200(dyn):
    # drive, friction and damping off; from 0.15 m moving down at 0.03 m/s, the actuator climbs
    # towards the unstable top x_m0, turns back and falls to the top end.  Total energy
    # ~ 4.9 J of kinetic energy plus the potential: conserved to 1e-8 J (solver rtol 1e-11).
    sol, e = _free_swing(dyn, 0.15, -0.03, 30.0)
    assert np.ptp(sol.y[0]) > 0.02 and np.any(sol.y[1] > 0)  # turned back
    assert np.max(np.abs(e - e[0])) < 1e-8


def test_free_swing_conserves_energy_only_with_the_velocity_squared_term(profile):
    # With a light actuator (Jeq = 5 kg) the linkage terms dominate M(x); a swing through the
    # top of the travel conserves energy to 1e-9 relative, and dropping 1/2 M' x'^2 breaks it
    # by more than a thousand times that (so this test would catch a wrong M').
    light = NonlinearDynamics(profile.replace(actuator={"effective_mass_kg": 5.0}))
    sol, e = _free_swing(light, 0.12, 0.05, 4.0)
    assert sol.y[0].max() > 0.18
    scale = np.max(np.abs(e - potential_energy_j(light, sol.y[0])))  # the kinetic energy
    assert np.max(np.abs(e - e[0])) < 1e-9 * scale
    sol2, e2 = _free_swing(light, 0.12, 0.05, 4.0, with_velocity_term=False)
    assert np.max(np.abs(e2 - e2[0])) > 1e-5 * scale


def test_mass_derivative_is_the_derivative_of_the_mass(dyn):
    xs, h = np.linspace(0.001, 0.2, 40), 1e-6
    num = (dyn.effective_mass_kg(xs + h) - dyn.effective_mass_kg(xs - h)) / (2 * h)
    np.testing.assert_allclose(dyn.mass_derivative_kg_per_m(xs), num, rtol=1e-5, atol=1e-3)


def test_mass_and_damping_exceed_the_actuator_alone_and_grow_towards_the_lock(dyn, profile):
    xs = np.linspace(0.0, 0.2012, 200)
    m, b = dyn.effective_mass_kg(xs), dyn.damping_n_s_per_m(xs)
    assert np.all(m > profile.actuator.effective_mass_kg)
    assert np.all(b > 20 * profile.actuator.effective_mass_kg)
    assert m[-1] > 1.7 * m[len(m) // 2]  # 19 748 kg at the mechanical end: sin(phi) -> 0


# --- (c) small-signal linearisation against SPEC 5.2 ---------------------------------------------
def test_linearisation_at_xm0_reproduces_the_linearised_plant(dyn, profile):
    # SPEC 5.2: K1 = Jeq + k Ma Ra^2, K2 = Beq + k Ba, K3 = (g/(L1 A1)) Mm - g k Ma Ra,
    # k = 1/(A1 L1^2)
    # (plant/linearized.py).  The thesis uses the arc length x ~ L1 theta_b for one factor of the
    # arm (1/L1) and 1/(L1 A1) for the other; Lagrange has theta1' = 1/(L1 sin phi) twice, and
    # sin phi(x_m0) = 0.99382 ~ A1 = 0.99380.  So the linkage parts agree within 1/A1 - 1 = 0.6 %
    # and K1, K2 (dominated by Jeq, Beq) within 0.01 %.
    c = make_plant("linearized", profile).coefficients()
    k1, k2, k3 = dyn.linearize()
    jeq = profile.actuator.effective_mass_kg
    beq = profile.actuator.model_pole_a_per_s * jeq
    assert k1 == pytest.approx(c.k1_kg, rel=1e-4)
    assert k2 == pytest.approx(c.k2_n_s_per_m, rel=1e-4)
    assert k3 == pytest.approx(c.k3_n_per_m, rel=0.01)  # -2859.5 vs -2842.3 N/m
    assert k3 < 0  # the unstable open-loop root SPEC 5.2 must report
    # Ma Ra^2 theta1'^2 + Mm cot^2(phi) = 51.8 kg against k Ma Ra^2 = 51.3 kg
    assert k1 - jeq == pytest.approx(c.k1_kg - jeq, rel=0.01)
    assert k2 - beq == pytest.approx(c.k2_n_s_per_m - beq, rel=0.01)
    # the explanation: Lagrange / thesis = 1/(L1 A1 theta1'(x_m0)) ... squared vs once
    d1 = dyn.crank_rate_per_stroke_rad_per_m(profile.linkage.lumped_mass_stroke_m)
    assert k3 / c.k3_n_per_m == pytest.approx(d1**2 / c.k_per_m2, rel=2e-3)


def test_linearisation_elsewhere_is_stiffer_or_softer_with_the_arm(dyn):
    # K3 = -dQ/dx at a rest point: near the top gravity's slope grows with theta1'^2
    k3_top = dyn.linearize(0.18)[2]
    assert k3_top < dyn.linearize()[2] < 0


# --- the thesis's printed eq. 3.18 ----------------------------------------------------------------
def test_thesis_form_is_singular_at_137_deg_inside_the_travel(thesis, linkage):
    xs = thesis.thesis_singular_stroke_m()
    assert xs == pytest.approx(0.199249, abs=2e-6)
    assert xs * BITS_PER_M == pytest.approx(8032.7, abs=0.1)
    assert linkage.elevation_deg(xs, limits="mechanical") == pytest.approx(136.93, abs=0.01)
    assert xs < linkage.mechanical_stroke_range_m[1] < linkage.lock_stroke_m
    # issue 13's -253 kg and -72.6 kN: together, 3.3 BITS past the singularity (8036.0 BITS)
    x = 8036.0 / BITS_PER_M
    assert thesis.effective_mass_kg(x) == pytest.approx(-253, abs=0.5)
    assert thesis.gravity_force_n(x) == pytest.approx(-72.6e3, rel=1e-3)
    # Lagrange has no such point: positive mass and finite gravity up to the mechanical end
    lag = NonlinearDynamics(thesis.profile)
    grid = np.linspace(0, linkage.mechanical_stroke_range_m[1], 4000)
    assert np.all(lag.effective_mass_kg(grid) > 0)
    assert np.all(np.abs(lag.gravity_force_n(grid)) < 1e4)


def test_thesis_form_equals_the_existing_eq_3_18_plant(thesis, profile):
    # oracle: plant/nonlinear.py implements eq. 3.18 as printed (mass, damping, gravity)
    plant = make_plant("nonlinear", profile)
    for x in np.linspace(0.001, 0.195, 25):
        m, b = plant.mass_damping(x)
        assert thesis.effective_mass_kg(x) == pytest.approx(m, rel=1e-12)
        assert thesis.damping_n_s_per_m(x) == pytest.approx(b, rel=1e-12)
        assert thesis.gravity_force_n(x) == pytest.approx(
            plant.gravity_force_n(x, "linkage"), rel=1e-9, abs=1e-9
        )
    assert thesis.mass_derivative_kg_per_m(0.1) == 0.0  # no velocity-squared term in 3.18


# --- loads ------------------------------------------------------------------------------------
@pytest.mark.parametrize("at", ["reflector", "feedhorn"])
def test_load_force_is_minus_the_derivative_of_its_potential(dyn, profile, at):
    # a 14 kg load at lever r behind the reflector (profile: reflector 0.14 m, feedhorn -0.5 m):
    # height from the forward kinematics -r sin(elevation) above the axis
    r = getattr(profile.disturbance, f"{at}_load_lever_m")
    g = dyn.linkage.geometry
    xs, h = np.linspace(0.002, 0.2, 30), 1e-6

    def u(x):
        el = lm.elevation_from_stroke_rad(g, x)
        return 14.0 * 9.81 * (-r * np.sin(el))

    np.testing.assert_allclose(
        dyn.load_force_n(xs, 14.0, at), -(u(xs + h) - u(xs - h)) / (2 * h), rtol=1e-6, atol=1e-6
    )


def test_load_sign_behind_the_reflector_pulls_the_actuator_out_at_medium_elevation(dyn, linkage):
    # thesis 4.2: a load behind the reflector pulls the actuator out, one on the feedhorn pushes in
    x = linkage.stroke_m(45.0)
    assert dyn.load_force_n(x, 14.0, "reflector") > 0
    assert dyn.load_force_n(x, 7.0, "feedhorn") < 0
    with pytest.raises(ConfigError, match="reflector or feedhorn"):
        dyn.load_force_n(x, 1.0, "mast")


def test_load_inertia_enters_the_mass_and_its_derivative(dyn):
    # the shared primitive (plant.body.load_inertia inside axis_terms) against m lever^2
    # theta1'^2 with theta1' from central differences of linkage_math's crank angle, and its
    # M' against a difference of that M (a sign error or a missing square would fail)
    g = dyn.linkage.geometry

    def added(x):
        return (L.axis_terms(x, dyn.params, True, 14.0, 0.14, 0.0)[0]
                - L.axis_terms(x, dyn.params, True, 0.0, 0.14, 0.0)[0])  # fmt: skip

    h = 1e-7
    for x in (0.02, 0.08, 0.15, 0.195):
        d1 = float(lm.crank_angle_rad(g, x + h) - lm.crank_angle_rad(g, x - h)) / (2 * h)
        assert added(x) == pytest.approx(14.0 * 0.14**2 * d1**2, rel=1e-6)
        dm = (L.axis_terms(x, dyn.params, True, 14.0, 0.14, 0.0)[1]
              - L.axis_terms(x, dyn.params, True, 0.0, 0.14, 0.0)[1])  # fmt: skip
        assert dm == pytest.approx((added(x + 1e-6) - added(x - 1e-6)) / 2e-6, rel=1e-5)


# --- the combined step terms ---------------------------------------------------------------------
def test_axis_terms_sum_gravity_load_and_wind(dyn):
    x = 0.12
    m, dm, f, b = L.axis_terms(x, dyn.params, True, 14.0, 0.14, 15.0)
    m0, dm0, g0, _, b0 = L.lagrange_terms(x, dyn.params)
    assert f == pytest.approx(g0 + dyn.load_force_n(x, 14.0) + dyn.wind_force_n(x, 15.0))
    assert m > m0 and b == b0
    assert L.axis_terms(x, dyn.params, False, 0.0, 0.0, 0.0)[2] == 0.0
    # drive sign: a positive drive accelerates the actuator outwards
    assert L.acceleration(x, 0.0, 1000.0, dyn.params, False, 0.0, 0.0, 0.0) > 0
    # damping opposes the motion
    assert L.acceleration(x, 0.01, 0.0, dyn.params, False, 0.0, 0.0, 0.0) < 0


def test_out_of_range_and_bad_options_are_refused(dyn, profile):
    with pytest.raises(OutOfRangeError, match="stroke_m"):
        dyn.gravity_force_n(0.2017)  # the lock
    with pytest.raises(OutOfRangeError):
        dyn.effective_mass_kg(float("nan"))
    with pytest.raises(ConfigError, match="moment_arm must be one of"):
        NonlinearDynamics(profile, moment_arm="newton")
    with pytest.raises(ConfigError, match="load_kg must be a number within 0..200 kg"):
        dyn.load_force_n(0.1, -3.0)
    with pytest.raises(ConfigError, match="wind_m_s must be a number within -60..60"):
        dyn.wind_force_n(0.1, float("inf"))
    with pytest.raises(OutOfRangeError, match="velocity_m_s must be a finite number"):
        dyn.acceleration_m_s2(0.1, float("nan"))


def test_profile_selects_the_moment_arm(profile):
    p = profile.replace(dynamics={"moment_arm": "thesis-eq-3.18"})
    assert NonlinearDynamics(p).moment_arm == "thesis-eq-3.18"
    assert NonlinearDynamics(profile).moment_arm == "lagrange"
    assert math.isclose(NonlinearDynamics(p).gravity_force_n(0.187189), 791.14, abs_tol=0.05)


@pytest.mark.parametrize(("sub_step_s", "tol_bits"), [(0.001, 0.05), (0.01, 0.5)])
def test_forces_frozen_over_a_plant_sub_step_match_an_adaptive_integrator(
    dyn, sub_step_s, tol_bits
):
    # the kernel's recipe (tests/_body_oracle.py: M, Q, B and -1/2 M' v^2 frozen over a
    # sub-step, exact exponential in between) against solve_ivp of the full equation, for a
    # 3-s push of 150 bits (x 12.2 N) from 6000 BITS with gravity, no friction.  Measured: 0.022
    # BITS at 1 ms, 0.22 BITS at 10 ms after 1000 BITS (first order in the sub-step).
    from _body_oracle import advance

    drive, x0, t_end = 150 * 12.2169, 6000 / BITS_PER_M, 3.0

    def rhs(t, y):
        return [y[1], L.acceleration(y[0], y[1], drive, dyn.params, True, 0.0, 0.0, 0.0)]

    ref = solve_ivp(rhs, (0, t_end), [x0, 0.0], method="DOP853", rtol=1e-12, atol=1e-15)
    x, v = x0, 0.0
    for _ in range(round(t_end / sub_step_s)):
        x, v = advance(x, v, drive, sub_step_s, dyn.params, (0.0, 0.0), 1.0, False)
    assert ref.y[0, -1] * BITS_PER_M > 6900  # it moved about 1000 BITS
    assert abs(x - ref.y[0, -1]) * BITS_PER_M < tol_bits
