"""Friction and gravity consistent by construction; the self-locking screw jack (issue 13)."""

import numpy as np
import pytest

from _body_oracle import advance as _advance
from vsatctl.errors import ConfigError
from vsatctl.plant.friction import JackFriction, effective_band, stays_at_rest
from vsatctl.plant.lagrange import NonlinearDynamics

BITS_PER_M = 1024 * 100 / 2.54  # SPEC 4


@pytest.fixture(scope="module")
def jack(profile):
    return JackFriction.from_profile(profile)  # correction 1.5 ([loop]), self-locking


@pytest.fixture(scope="module")
def free_jack(profile):
    return JackFriction.from_profile(profile, back_drivable=True)


def test_friction_band_is_the_dead_zone_minus_gravity_at_its_position(jack, profile):
    # F_bit = KM Kamp / Rm * 1.5 = 556 * 0.0468 / 3.2 * 1.5 = 12.197 N (the armature at stall,
    # issue 24); gravity at 2100 BITS -86.45 N (Lagrange): band = 30 * 12.197 - 86.45 =
    # +279.47 N and -15 * 12.197 - 86.45 = -269.40 N, a nearly symmetric friction (22.9 / 22.1
    # bits): the thesis's asymmetry is gravity.
    assert jack.force_per_bit_n == pytest.approx(556 * 0.0468 / 3.2 * 1.5, rel=1e-12)
    assert jack.band_n == pytest.approx((279.47, -269.40), abs=0.01)
    one = JackFriction.from_profile(profile, correction=1.0)
    assert one.band_n == pytest.approx((157.50, -208.42), abs=0.01)
    off = JackFriction.from_profile(profile, gravity="off")
    assert off.band_n == pytest.approx((30 * 12.19725, -15 * 12.19725), abs=0.01)


@pytest.mark.parametrize("gravity", ["linkage", "constant", "off"])
@pytest.mark.parametrize("correction", [1.0, 1.5])
def test_dead_zone_at_its_position_is_the_measured_one_in_every_gravity_mode(
    profile, gravity, correction
):
    j = JackFriction.from_profile(profile, gravity=gravity, correction=correction)
    up, down = j.deadzone_bits(2100 / BITS_PER_M)
    assert (up, down) == pytest.approx((30.0, -15.0), abs=1e-9)


def test_elsewhere_the_asymmetry_follows_gravity(free_jack):
    # back-drivable: apparent dead zone = band - G(x); the width stays 45 bits, the centre moves
    # with gravity (SF1200: at 6000 BITS gravity extends, +247 N: up 2.6, down -42.4 bits).
    xs = np.array([1000, 2100, 4000, 6000, 7500]) / BITS_PER_M
    up, down = free_jack.deadzone_bits(xs)
    np.testing.assert_allclose(up - down, 45.0, rtol=1e-12)
    g = free_jack.gravity_n(xs)
    np.testing.assert_allclose(up, 30.0 - (g - g[1]) / free_jack.force_per_bit_n, rtol=1e-12)
    assert (up[3], down[3]) == pytest.approx((2.64, -42.36), abs=0.01)


def test_the_self_locking_jack_holds_at_118_deg_and_the_back_drivable_one_does_not(
    jack, free_jack, linkage
):
    # gravity at 118 deg: 695.4 N extending (Lagrange; the printed eq. 3.18 gives 791 N, the
    # issue's "790 N"), beyond the 280 N friction band
    g = jack.gravity_n(linkage.stroke_m(118.0))
    assert g == pytest.approx(695.4, abs=0.1)
    assert jack.holds(g) and not free_jack.holds(g)
    thesis = JackFriction.from_profile(
        jack.dynamics.profile,
        dynamics=NonlinearDynamics(jack.dynamics.profile, moment_arm="thesis-eq-3.18"),
    )
    assert thesis.gravity_n(linkage.stroke_m(118.0)) == pytest.approx(791.1, abs=0.1)
    # a self-locking jack holds up to its holding force (5560 N), not beyond
    assert jack.holds(np.array([-5560.0, 5559.0])).all()
    assert not jack.holds(5561.0)
    assert free_jack.holds(np.array([279.0, -269.0])).all()


def test_effective_band_and_rest_rule():
    up, down, hold = 280.0, -270.0, 5560.0
    assert effective_band(695.0, up, down, hold, True) == (695.0, -270.0)
    assert effective_band(695.0, up, down, hold, False) == (280.0, -270.0)
    assert effective_band(6000.0, up, down, hold, True) == (280.0, -270.0)  # overload slips
    assert stays_at_rest(0.0, 695.0, up, down, hold, True)
    assert not stays_at_rest(0.0, 695.0, up, down, hold, False)
    # the motor still moves it: against the load it needs friction + load, with it any drive
    assert stays_at_rest(-964.0, 695.0, up, down, hold, True)
    assert not stays_at_rest(-966.0, 695.0, up, down, hold, True)
    assert not stays_at_rest(1.0, 695.0, up, down, hold, True)
    assert stays_at_rest(366.0, -86.0, up, down, hold, True)  # the stall at 2100 BITS
    assert not stays_at_rest(367.0, -86.0, up, down, hold, True)


def test_a_dead_zone_smaller_than_gravity_is_refused(profile):
    # 5 bits up (61 N) cannot be friction + the 86 N of gravity at 2100 BITS
    bad = profile.replace(friction={"deadzone_up_bits": 5.0})
    with pytest.raises(ConfigError, match="does not straddle"):
        JackFriction.from_profile(bad)
    with pytest.raises(ConfigError, match="gravity must be"):
        JackFriction.from_profile(profile, gravity="on")


# --- a standalone closed-loop check (test oracle: a minimal P loop on the new physics) ---------
def _p_loop(jack, start_bits, target_bits, kp=1.0, duration_s=10.0, n_sub=10):
    prm, band = jack.dynamics.params, jack.band_n
    x, v, u = start_bits / BITS_PER_M, 0.0, 0.0
    hi = jack.dynamics.linkage.mechanical_stroke_range_m[1]
    for _ in range(int(duration_s / 0.01)):
        meas = round(x * BITS_PER_M)
        u = max(-255.0, min(255.0, float(round(kp * (target_bits - meas)))))
        for _ in range(n_sub):
            x, v = _advance(
                x,
                v,
                u * jack.force_per_bit_n,
                0.01 / n_sub,
                prm,
                band,
                jack.holding_force_n,
                jack.self_locking,
            )
            if x >= hi:
                x, v = hi, 0.0
    return u, x * BITS_PER_M


@pytest.mark.parametrize("locking", [True, False])
def test_p_control_stall_at_2100_bits_gives_plus_30_minus_15(profile, locking):
    # thesis 3.2.3 (Fig. 3.12): an uncompensated P loop stalls with u ~ +30 up, ~ -15 down at
    # about 2100 BITS; reproduced within +-1 bit with the linkage gravity on (issue 13).
    j = JackFriction.from_profile(profile, back_drivable=not locking)
    u_up, pos_up = _p_loop(j, 2000, 2130)
    u_down, pos_down = _p_loop(j, 2200, 2085)
    assert u_up == pytest.approx(30, abs=1) and abs(pos_up - 2100) <= 2
    assert u_down == pytest.approx(-15, abs=1) and abs(pos_down - 2100) <= 2


def test_p_control_stall_elsewhere_follows_gravity(free_jack):
    # at ~6000 BITS the apparent dead zone is +2.7 / -42.3 bits (gravity now extends)
    u_up, _ = _p_loop(free_jack, 5950, 6003)
    u_down, _ = _p_loop(free_jack, 6050, 5958)
    assert u_up == pytest.approx(2.7, abs=1)
    assert u_down == pytest.approx(-42.3, abs=1)


def test_a_20_s_hold_at_118_deg_with_no_drive(jack, free_jack, linkage):
    # issue 13: a 20-s hold at 118 deg with no drive moves < 1 BIT (self-locking); the
    # back-drivable jack drifts up under 695 N (about 76 BITS/s) to the mechanical end
    start = linkage.bits_from_elevation(118.0)
    prm = jack.dynamics.params
    for j, moves in ((jack, False), (free_jack, True)):
        x, v = start / BITS_PER_M, 0.0
        for _ in range(20000):
            x, v = _advance(x, v, 0.0, 0.001, prm, j.band_n, j.holding_force_n, j.self_locking)
            x = min(x, linkage.mechanical_stroke_range_m[1])
        drift = x * BITS_PER_M - start
        assert (drift > 500) if moves else (abs(drift) < 1)


def test_counting_gravity_twice_would_fail_the_stall_test(jack):
    # negative control: the raw dead zone as friction with the linkage gravity on top (the bug
    # issue 13 found in montecarlo) stalls at about +37 / -8 bits instead of +30 / -15
    from dataclasses import replace

    twice = replace(
        jack, friction_up_n=30 * jack.force_per_bit_n, friction_down_n=-15 * jack.force_per_bit_n
    )
    assert _p_loop(twice, 2000, 2140)[0] == pytest.approx(37, abs=1)
    assert _p_loop(twice, 2200, 2092)[0] == pytest.approx(-8, abs=1)
