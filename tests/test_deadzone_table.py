"""A loop planned within the actuator (issue 24, item 5).  The feed-forward's dead zone along the
travel: the gravity feed-forward and the position-dependent dead-zone compensation in one table,
taken from the plant's own friction band (plant.friction.JackFriction), its fixed point within
its stated bound of the float form, and its effect in closed loop where the measured constants
were wrong.  The S-curve's speed cap: (1 - margin) x the identified model's top speed there."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from vsatctl import load_profile, resolve_loop
from vsatctl.control.feedforward import (
    DZ_STEP_BITS,
    DZ_TABLE_N,
    FeedForward,
    FeedForwardSpec,
    deadzone_at,
    speed_cap_coefficient,
    speed_caps,
)
from vsatctl.control.fixedpoint import fixed_format
from vsatctl.errors import ConfigError
from vsatctl.kinematics import ElevationLinkage
from vsatctl.plant.friction import JackFriction
from vsatctl.sim import Scenario, Simulator

PROFILE = load_profile()
SPEC = FeedForwardSpec.from_profile(PROFILE, gravity="linkage")
FIXED = dataclasses.replace(SPEC, fixed_point=True)


def test_the_table_is_the_plants_breakaway_drive_at_its_breakpoints():
    jf = JackFriction.from_profile(PROFILE, gravity="linkage")
    lk = ElevationLinkage(PROFILE)
    bpm = lk.units.bits_per_m
    lo, hi = lk.mechanical_stroke_range_m
    for i in (0, 4, 8, 16, 24, 28):
        x = min(max(i * DZ_STEP_BITS / bpm, lo), hi)
        up, down = jf.deadzone_bits(x)
        assert SPEC.deadzone_up_table_bits[i] == pytest.approx(min(max(up, 0), 255), abs=1e-12)
        assert SPEC.deadzone_down_table_bits[i] == pytest.approx(
            min(max(down, -255), 0), abs=1e-12
        )


def test_at_the_measuring_position_it_is_the_measured_dead_zone():
    # [dynamics] deadzone_position_bits = 2100, [friction] +30 / -15 (the thesis's measurement);
    # linear interpolation between 2048 and 2304 off the curve by < 0.05 bit
    up, down = SPEC.deadzone_bits_at(2100.0)
    assert up == pytest.approx(30.0, abs=0.05) and down == pytest.approx(-15.0, abs=0.05)
    assert FIXED.deadzone_bits_at(2100.0) == (30.0, -15.0)


def test_gravity_moves_the_dead_zone_the_right_way():
    """Low in the range gravity pulls the dish down: raising needs more than at 2100 BITS,
    lowering less.  Past the zenith it pushes the dish up: raising needs nothing (the screw
    holds the load, which then aids), lowering much more.  A sign error flips both."""
    lk = ElevationLinkage(PROFILE)
    low, high = float(lk.bits_from_elevation(15.0)), float(lk.bits_from_elevation(110.0))
    up_low, down_low = SPEC.deadzone_bits_at(low)
    up_high, down_high = SPEC.deadzone_bits_at(high)
    assert up_low > 30.0 > up_high == 0.0
    assert down_high < -50.0 < -15.0 < down_low <= 0.0


def test_fixed_point_is_within_one_bit_of_the_float_form_at_every_count():
    """Stated bound: the table's whole bits (0.5) plus the interpolation's rounding (0.5) plus
    the reading's floor (one count of the steepest segment, < 0.2 bit inside the operating
    range) -- 1.2 bits; checked at every count of the operating range."""
    lk = ElevationLinkage(PROFILE)
    lo, hi = (int(float(lk.bits_from_elevation(e))) for e in (11.6, 118.0))
    fx0, fx1 = fixed_format(0, 0.01), fixed_format(100, 0.01)
    ft, ff = SPEC.tables(), FIXED.tables()
    worst = 0.0
    for r in range(lo, hi + 1):
        for t_f, t_x in zip(ft, ff, strict=True):
            a, b = deadzone_at(float(r), t_f, fx0), deadzone_at(float(r), t_x, fx1)
            assert b == round(b)
            worst = max(worst, abs(a - b))
    assert worst <= 1.2


def test_other_gravity_modes_keep_the_measured_constants():
    for gravity in (None, "off", "constant"):
        spec = FeedForwardSpec.from_profile(PROFILE, gravity=gravity)
        assert spec.tables() is None
        assert spec.deadzone_bits_at(7000.0) == (30.0, -15.0)


def test_no_compensation_is_a_zero_table():
    spec = FeedForwardSpec.from_profile(PROFILE, gravity="linkage", deadzone_compensation=False)
    up, down = spec.tables()
    assert not up.any() and not down.any()


def test_top_speed_is_the_models_steady_speed_at_full_drive():
    # c 1.5 x correction 1.5 x (255 - 30) at the measuring position; down (255 - 15)
    up, down = SPEC.top_speed_bits_s(2100.0)
    assert up == pytest.approx(2.25 * 225, rel=1e-3)
    assert down == pytest.approx(-2.25 * 240, rel=1e-3)
    ups, downs = SPEC.top_speed_bits_s(np.array([500.0, 7500.0]))
    assert ups[1] > ups[0] and downs[1] > downs[0]  # down speeds < 0: slower near the top


@pytest.mark.parametrize(
    "kw",
    [
        {"deadzone_up_table_bits": (1.0,) * DZ_TABLE_N},
        {"deadzone_up_table_bits": (1.0,) * 5, "deadzone_down_table_bits": (0.0,) * 5},
        {"deadzone_up_table_bits": (300.0,) * DZ_TABLE_N,
         "deadzone_down_table_bits": (0.0,) * DZ_TABLE_N},
        {"deadzone_up_table_bits": (0.0,) * DZ_TABLE_N,
         "deadzone_down_table_bits": (1.0,) * DZ_TABLE_N},
    ],
)  # fmt: skip
def test_bad_tables_are_one_clear_error(kw):
    with pytest.raises(ConfigError, match="dead-zone table"):
        FeedForwardSpec(**kw)


def test_the_table_fixes_the_small_move_near_the_top_of_the_range(monkeypatch):
    """100 BITS down from 118 deg: the measured constant (-15 bits) is 63 bits short of the
    breakaway there, which the integrator must make up; with the table the move settles to
    +-0.05 deg in under half the time (the same plant, flexible with the delay, only the
    feed-forward's table taken away)."""
    top = int(float(ElevationLinkage(PROFILE).bits_from_elevation(118.0)))

    def settling_s():
        profile = load_profile()  # a fresh profile: the kernel's columns are packed anew
        loop = resolve_loop(profile, options={"plant": "flexible", "delay": True})
        move = Scenario.from_loop(loop, start_bits=top, target_bits=top - 100)
        sim = Simulator(profile)
        return sim.run_until_settled(move, band_deg=0.05).metrics.settling_abs_s

    with_table = settling_s()
    monkeypatch.setattr(FeedForwardSpec, "tables", lambda self: None)
    constants = settling_s()
    assert with_table < 0.6 * constants  # measured: 0.87 s against 2.00 s


def test_speed_caps_are_the_top_speed_less_the_margin():
    """k = (1 - 0.2) x 2.25; at the measuring position up 1.8 x (255 - 30), down 1.8 x (255 -
    15); never below A T; fixed point in whole 0.01 BITS/s (k x 100 = 180 exactly)."""
    k = speed_cap_coefficient(2.25, 0.2, False)
    assert k == pytest.approx(1.8)
    fx0, fx1 = fixed_format(0, 0.01), fixed_format(100, 0.01)
    assert speed_caps(k, 255.0, 30.0, -15.0, 20.0, fx0) == pytest.approx((405.0, 432.0))
    kx = speed_cap_coefficient(2.25, 0.2, True)
    assert speed_caps(kx, 255.0, 30.0, -15.0, 0.2, fx1) == (405.0, 432.0)
    assert speed_caps(k, 255.0, 255.0, -255.0, 20.0, fx0) == (20.0, 20.0)
    # a sign error in the down headroom (u_max - dz_down) would make lowering near the top
    # (dead zone -78) faster than at the measuring position
    assert speed_caps(k, 255.0, 0.0, -78.0, 20.0, fx0)[1] < 432.0


def _peak_planned_speed(profile, start, target, **opts):
    loop = resolve_loop(profile, options={"plant": "actuator", **opts})
    r = Simulator(profile).run_until_settled(
        Scenario.from_loop(loop, start_bits=start, target_bits=target)
    )
    d = np.asarray(r.desired_bits, float)
    return float(np.max(np.abs(np.diff(d)))) / loop.period_s


def test_the_plan_never_asks_more_than_the_capped_top_speed():
    """Lowering from near 118 deg, where gravity pushes the dish up: the planned speed stays
    below (1 - margin) x the model's top speed at the target (the fastest point of the way
    down: the top speed down grows as the dish comes down), well below the uncapped plan's."""
    lk = ElevationLinkage(PROFILE)
    start, target = int(float(lk.bits_from_elevation(117.0))), 5500
    margin = PROFILE.loop.speed_margin
    assert margin is not None
    capped = _peak_planned_speed(PROFILE, start, target)
    cap = (1 - margin) * -SPEC.top_speed_bits_s(float(target))[1]
    assert capped <= cap + 1e-6
    loose = _peak_planned_speed(load_profile(), start, target, speed_margin=0.0)
    assert loose > capped + 30.0


def test_a_speed_margin_needs_an_s_curve():
    with pytest.raises(ConfigError, match="speed-margin needs --trajectory scurve"):
        resolve_loop(PROFILE, options={"trajectory": "trapezoid", "speed_margin": 0.2})
    with pytest.raises(ConfigError, match="speed_margin must be within 0..0.9"):
        resolve_loop(PROFILE, options={"speed_margin": 1.5})


def test_the_stateful_block_takes_the_reading_when_the_spec_has_a_table():
    ff = FeedForward(FIXED)
    with pytest.raises(ConfigError, match="give position_bits"):
        ff.step(100.0, 0.0)
    # moving up at 7000 BITS the screw holds the aiding load: no dead-zone term (0 bits)
    up_high = ff.step(100.0, 0.0, position_bits=7000.0)
    up_low = ff.step(100.0, 0.0, position_bits=500.0)
    assert up_low - up_high == pytest.approx(FIXED.deadzone_bits_at(500.0)[0], abs=1.0)
