"""Wind on the reflector as a torque about the elevation axis (plant/wind.py, SPEC 5)."""

import numpy as np
import pytest

from vsatctl.errors import ConfigError, OutOfRangeError
from vsatctl.plant.lagrange import NonlinearDynamics
from vsatctl.plant.wind import wind_force_n, wind_torque_nm


def test_face_on_force_is_half_rho_v2_cd_a(profile):
    # 1/2 * 1.225 * V^2 * 1.28 * 1.5 = 57.6 N at 7 m/s, 264.6 N at 15 m/s.  SPEC 5 says
    # "48 N and 265 N": its 265 N agrees, its 48 N does not (48 N is V = 6.45 m/s) -- reported.
    # The thesis quotes 130 N / 600 N; its own formula c_d A rho V^2 gives 115.2 N / 529.2 N.
    assert wind_force_n(7.0, profile) == pytest.approx(57.62, abs=0.01)
    assert wind_force_n(15.0, profile) == pytest.approx(264.6, abs=0.05)
    d = profile.disturbance
    no_half = d.wind_drag_coefficient * d.wind_area_m2 * d.air_density_kg_m3
    assert (no_half * 49, no_half * 225) == pytest.approx((115.2, 529.2), abs=0.05)


def test_thesis_option_keeps_its_quoted_values(profile):
    # thesis 4.2.4: "wind forces of 130 N and 600 N" at 7 and 15 m/s (V^2 law through 600 N)
    assert wind_force_n(15.0, profile, model="thesis-4.13") == pytest.approx(600.0)
    assert wind_force_n(7.0, profile, model="thesis-4.13") == pytest.approx(130.7, abs=0.05)
    p = profile.replace(disturbance={"wind_model": "thesis-4.13"})
    assert wind_force_n(7.0, p) == pytest.approx(130.7, abs=0.05)


def test_projected_area_follows_the_elevation(profile):
    el = np.array([0.0, 30.0, 60.0, 90.0])
    f = wind_force_n(15.0, profile, el)
    np.testing.assert_allclose(f, 264.6 * np.cos(np.radians(el)), rtol=1e-3, atol=1e-9)
    assert wind_force_n(-15.0, profile) == pytest.approx(-264.6, abs=0.05)  # from behind


def test_torque_sign_a_front_wind_tips_the_dish_towards_the_sky(profile):
    # centre of pressure 0.14 m above the axis (profile assumption): below the zenith the wind
    # onto the face raises the elevation; beyond it the same wind reaches the back and lowers it.
    assert wind_torque_nm(15.0, 30.0, profile) > 0
    assert wind_torque_nm(15.0, 110.0, profile) < 0
    assert wind_torque_nm(-15.0, 30.0, profile) < 0
    assert wind_torque_nm(15.0, 0.0, profile) == pytest.approx(0.14 * 264.6, abs=0.01)
    flipped = profile.replace(disturbance={"wind_lever_m": -0.14})
    assert wind_torque_nm(15.0, 30.0, flipped) == pytest.approx(
        -wind_torque_nm(15.0, 30.0, profile)
    )


def test_generalized_force_is_the_torque_times_the_arm(profile):
    # virtual work: Q dx = tau dtheta, the same arm dtheta1/dx as gravity and loads
    dyn = NonlinearDynamics(profile)
    xs = np.linspace(0.005, 0.2, 20)
    el = dyn.linkage.elevation_deg(xs, limits="mechanical")
    tau = wind_torque_nm(15.0, el, profile)
    np.testing.assert_allclose(
        dyn.wind_force_n(xs, 15.0), tau * dyn.crank_rate_per_stroke_rad_per_m(xs), rtol=1e-12
    )
    assert dyn.wind_force_n(dyn.linkage.stroke_m(20.0), 15.0) > 0  # extends = raises


def test_thesis_option_resolves_the_force_on_the_actuator_as_printed(profile):
    # thesis Fig. 4.32: F_w cos(theta'), theta' = 90 deg - theta1 - thetaA
    from vsatctl import linkage_math as lm

    dyn = NonlinearDynamics(profile.replace(disturbance={"wind_model": "thesis-4.13"}))
    x = 0.1
    th1 = float(lm.crank_angle_rad(dyn.linkage.geometry, x))
    tha = float(lm.coupler_angle_rad(dyn.linkage.geometry, th1))
    assert dyn.wind_force_n(x, 15.0) == pytest.approx(600.0 * np.cos(np.pi / 2 - th1 - tha))


def test_bad_wind_input_is_refused(profile):
    with pytest.raises(ConfigError, match="wind_m_s must be within"):
        wind_force_n(100.0, profile)
    with pytest.raises(ConfigError, match="wind model must be one of"):
        wind_force_n(7.0, profile, model="gust")
    with pytest.raises(OutOfRangeError, match="wind_m_s must be a finite number"):
        wind_torque_nm(float("nan"), 10.0, profile)


def test_the_simulated_wind_is_signed_from_the_front_or_behind():
    # issue 24: one wind model, signed: the same wind from behind pushes the dish the other
    # way (the kernel's force, open loop, no friction to hide it, the jack back-drivable)
    from vsatctl.plant import Disturbances, HardwareEffects
    from vsatctl.sim import Scenario, Simulator

    fx = HardwareEffects(deadzone=False, friction=False, gravity="off", back_drivable=True)
    sim = Simulator()

    def drift(v):
        sc = Scenario(3000, 3000, plant="nonlinear", effects=fx, duration_s=0.5,
                      disturbances=Disturbances(wind_m_s=v))  # fmt: skip
        loop = sim.loop(sc)
        for _ in range(50):
            s = loop.step(u_bits=0.0)
        return s.velocity_bits_s

    front, behind = drift(15.0), drift(-15.0)
    # opposite, and as strong to the drift's change of pose and the -1/2 M' v^2 term
    assert front > 0 > behind and behind == pytest.approx(-front, rel=0.03)
    assert drift(0.0) == 0.0
