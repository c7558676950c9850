"""Every numeric profile field acts as its name says (issue 24, item 2).

Each field of the sections the plant, the sensor and the loop's timing read is perturbed by
+-10 % (the linkage's by +-0.2 %: the SF1200's 11.6 deg needs only 3.9 mm of stroke, so a
larger change of a link leaves the operating range outside the travel, and the profile refuses
it), and a figure of the simulation (or derived from the model it runs)
must move in the physically right direction.  The figures are simulated open loop where the
physics should show plainly: the speed after 0.5 s of full drive, a drift with the drive off
(wind, load, gravity), the feedhorn's ringing after a drive pulse, a P-control stall.  The
fields that legitimately leave ``simulate`` unchanged are listed with the reason, and a test
keeps the two lists covering every numeric field of the profile.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from vsatctl import load_profile, resolve_loop
from vsatctl.control import ControllerSpec
from vsatctl.kinematics import ElevationLinkage
from vsatctl.plant import Disturbances, HardwareEffects
from vsatctl.plant.friction import JackFriction
from vsatctl.plant.lagrange import NonlinearDynamics
from vsatctl.sim import Scenario, Simulator
from vsatctl.sim.kernel.schema import P
from vsatctl.sim.kernel.table import pack_scenarios

PROFILE = load_profile()
FX = HardwareEffects(correction=1.5, gravity="linkage")
FREE = HardwareEffects(deadzone=False, friction=False, gravity="off", back_drivable=True)


def _open_loop(prof, u, start, n, *, plant="nonlinear", fx=FX, dist=None):
    sc = Scenario(start, start, plant=plant, effects=fx, duration_s=n * 0.01,
                  disturbances=dist or Disturbances())  # fmt: skip
    loop = Simulator(prof).loop(sc)
    return [loop.step(u_bits=u(k) if callable(u) else u) for k in range(n)]


# --- the figures -----------------------------------------------------------------------------
def speed_up(prof):
    """BITS/s after 0.5 s of full drive up from 2000 BITS (the drive saturated)."""
    return _open_loop(prof, 1e6, 2000.0, 50)[-1].velocity_bits_s


def speed_up_without_deadzone(prof):
    """As :func:`speed_up` with the dead-zone effect off (friction = coulomb + viscous)."""
    return _open_loop(prof, 1e6, 2000.0, 50, fx=FX.replace(deadzone=False))[-1].velocity_bits_s


def speed_down(prof):
    """|BITS/s| after 0.5 s of full drive down from 6000 BITS."""
    return -_open_loop(prof, -1e6, 6000.0, 50)[-1].velocity_bits_s


def _drift(prof, dist, plant="nonlinear", fx=FREE):
    return _open_loop(prof, 0.0, 3000.0, 50, plant=plant, fx=fx, dist=dist)[-1].velocity_bits_s


def wind_drift(prof):
    """BITS/s after 0.5 s of a 15 m/s wind onto the face, drive off, no friction."""
    return _drift(prof, Disturbances(wind_m_s=15.0))


def reflector_load_drift(prof):
    return _drift(prof, Disturbances(load_kg=14.0))


def feedhorn_load_drift(prof):
    return _drift(prof, Disturbances(load_kg=14.0, load_at="feedhorn"))


def constant_gravity_sag(prof):
    """|BITS/s| of the actuator-only model's constant gravity (g_corr), drive off."""
    fx = FREE.replace(gravity="constant")
    return -_drift(prof, Disturbances(), plant="actuator", fx=fx)


def _ringing(prof):
    s = _open_loop(prof, lambda k: 255.0 if k < 30 else 0.0, 3000.0, 400, plant="flexible")
    return np.array([x.feedhorn_deflection_mm for x in s])


def ringing_crossings(prof):
    """Zero crossings of the feedhorn's free ringing over 3 s (its frequency)."""
    q = _ringing(prof)[100:]
    return int(np.count_nonzero(np.diff(np.sign(q - q.mean())) != 0))


def ringing_decay(prof):
    """The ringing's amplitude 2 s later over its amplitude (less: better damped)."""
    q = _ringing(prof)
    return float(np.max(np.abs(q[300:400])) / np.max(np.abs(q[100:200])))


def deflection_in_motion(prof):
    """Peak deflection while the drive accelerates the antenna (the damping in motion)."""
    return float(np.max(np.abs(_ringing(prof)[:30])))


def stall_error_up(prof):
    """|final error| of a P-control (Kp 3) 100-BITS step up at 2100 BITS: the dead zone."""
    sc = Scenario(2100, 2200, ControllerSpec("p", kp=3.0), plant="nonlinear", effects=FX,
                  duration_s=5)  # fmt: skip
    return abs(Simulator(prof).run(sc).metrics.final_error_bits)


def winding_rise(prof):
    """The winding's rise on the default loop's 1000 -> 4000 BITS (nonlinear plant)."""
    loop = resolve_loop(prof, options={"plant": "nonlinear"})
    r = Simulator(prof).run(Scenario.from_loop(loop, start_bits=1000, target_bits=4000))
    return r.metrics.winding_temp_rise_c


def reading_spread(prof):
    """The reading's standard deviation while holding 3000 BITS with the noise on."""
    fx = FX.replace(noise=True)
    s = _open_loop(prof, 0.0, 3000.0, 200, fx=fx)
    return float(np.std([x.position_bits for x in s]))


def period(prof):
    r = Simulator(prof).run(Scenario(1000, 1100, ControllerSpec("pi"), duration_s=0.5))
    return float(r.time_s[1] - r.time_s[0])


def _row(prof):
    loop = resolve_loop(prof)
    return pack_scenarios([Scenario.from_loop(loop, start_bits=1000, target_bits=4000)], prof).F[0]


def ff_inverse_c(prof):
    """The loop's feed-forward v / c (its 1/c): the design model's identified gain."""
    return float(_row(prof)[P.FF_INV_C])


def ff_inverse_ca(prof):
    """The feed-forward's acceleration term a_ref / (c a)."""
    return float(_row(prof)[P.FF_INV_CA])


def elevation_at_4000(prof):
    return float(ElevationLinkage(prof).elevation_from_bits(4000.0))


def effective_mass_at_2000(prof):
    lk = ElevationLinkage(prof)
    return float(NonlinearDynamics(prof).effective_mass_kg(2000.0 / lk.units.bits_per_m))


def travel_top_m(prof):
    return ElevationLinkage(prof).mechanical_stroke_range_m[1]


def operating_low_m(prof):
    return ElevationLinkage(prof).operating_stroke_range_m[0]


def operating_high_m(prof):
    return ElevationLinkage(prof).operating_stroke_range_m[1]


def gravity_zero_m(prof):
    """The stroke where the linkage gravity vanishes (the lumped mass vertical)."""
    from scipy.optimize import brentq

    dyn = NonlinearDynamics(prof)
    return brentq(lambda x: float(dyn.gravity_force_n(x)), 0.05, 0.12, xtol=1e-12)


def fixed_point_kp(prof):
    return float(resolve_loop(prof, options={"fixed_point": True}).coefficients.kp)


#: (section, field) -> (figure, +1 / -1: the figure rises / falls as the field rises, why)
ACTS = {
    ("limits", "u_max_bits"): (speed_up, +1, "more PWM, more voltage"),
    ("amplifier", "gain_v_per_bit"): (speed_up, +1, "more volts per bit"),
    ("actuator", "thrust_constant_n_per_a"): (speed_up, +1, "more thrust per amp"),
    ("actuator", "armature_resistance_ohm"): (speed_up, -1, "less current per volt"),
    ("actuator", "effective_mass_kg"): (speed_up, -1, "a heavier actuator is slower"),
    ("actuator", "effective_damping_n_s_per_m"): (speed_up, -1, "more damping"),
    ("actuator", "model_gain_c"): (ff_inverse_c, -1, "the feed-forward inverts c"),
    ("actuator", "model_pole_a_per_s"): (ff_inverse_ca, -1, "... and c a"),
    ("actuator", "gravity_corr_m_s2"): (constant_gravity_sag, +1, "the actuator model's g"),
    ("actuator", "winding_thermal_resistance_c_per_w"): (winding_rise, +1, "hotter per watt"),
    ("actuator", "winding_thermal_time_constant_s"): (winding_rise, -1, "slower to heat"),
    ("friction", "deadzone_up_bits"): (stall_error_up, +1, "stalls farther from the target"),
    ("friction", "deadzone_down_bits"): (speed_down, +1, "a smaller (less negative) band"),
    ("friction", "viscous_n_s_per_m"): (speed_up, -1, "viscous friction"),
    ("friction", "coulomb_n"): (speed_up_without_deadzone, -1, "coulomb friction"),
    ("antenna", "mass_kg"): (speed_up, -1, "more antenna to move"),
    ("antenna", "moving_mass_kg"): (speed_up, -1, "more mass lifted through the linkage"),
    ("antenna", "radius_m"): (effective_mass_at_2000, +1, "inertia Ma Ra^2"),
    ("antenna", "feedhorn_wd_rad_s"): (ringing_crossings, +1, "a faster feedhorn mode"),
    ("antenna", "feedhorn_zeta"): (ringing_decay, -1, "its damping at rest"),
    ("antenna", "feedhorn_zeta_motion"): (deflection_in_motion, -1, "its damping in motion"),
    ("controller", "period_s"): (period, +1, "the loop's sampling period"),
    ("controller", "fixed_point_scale"): (fixed_point_kp, +1, "kp's integer = kp x scale"),
    ("sensor", "counts_per_in"): (elevation_at_4000, -1, "4000 counts, a shorter stroke"),
    ("sensor", "noise_counts_sigma"): (reading_spread, +1, "the reading's noise"),
    ("disturbance", "reflector_load_lever_m"): (reflector_load_drift, +1, "a longer lever"),
    ("disturbance", "feedhorn_load_lever_m"): (feedhorn_load_drift, +1, "lever < 0: pulls down"),
    ("disturbance", "wind_drag_coefficient"): (wind_drift, +1, "more drag"),
    ("disturbance", "wind_area_m2"): (wind_drift, +1, "more area"),
    ("disturbance", "air_density_kg_m3"): (wind_drift, +1, "denser air"),
    ("disturbance", "wind_lever_m"): (wind_drift, +1, "a longer lever"),
    ("linkage", "fixed_link_angle_deg"): (elevation_at_4000, +1, "the ground link turns"),
    ("linkage", "crank_m"): (elevation_at_4000, -1, "a longer crank turns less per metre"),
    ("linkage", "fixed_link_m"): (elevation_at_4000, -1, "a longer ground link"),
    ("linkage", "actuator_chassis_m"): (elevation_at_4000, +1, "a longer jack body"),
    ("linkage", "point_angle_deg"): (elevation_at_4000, +1, "the line-of-sight offset"),
    ("linkage", "crank_reflector_angle_deg"): (elevation_at_4000, +1, "the reflector offset"),
    ("linkage", "lumped_mass_stroke_m"): (gravity_zero_m, +1, "where the mass hangs vertical"),
    ("linkage", "lock_margin_m"): (travel_top_m, -1, "the travel stops short of the lock"),
    ("limits", "elevation_min_deg"): (operating_low_m, +1, "the operating range"),
    ("limits", "elevation_max_deg"): (operating_high_m, +1, "the operating range"),
}
#: the linkage's fields move +-0.2 % (more leaves 11.6 deg outside the travel: refused)
SMALL_STEP = {"linkage"}

#: numeric fields that leave a nominal ``simulate`` unchanged, and why (each acts elsewhere)
DOES_NOT_ACT = {
    ("linkage", "stroke_max_m"): "the SF1200's 0.2032 m lies past the lock (0.2017 m): the lock "
    "margin bounds the travel (tested acting when shorter: test_stroke_max_acts_when_shorter)",
    ("limits", "current_max_a"): "10 A is never drawn at 12 V (3.73 A at stall): the limit acts "
    "when lower (tests/test_armature.py)",
    ("limits", "winding_temp_rise_max_c"): "the winding's allowed rise: a verdict, not a force",
    ("sensor", "adc_resolution_bits"): "the ADC's full scale (the reading clips at it); 12 bits "
    "cannot hold the 8-in stroke and is refused, 14 only raises a clip never reached",
    ("controller", "clock_hz"): "the MCU clock: the firmware's timing (`firmware pil`)",
    ("dynamics", "holding_force_n"): "the jack's lock holds up to it; SF1200's gravity (<= 790 N) "
    "never reaches 5560 N (tested acting when lower: test_holding_force_acts_when_lower)",
}
#: fields with a test of their own below (what they act on needs more than one figure)
TESTED_APART = {
    ("dynamics", "deadzone_position_bits"),
    ("linkage", "stroke_max_m"),
    ("dynamics", "holding_force_n"),
}
#: sections none of whose fields act on a simulated move, and why
OTHER_SECTIONS = {
    "loop": "the loop itself (tests/test_loop.py: every key reaches the kernel and the C)",
    "specs": "the verdict's limits and the beam model (dB), not the plant",
    "server": "the daemon's network limits and stop trajectory",
    "firmware": "the generated firmware's budgets and sensor interface",
    "azimuth": "the daemon's azimuth axis", "park": "the daemon's park position",
}  # fmt: skip


def _scaled(prof, section, field, factor):
    v = getattr(getattr(prof, section), field)
    new = round(v * factor) if isinstance(v, int) and not isinstance(v, bool) else v * factor
    return prof.replace(**{section: {field: new}})


@pytest.mark.parametrize(("section", "field"), sorted(ACTS), ids=lambda x: str(x))
def test_the_field_moves_its_figure_the_physical_way(section, field):
    figure, sign, why = ACTS[(section, field)]
    step = 0.002 if section in SMALL_STEP else 0.10
    base = figure(PROFILE)
    hi, lo = 1 + step, 1 - step
    if getattr(getattr(PROFILE, section), field) < 0:  # a negative field rises when shrunk
        hi, lo = lo, hi
    up = figure(_scaled(PROFILE, section, field, hi))
    down = figure(_scaled(PROFILE, section, field, lo))
    assert sign * (up - base) > 0 and sign * (base - down) > 0, (why, down, base, up)


def test_the_dead_zone_position_refers_the_friction_to_the_gravity_there():
    # SPEC 5: friction = dead zone minus the gravity where it was measured: moving the
    # measurement shifts the band by the gravity's difference between the two positions
    a = JackFriction.from_profile(PROFILE, correction=1.5)
    moved = PROFILE.replace(dynamics={"deadzone_position_bits": 2310.0})
    b = JackFriction.from_profile(moved, correction=1.5)
    dyn = NonlinearDynamics(PROFILE)
    bpm = ElevationLinkage(PROFILE).units.bits_per_m
    dg = float(dyn.gravity_force_n(2310.0 / bpm) - dyn.gravity_force_n(2100.0 / bpm))
    assert b.friction_up_n - a.friction_up_n == pytest.approx(dg, rel=1e-9)
    assert b.friction_down_n - a.friction_down_n == pytest.approx(dg, rel=1e-9)
    assert speed_up(moved) != speed_up(PROFILE)


def test_stroke_max_acts_when_shorter():
    short = PROFILE.replace(linkage={"stroke_max_m": 0.195})
    assert travel_top_m(short) == pytest.approx(0.195)
    assert travel_top_m(short) < travel_top_m(PROFILE)


def test_holding_force_acts_when_lower():
    # drive off at 7000 BITS, where the linkage's gravity (+447 N) pushes the jack out: the
    # nominal lock (5560 N) holds it; a 50 N one lets gravity move the dish
    fx = HardwareEffects(correction=1.5, gravity="linkage")

    def creep(prof):
        return _open_loop(prof, 0.0, 7000.0, 50, fx=fx)[-1].velocity_bits_s

    assert creep(PROFILE) == 0.0
    assert creep(PROFILE.replace(dynamics={"holding_force_n": 50.0})) > 0.0


@pytest.mark.xfail(strict=True, reason="issue 24 (open): the lock's friction vanishes when the "
                   "load aids the motion, so the dead zone going up at 7000 BITS is 0")
def test_the_screw_friction_opposes_an_aided_motion():
    sc = Scenario(7000, 7100, ControllerSpec("p", kp=3.0), plant="nonlinear", effects=FX,
                  duration_s=5)  # fmt: skip
    assert abs(Simulator(PROFILE).run(sc).metrics.final_error_bits) >= 5.0


@pytest.mark.xfail(strict=True, reason="issue 24 (open): with the dead zone on, the kinetic "
                   "friction is max(dead zone, coulomb) and the dead zone's 366 / 183 N exceed "
                   "coulomb_n's 115 N, yet the Monte-Carlo spreads coulomb_n +-50 %")
def test_coulomb_friction_acts_beside_the_dead_zone():
    base = speed_up(PROFILE)
    assert speed_up(_scaled(PROFILE, "friction", "coulomb_n", 1.1)) < base


def test_every_numeric_field_is_judged_or_listed_with_a_reason():
    listed = set(ACTS) | set(DOES_NOT_ACT) | TESTED_APART
    missing = []
    for section, values in PROFILE.to_dict().items():
        if not isinstance(values, dict) or section in OTHER_SECTIONS:
            continue
        for field, v in values.items():
            numeric = isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
            if numeric and (section, field) not in listed:
                missing.append(f"{section}.{field}")
    assert not missing, f"numeric profile fields neither judged nor listed: {missing}"
