"""The positioner behind vsatctl serve: the simulator's elevation loop, the assumed azimuth
servo, the commands, and the real-time driver."""

import asyncio
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vsatctl import Scenario, Simulator
from vsatctl.errors import ConfigError, OutOfRangeError, ProfileError
from vsatctl.loop import resolve_loop
from vsatctl.server import AzimuthServo, AzimuthSpec, Positioner, PositionerBackend, RealTimeDriver
from vsatctl.server import rotctld as r
from vsatctl.sim.kernel.schema import P


@pytest.fixture
def pos(profile):
    return Positioner(profile)


def run_until(pos, cond, max_s):
    n = int(round(max_s / pos.T))
    for _ in range(n):
        pos.step()
        if cond():
            return pos.time_s
    return math.nan


def test_it_starts_at_the_park_position(pos, profile):
    assert (pos.azimuth_deg, pos.elevation_deg) == pytest.approx(
        (profile.park.azimuth_deg, profile.park.elevation_deg),
        abs=0.01,  # on a whole count
    )
    assert pos.loop.position_bits == pos.loop.stroke_m * pos.linkage.units.bits_per_m
    assert not pos.moving and pos.limits_deg == (0.0, 360.0, 11.6, 118.0)


def test_the_elevation_is_the_simulators_prediction_exactly(pos, profile):
    # the server runs the profile's [loop] (the beyond-PI loop of the SF1200, correction 1.5)
    lk = pos.linkage
    start = float(round(lk.bits_from_elevation(profile.park.elevation_deg)))  # at rest on a count
    target = float(lk.bits_from_elevation(40.0))
    # issue 13: the daemon's loop is the profile's [loop], its shaper included
    scenario = Scenario(
        start_bits=start, target_bits=target, **resolve_loop(profile).scenario_fields(),
        duration_s=12.0,
    )
    result = Simulator(profile).run(scenario)
    pos.set_position(120.0, 40.0)
    n = len(result.time_s) - 1
    els = []
    for _ in range(n):
        pos.step()
        els.append(pos.elevation_deg)
    # sample k of the simulation is the state at t_k, after k periods
    np.testing.assert_allclose(els, result.elevation_deg[1:], rtol=0, atol=1e-12)
    assert pos.elevation_deg == pytest.approx(40.0, abs=0.05)


def test_convergence_to_40_degrees(pos):
    pos.set_position(120.0, 40.0)
    t_half = run_until(pos, lambda: abs(pos.elevation_deg - 40.0) <= 0.5, 20.0)
    assert 3.0 < t_half < 7.0  # 20 -> 40 deg: ~1500 BITS at 350 BITS/s
    t_az = run_until(pos, lambda: not pos.azimuth.moving, 40.0)
    assert pos.azimuth_deg == 120.0 and t_az < 30.0
    run_until(pos, lambda: not pos.moving_el, 20.0)
    assert pos.elevation_deg == pytest.approx(40.0, abs=0.03)  # one BIT ~ 0.012 deg here


@pytest.mark.parametrize(
    "az, el",
    [
        (120.0, 5.0),
        (120.0, 11.59),
        (120.0, 118.01),
        (-0.1, 40.0),
        (360.1, 40.0),
        (math.nan, 40.0),
        (120.0, math.inf),
    ],
)
def test_targets_outside_the_limits_are_refused_and_change_nothing(pos, az, el):
    before = (pos.loop.target_bits, pos.azimuth.target_deg, pos.target_el_deg)
    with pytest.raises(OutOfRangeError):
        pos.set_position(az, el)
    assert (pos.loop.target_bits, pos.azimuth.target_deg, pos.target_el_deg) == before


def test_the_limits_are_inclusive(pos):
    pos.set_position(360.0, 118.0)
    pos.set_position(0.0, 11.6)


def test_moving_up_never_drives_towards_the_lock(pos):
    lk = pos.linkage
    pos.move(r.ROT_MOVE_UP, 100)
    assert pos.target_el_deg == 118.0 and pos.loop.target_bits <= lk.bits_from_elevation(118.0)
    peak = 0.0
    for _ in range(int(40 / pos.T)):
        pos.step()
        peak = max(peak, pos.loop.stroke_m)
    # the loop overshoots the 7000-BITS move by ~30 BITS (0.85 deg), as the simulator says;
    # the lock (0.2017 m, less the 0.5 mm margin) stays 13 mm away
    assert peak < lk.lock_stroke_m - lk.profile.linkage.lock_margin_m - 0.01
    assert lk.elevation_deg(peak, limits="mechanical") < 118.0 + 1.0
    assert pos.elevation_deg == pytest.approx(118.0, abs=0.1)


def test_move_drives_each_axis_to_its_end_at_the_given_speed(pos):
    pos.move(r.ROT_MOVE_LEFT, 50)
    assert pos.azimuth.target_deg == 0.0
    run_until(pos, lambda: False, 30.0)
    assert max(abs(pos.azimuth.velocity_deg_s), 0) <= 1.5 + 1e-9  # 50 % of 3 deg/s
    pos.move(r.ROT_MOVE_RIGHT, -1)  # -1: the speed level (100 %)
    assert pos.azimuth.target_deg == 360.0 and pos.azimuth.rate_scale == 1.0
    pos.move(r.ROT_MOVE_DOWN, 100)
    assert pos.target_el_deg == 11.6
    with pytest.raises(ConfigError):
        pos.move(3, 50)


def test_stop_decelerates_both_axes_with_the_configured_deceleration(pos, profile):
    pos.set_position(0.0, 100.0)
    run_until(pos, lambda: abs(pos.azimuth.velocity_deg_s) >= 3.0, 10.0)
    run_until(pos, lambda: False, 5.0)
    v = pos.azimuth.velocity_deg_s
    p0 = pos.azimuth_deg
    assert v == pytest.approx(-3.0)
    el_v0 = pos.loop.velocity_bits_s
    assert el_v0 > 200
    here = pos.loop.position_bits
    pos.stop()
    d = profile.azimuth.decel_deg_s2
    assert pos.azimuth.target_deg == pytest.approx(p0 - v * v / (2 * d))
    t = run_until(pos, lambda: not pos.moving, 20.0)
    assert t < 40.0
    assert pos.azimuth_deg == pytest.approx(p0 - v * v / (2 * d), abs=1e-9)
    # the elevation plan braked at once: it rests at most its own stopping distance past the
    # plan's inner position, which leads the reading by the S-curve's window and the shaper's
    # delay (each at most v T a period): v^2 / (2 A) + (N + shaper history) v T
    stop_bits = pos.loop.target_bits
    tr = resolve_loop(profile).trajectory
    n = tr.scurve().window(pos.T) + int(pos.loop._f[P.SH_LEN])
    reach = el_v0**2 / (2 * tr.accel_bits_s2) + n * el_v0 * pos.T
    assert 0 < stop_bits - here < reach
    assert not pos.moving and pos.target_el_deg < 100.0
    assert pos.loop.position_bits == pytest.approx(stop_bits, abs=1.0)


def test_park_returns_to_the_park_position(pos, profile):
    pos.set_position(100.0, 60.0)
    run_until(pos, lambda: False, 5.0)
    pos.park()
    run_until(pos, lambda: not pos.moving and pos.time_s > 10, 60.0)
    assert pos.azimuth_deg == profile.park.azimuth_deg
    assert pos.elevation_deg == pytest.approx(profile.park.elevation_deg, abs=0.05)


def test_the_same_target_does_not_restart_the_move(pos):
    pos.set_position(120.0, 40.0)
    run_until(pos, lambda: False, 1.0)
    tr = pos.loop.trajectory
    p, v = tr.position, tr.velocity
    pos.set_position(120.0, 40.0)  # Gpredict re-sends its target
    assert (tr.position, tr.velocity) == (p, v) and v > 0


def test_the_speed_level_scales_both_rate_limits(pos):
    pos.set_speed(50)
    pos.set_position(90.0, 60.0)
    tr = pos.trajectory_spec  # the profile's: both of the S-curve's speeds halve
    assert pos.loop.trajectory.spec.vmax_bits_s == tr.vmax_bits_s / 2
    assert pos.loop.trajectory.spec.vmax_down_bits_s == tr.vmax_down_bits_s / 2
    run_until(pos, lambda: False, 20.0)
    assert abs(pos.azimuth.velocity_deg_s) <= 1.5 + 1e-12
    with pytest.raises(ConfigError):
        pos.set_speed(0)


def test_status_flags(pos):
    assert pos.status_flags() == 0
    pos.set_position(200.0, 40.0)
    pos.step(10)
    flags = r.format_status(pos.status_flags())
    assert flags == "MOVING MOVING_AZ MOVING_RIGHT MOVING_EL MOVING_UP "
    pos.set_position(0.0, 11.6)
    run_until(pos, lambda: not pos.moving and pos.time_s > 1, 200.0)
    assert r.format_status(pos.status_flags()) == "LIMIT_DOWN LIMIT_LEFT "


def test_a_park_position_outside_the_limits_is_a_config_error(profile):
    with pytest.raises(ConfigError, match="park elevation_deg"):
        Positioner(profile.replace(park={"elevation_deg": 5.0}))
    with pytest.raises(ConfigError, match="park azimuth_deg"):
        Positioner(profile.replace(park={"azimuth_deg": 400.0}))
    with pytest.raises(ConfigError, match="start elevation_deg"):
        Positioner(profile, start_deg=(10.0, 200.0))


def test_the_backend_maps_refusals_to_hamlib_codes(pos):
    b = PositionerBackend(pos)
    assert b.set_position(120.0, 5.0) == -1
    assert b.set_position(120.0, 40.0) == 0
    assert b.move(3, 10) == -1 and b.move(2, 10) == 0
    assert b.set_speed(101) == -1 and b.set_speed(30) == 0 and b.get_speed() == 30
    assert b.stop() == 0 and b.park() == 0 and b.reset(1) == 0


# --- the assumed azimuth servo --------------------------------------------------------------
SPEC = AzimuthSpec(0.0, 360.0, 3.0, 2.0, 2.0)


def test_the_azimuth_servo_is_a_trapezoid():
    s = AzimuthServo(SPEC, 180.0, 0.01)
    s.command(120.0)
    vs = []
    while s.moving:
        s.step()
        vs.append(s.velocity_deg_s)
    assert s.position_deg == 120.0 and s.velocity_deg_s == 0.0
    t = len(vs) * 0.01
    # 60 deg at 3 deg/s with 2 deg/s^2 ramps: 60/3 + 3/2 = 21.5 s
    assert t == pytest.approx(21.5, abs=0.05)
    assert min(vs) == pytest.approx(-3.0)


@settings(max_examples=60, deadline=None)
@given(
    start=st.floats(0, 360),
    moves=st.lists(
        st.tuples(st.floats(0, 360), st.integers(1, 800), st.floats(0.05, 1.0)),
        min_size=1,
        max_size=6,
    ),
)
def test_the_azimuth_servo_respects_its_limits_whatever_it_is_told(start, moves):
    s = AzimuthServo(SPEC, start, 0.01)
    for target, steps, scale in moves:
        s.command(target, scale)
        for _ in range(steps):
            v0 = s.velocity_deg_s
            s.step()
            assert 0.0 <= s.position_deg <= 360.0
            assert abs(s.velocity_deg_s) <= 3.0 * max(scale, 1.0) + 1e-9
            assert abs(s.velocity_deg_s - v0) <= 2.0 * 0.01 + 1e-9
        if steps > 0 and abs(s.velocity_deg_s) > 3.0 * scale + 1e-9:
            pass  # still braking from an earlier, faster move
    # it always arrives, without overshoot, and stays
    s.command(s.position_deg if s.velocity_deg_s == 0 else s.target_deg)
    tgt = s.target_deg
    for _ in range(int(400 / 0.01)):
        s.step()
        if not s.moving:
            break
    assert not s.moving and s.position_deg == tgt


def test_azimuth_servo_refuses_targets_outside_its_limits():
    s = AzimuthServo(SPEC, 10.0, 0.01)
    for bad in (-1.0, 360.5, math.nan):
        with pytest.raises(OutOfRangeError):
            s.command(bad)


# --- real time ------------------------------------------------------------------------------
def test_the_driver_runs_speed_periods_per_period_of_wall_time(pos):
    d = RealTimeDriver(pos, speed=20.0)
    assert d.run_due(0.1) == 200  # 0.1 s of wall time at x20 = 2 s = 200 periods
    assert d.run_due(0.1) == 0
    assert d.run_due(0.105) == 10
    assert pos.time_s == pytest.approx(2.1)


def test_the_driver_forgets_lag_beyond_its_limit(pos):
    d = RealTimeDriver(pos, speed=1.0, max_lag_s=0.5)
    assert d.run_due(10.0) == 50 and d.dropped_s == pytest.approx(9.5)
    assert d.run_due(10.01) == 1


def test_the_driver_keeps_real_time_in_an_event_loop(pos):
    async def main():
        d = RealTimeDriver(pos, speed=10.0)
        stop = asyncio.Event()
        task = asyncio.create_task(d.run(stop))
        await asyncio.sleep(0.3)
        stop.set()
        await task
        return d

    d = asyncio.run(main())
    # 0.3 s at x10 = 3 s = 300 periods (timer slack aside); ticks every ~10 ms, not spinning
    assert 250 <= d.steps <= 330 and d.ticks <= 40


def test_the_driver_refuses_a_bad_speed(pos):
    for bad in (0.0, -1.0, math.nan, 5000.0):
        with pytest.raises(ConfigError):
            RealTimeDriver(pos, speed=bad)


# --- the profile sections of the server ---------------------------------------------------
def test_the_profile_sections_are_validated_by_dotted_name(profile):
    with pytest.raises(ProfileError, match=r"min_deg \(400\) must be below max_deg"):
        profile.replace(azimuth={"min_deg": 400.0})
    with pytest.raises(ProfileError, match=r"azimuth\.max_rate_deg_s"):
        profile.replace(azimuth={"max_rate_deg_s": -1.0})
    with pytest.raises(ProfileError, match=r"server\.plant"):
        profile.replace(server={"plant": "magic"})
    with pytest.raises(ProfileError, match=r"park\.elevation_deg"):
        profile.replace(park={"elevation_deg": math.nan})


def test_a_profile_without_the_server_sections_gets_the_documented_defaults(tmp_path):
    # issue 30: a file states every section unless it names those taking their defaults
    import tomllib

    from vsatctl import load_profile
    from vsatctl.profile import builtin_profile_text

    data = tomllib.loads(builtin_profile_text())
    for section in ("azimuth", "park", "server"):
        del data[section]
    lines = ['defaults = ["azimuth", "park", "server"]']
    for section, fields in data.items():
        lines.append(f"[{section}]")
        lines += [f"{k} = {v!r}".replace("'", '"') for k, v in fields.items()]
    path = tmp_path / "old.toml"
    text = "\n".join(lines) + "\n"  # TOML booleans ([loop], [dynamics]) are lower case
    path.write_text(text.replace("= True", "= true").replace("= False", "= false"))
    old, new = load_profile(path), load_profile()
    assert (old.azimuth, old.park, old.server) == (new.azimuth, new.park, new.server)
    path.write_text(path.read_text().split("\n", 1)[1])  # without defaults: refused
    with pytest.raises(ProfileError, match=r"missing sections \[azimuth\], \[park\], \[server\]"):
        load_profile(path)


def test_another_azimuth_range_is_advertised_and_enforced(profile):
    p = profile.replace(azimuth={"min_deg": -180.0, "max_deg": 540.0})
    backend = PositionerBackend(Positioner(p))
    assert (backend.min_az, backend.max_az) == (-180.0, 540.0)
    assert backend.set_position(500.0, 40.0) == 0 and backend.set_position(541.0, 40.0) == -1


def test_simulate_with_no_options_is_the_serve_move(profile, capsys):
    # issue 13: one set of defaults. `vsatctl simulate --from 1000 --to 4000 --json` and the
    # daemon's move 1000 -> 4000 are the same loop (the profile's [loop]) and the same run,
    # bit for bit, period by period
    import json

    from vsatctl.cli.main import main

    assert main(["simulate", "--from", "1000", "--to", "4000", "--json"]) in (0, None)
    cli = json.loads(capsys.readouterr().out)
    lk = Simulator(profile).linkage
    pos = Positioner(
        profile, start_deg=(180.0, float(lk.elevation_deg(1000 / lk.units.bits_per_m)))
    )
    assert pos.loop.position_bits == 1000.0
    lp = resolve_loop(profile)
    sc = pos.scenario
    assert (sc.controller, sc.trajectory, sc.plant, sc.effects, sc.shaper) == (
        lp.controller, lp.trajectory, lp.plant, lp.effects, lp.shaper
    )  # fmt: skip
    ref = Simulator(profile).run_until_settled(sc.replace(target_bits=4000.0, label=""))
    pos.loop.command(4000.0)
    got = np.array([pos.loop.step().position_bits for _ in range(ref.time_s.size)])
    assert np.array_equal(got, ref.position_bits)
    for key in ("final_bits", "overshoot_pct", "settling_time_s", "peak_u_bits", "settled"):
        assert cli[key] == getattr(ref.metrics, key), key
    assert cli["settled"] and cli["final_error_bits"] == 0.0


def test_a_new_target_mid_move_continues_the_s_curve(pos):
    # Gpredict re-aims every second while tracking: an S-curve in motion is retargeted, not
    # restarted from rest (the firmware's vsat_loop_retarget does the same)
    pos.set_position(120.0, 60.0)
    run_until(pos, lambda: False, 2.0)
    tr = pos.loop.trajectory
    v0 = tr.velocity
    assert v0 > 300
    pos.set_position(120.0, 62.0)
    pos.step()
    assert tr.velocity >= v0 - pos.profile.loop.accel_bits_s2 * pos.T  # at most one A T less
    t = run_until(pos, lambda: not pos.moving, 30.0)
    assert t < 30.0 and pos.elevation_deg == pytest.approx(62.0, abs=0.05)
