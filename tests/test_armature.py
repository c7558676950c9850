"""The actuator's armature circuit and winding heating (issue 24, item 2; SPEC 5).

V = Kamp u, i = (V - KM v) / Rm (the back-EMF constant equals KM in SI), thrust KM i; Jeq the
moving mass and Beq the total damping, whose electrical share is KM^2 / Rm.  Checked
independently: the identified first-order step response is unchanged at the nominal
parameters; the current signal is the circuit's equation of the voltage and the speed; the
limit acts on that current; the winding's rise is the first-order thermal model recomputed
from the current series; and each physical parameter moves the response the physical way."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vsatctl import load_profile, resolve_loop
from vsatctl.plant import HardwareEffects
from vsatctl.plant.params import AxisParams
from vsatctl.sim import Scenario, Simulator

PROFILE = load_profile()
P = AxisParams.from_profile(PROFILE)
IDEAL = HardwareEffects(
    saturation=False, current_limit=False, deadzone=False, friction=False, gravity="off",
    integer_pwm=False, integer_bits=False, delay=False, correction=1.0,
)  # fmt: skip


def _open_loop(profile, u_bits, n, effects=IDEAL, plant="actuator", start=1000.0):
    loop = Simulator(profile).loop(
        Scenario(start, start, plant=plant, effects=effects, duration_s=n * 0.01)
    )
    return [loop.step(u_bits=u_bits) for _ in range(n)]


def test_the_circuit_leaves_the_identified_step_response_unchanged():
    # c a / (s (s + a)) with the physical c a = KM Kamp Kin Kpot / (Rm Jeq), a = Beq / Jeq:
    # the step of 100 bits after t: c u (t - (1 - e^{-a t}) / a)
    samples = _open_loop(PROFILE, 100.0, 200)
    t = np.array([s.time_s for s in samples]) + 0.01  # the position after each period
    ca, a = P.physical_gain_ca, P.physical_pole_a
    c = ca / a
    want = 1000.0 + c * 100.0 * (t - (1 - np.exp(-a * t)) / a)
    got = np.array([s.position_bits for s in samples[1:]] + [math.nan])
    np.testing.assert_allclose(got[:-1], want[:-1], rtol=1e-9, atol=1e-6)
    # ... which is the identified model of the profile to 0.2 % (c = 1.5, a = 20)
    assert c == pytest.approx(PROFILE.actuator.model_gain_c, rel=0.002)
    assert a == pytest.approx(PROFILE.actuator.model_pole_a_per_s, rel=1e-12)


def test_the_current_is_voltage_less_back_emf_over_resistance():
    samples = _open_loop(PROFILE, 255.0, 100)
    kamp, km, rm = (PROFILE.amplifier.gain_v_per_bit, PROFILE.actuator.thrust_constant_n_per_a,
                    PROFILE.actuator.armature_resistance_ohm)  # fmt: skip
    for s in samples:
        v_m_s = s.velocity_bits_s / P.bits_per_m
        assert s.current_a == pytest.approx((kamp * 255.0 - km * v_m_s) / rm, rel=1e-12)
    # at stall 255 bits draw V / Rm = 3.73 A; the back-EMF lowers it as the speed rises
    assert samples[0].current_a == pytest.approx(255 * 0.0468 / 3.2, rel=1e-12)
    assert samples[-1].current_a < 0.6 * samples[0].current_a


def test_the_current_limit_acts_on_the_armature_current():
    low = PROFILE.replace(limits={"current_max_a": 2.0})
    fx = IDEAL.replace(current_limit=True)
    samples = _open_loop(low, 255.0, 100, effects=fx)
    peak = max(abs(s.current_a) for s in samples)
    assert peak == pytest.approx(2.0, rel=1e-12)  # reached, and held at the limit
    free = _open_loop(PROFILE, 255.0, 100, effects=fx)  # 10 A: never reached at 12 V
    assert max(abs(s.current_a) for s in free) == pytest.approx(3.73, rel=0.01)
    # held at 2 A the axis accelerates more slowly than at 3.73 A
    assert samples[20].velocity_bits_s < free[20].velocity_bits_s


def test_the_winding_rise_is_the_first_order_model_of_the_current():
    loop = resolve_loop(PROFILE, options={"plant": "nonlinear"})
    r = Simulator(PROFILE).run(Scenario.from_loop(loop, start_bits=1000, target_bits=4000))
    i = r.current_a
    tau = PROFILE.actuator.winding_thermal_time_constant_s
    rth = PROFILE.actuator.winding_thermal_resistance_c_per_w
    rm = PROFILE.actuator.armature_resistance_ohm
    d = math.exp(-0.01 / tau)
    temp, peak = 0.0, 0.0
    for ik in i:
        temp = temp * d + rth * rm * (1 - d) * ik * ik
        peak = max(peak, temp)
    m = r.metrics
    assert m.winding_temp_rise_c == pytest.approx(peak, rel=1e-9)
    assert m.peak_current_a == pytest.approx(np.max(np.abs(i)), rel=1e-12)
    assert m.rms_current_a == pytest.approx(np.sqrt(np.mean(i * i)), rel=1e-9)
    assert 0 < m.winding_temp_rise_c < PROFILE.limits.winding_temp_rise_max_c


def _full_travel_s(profile):
    """159 -> 7546 at full drive, the nonlinear plant with every effect: the time to 7500."""
    fx = HardwareEffects(correction=1.0, gravity="linkage")
    samples = _open_loop(profile, 255.0, 3000, effects=fx, plant="nonlinear", start=159.0)
    k = next(j for j, s in enumerate(samples) if s.position_bits >= 7500)
    return samples[k].time_s


@pytest.mark.parametrize(
    ("section", "field", "slower"),
    [
        ("actuator", "effective_mass_kg", True),  # a heavier actuator is slower
        ("actuator", "effective_damping_n_s_per_m", True),
        ("actuator", "thrust_constant_n_per_a", False),
        ("actuator", "armature_resistance_ohm", True),
        ("amplifier", "gain_v_per_bit", False),
    ],
)
def test_each_electrical_and_mass_parameter_moves_the_full_travel_the_physical_way(
    section, field, slower
):
    base = _full_travel_s(PROFILE)
    value = getattr(getattr(PROFILE, section), field)
    heavier = _full_travel_s(PROFILE.replace(**{section: {field: value * 1.3}}))
    assert (heavier > base) == slower, (field, base, heavier)
