"""Closed-loop simulator: ideal runs against python-control, SPEC 10 behaviours, each effect."""

import math

import control
import numpy as np
import pytest

from vsatctl.control import ControllerSpec, TrajectorySpec
from vsatctl.errors import ConfigError, OutOfRangeError
from vsatctl.plant import Disturbances, HardwareEffects
from vsatctl.sim import Scenario, Simulator

PI_24_5 = ControllerSpec("pi", kp=2.4, ki=5)
TRAP_350 = TrajectorySpec(350, 350)
CORR = HardwareEffects(correction=1.5)


@pytest.fixture(scope="module")
def sim():
    return Simulator()


def _discrete_loop(controller_tf_z, t_s):
    plant = control.sample_system(control.tf([30.0], [1.0, 20.0, 0.0]), t_s, method="zoh")
    return control.feedback(plant * controller_tf_z, 1)


@pytest.mark.parametrize("kp, ki", [(5, 25), (1.45, 2), (2.4, 5)])
def test_ideal_pi_step_equals_python_control_forced_response(sim, kp, ki):
    # Issue 3: --ideal against forced_response of the same discrete loop, <= 0.5 BITS.
    sc = Scenario(
        1000,
        1100,
        ControllerSpec("pi", kp=kp, ki=ki),
        effects=HardwareEffects.ideal(),
        duration_s=5.0,
    )
    r = sim.run(sc)
    from vsatctl.control import build_controller

    loop = _discrete_loop(build_controller(sc.controller).discrete_tf(), 0.01)
    _, y = control.forced_response(loop, T=r.time_s, U=np.full(r.time_s.size, 100.0))
    assert np.max(np.abs(r.position_bits - 1000 - y)) <= 0.5


def test_ideal_trajectory_run_equals_python_control(sim):
    sc = Scenario(1000, 4000, PI_24_5, TRAP_350, effects=HardwareEffects.ideal())
    r = sim.run(sc)
    from vsatctl.control import build_controller

    loop = _discrete_loop(build_controller(PI_24_5).discrete_tf(), 0.01)
    _, y = control.forced_response(loop, T=r.time_s, U=r.desired_bits - 1000)
    assert np.max(np.abs(r.position_bits - 1000 - y)) <= 0.5


def test_issue_3_done_when_large_move_with_trajectory(sim):
    # Issue 3 "Done when": overshoot < 2 %, settling < 13 s, |steady-state error| <= 5 BITS.
    # SPEC 10 (hardware): < 12 s, < 1 % overshoot, zero steady-state error.
    m = sim.run(Scenario(1000, 4000, PI_24_5, TRAP_350, effects=CORR)).metrics
    assert m.overshoot_pct < 2.0
    assert m.settling_time_s < 12.0
    assert abs(m.steady_state_error_bits) <= 5
    assert m.saturated_s == 0.0


def test_without_trajectory_the_large_move_saturates_and_overshoots_more(sim):
    with_traj = sim.run(Scenario(1000, 4000, PI_24_5, TRAP_350, effects=CORR)).metrics
    m = sim.run(Scenario(1000, 4000, PI_24_5, None, effects=CORR)).metrics
    assert m.saturated_s > 5.0 and m.peak_u_bits > 1000
    assert m.overshoot_pct > with_traj.overshoot_pct + 10


def test_small_move_with_trajectory_overshoots_about_16_percent_and_arrives_by_4_s(sim):
    # SPEC 10: 100-BITS move settles ~4 s with ~16 % overshoot (tolerance +/- 5 points).  The
    # model then hunts by a few BITS (PI + stiction limit cycle) -- checked separately below.
    r = sim.run(Scenario(1000, 1100, PI_24_5, TRAP_350, effects=CORR))
    assert r.metrics.overshoot_pct == pytest.approx(16, abs=5)
    inside = np.abs(r.position_bits - 1100) <= 2  # the 2 % band of a 100-BITS move
    i4 = np.searchsorted(r.time_s, 4.0)
    assert inside[i4 : i4 + 300].all()  # within the band from 4 s for at least 3 s


def test_pi_1_45_2_reaches_zero_error_late_and_the_stall_stop_leaves_it_short(sim):
    # SPEC 10: Kp 1.45, Ki 2, 100-BITS step with dead zone and friction: zero steady-state error
    # only after ~6 s on hardware; with the stall stop on it stops short.  The model is slower
    # (it stalls 2 BITS short at ~4 s and creeps in a BIT at a time as the integral builds, at
    # rest at zero error from ~17 s): tested as "not within 5 s, within 20 s".
    spec = ControllerSpec("pi", kp=1.45, ki=2)
    r = sim.run(Scenario(1000, 1100, spec, duration_s=20))
    at_zero = r.error_bits == 0
    rest = [k for k in range(len(at_zero) - 100) if at_zero[k : k + 100].all()]
    assert rest and 5.0 < r.time_s[rest[0]] < 20.0
    stalled = sim.run(
        Scenario(1000, 1100, spec, effects=HardwareEffects(stall_stop_s=1.0), duration_s=20)
    )
    assert np.isfinite(stalled.metrics.stalled_at_s)
    assert stalled.metrics.steady_state_error_bits != 0
    after = stalled.time_s > stalled.metrics.stalled_at_s
    assert np.all(stalled.u_applied_bits[after] == 0)


def test_deadzone_leaves_a_p_controller_with_an_error_that_pi_removes(sim):
    # P control: the actuator stalls once Kp |e| falls inside the +30/-15 breakaway band.
    # issue 13: a stalled run is not settled (outside its 4-BIT band): it reports its
    # final_error_bits, and no steady-state error
    p = sim.run(Scenario(1000, 1200, ControllerSpec("p", kp=1.0), duration_s=10)).metrics
    assert 5 <= abs(p.final_error_bits) <= 30
    assert not p.settled and math.isnan(p.steady_state_error_bits)
    ideal_p = sim.run(
        Scenario(
            1000, 1200, ControllerSpec("p", kp=1.0), effects=HardwareEffects.ideal(), duration_s=10
        )
    ).metrics
    assert abs(ideal_p.steady_state_error_bits) < 0.5
    pi = sim.run(Scenario(1000, 1200, ControllerSpec("pi", kp=1.0, ki=2.0), duration_s=20))
    assert np.min(np.abs(pi.error_bits[200:])) == 0  # the integral drives the error to zero


def test_saturation_clips_the_applied_input(sim):
    r = sim.run(Scenario(1000, 4000, PI_24_5, None))
    assert np.max(np.abs(r.u_applied_bits)) == 255
    r2 = sim.run(
        Scenario(1000, 4000, PI_24_5, None, effects=HardwareEffects(saturation=False), duration_s=3)
    )
    assert np.max(np.abs(r2.u_applied_bits)) > 1000


@pytest.mark.parametrize(
    "dist",
    [
        Disturbances(wind_m_s=7.0),
        Disturbances(wind_m_s=15.0),
        Disturbances(load_kg=14.0, load_at="reflector"),
        Disturbances(load_kg=7.0, load_at="feedhorn"),
        Disturbances(wind_m_s=7.0, gust_m_s=3.0, gust_period_s=3.0),
    ],
    ids=["wind 7", "wind 15", "14 kg reflector", "7 kg feedhorn", "gusts"],
)
def test_disturbances_are_rejected(sim, dist):
    # Thesis 4.2.4: the PI loop recovers from loads and normal and strong wind.
    r = sim.run(
        Scenario(2000, 3000, PI_24_5, TRAP_350, effects=CORR, disturbances=dist, duration_s=20)
    )
    assert abs(r.metrics.steady_state_error_bits) <= 10
    assert np.all(np.isfinite(r.position_bits))


def test_stiction_holds_against_normal_wind_but_strong_wind_pushes_the_antenna(sim):
    # Re-derived for issue 13: the wind is 1/2 rho V^2 c_d A (was without the 1/2) as a torque
    # about the elevation axis (lever 0.14 m) through dtheta1/dx: at 2000 BITS (36 deg) 45.5 N
    # at 7 m/s, 209 N at 15 m/s, 581 N at 25 m/s; and the jack is self-locking by default.
    # Back-drivable: 7 and 15 m/s stay inside the 244 N / -122 N breakaway (held), 25 m/s
    # pushes; the self-locking jack holds even 25 m/s (581 N < its 5560 N holding force).
    def peak_error(v, back_drivable=True):
        fx = HardwareEffects(back_drivable=back_drivable)
        d = Disturbances(wind_m_s=v)
        r = sim.run(Scenario(2000, 2000, PI_24_5, None, effects=fx, disturbances=d, duration_s=5))
        return np.max(np.abs(r.error_bits))

    assert peak_error(25.0) > 2 and peak_error(15.0) == peak_error(7.0) == peak_error(0.0) == 0
    assert peak_error(25.0, back_drivable=False) == 0


def test_external_force_series_disturbs_and_recovers(sim):
    # issue 13: the 600 N pulse is far below the self-locking jack's holding force (held, no
    # error); the back-drivable jack is pushed and recovers
    d = Disturbances(force_time_s=(1.0, 1.01, 2.0, 2.01), force_n=(0.0, 600.0, 600.0, 0.0))
    free = HardwareEffects(back_drivable=True)
    r = sim.run(Scenario(3000, 3000, PI_24_5, None, effects=free, disturbances=d, duration_s=10))
    assert np.max(np.abs(r.error_bits)) > 2
    assert abs(r.metrics.final_error_bits) <= 3  # 1 BIT off: outside the 0.5-BIT hold band
    held = sim.run(Scenario(3000, 3000, PI_24_5, None, disturbances=d, duration_s=10))
    assert np.max(np.abs(held.error_bits)) == 0


@pytest.mark.parametrize("plant", ["actuator", "linearized", "nonlinear", "flexible"])
def test_every_plant_runs_the_large_move(sim, plant):
    m = sim.run(Scenario(1000, 4000, PI_24_5, TRAP_350, plant=plant, effects=CORR)).metrics
    assert m.overshoot_pct < 3 and m.settling_time_s < 13


def test_flexible_plant_rings_the_feedhorn_at_16_rad_s(sim):
    # SPEC 10: moving down from ~66 deg with a slow acceleration excites the 16 rad/s mode.
    start = sim.linkage.bits_from_elevation(66.0)
    r = sim.run(
        Scenario(start, 2000, PI_24_5, TrajectorySpec(350, 100), plant="flexible", effects=CORR)
    )
    q = r.feedhorn_deflection_mm
    assert np.max(np.abs(q)) > 0.01
    spec = np.abs(np.fft.rfft(q - q.mean()))
    f = np.fft.rfftfreq(q.size, 0.01) * 2 * np.pi
    ring = f > 5.0  # above the quasi-static part (q follows -x''/wn^2)
    assert f[ring][np.argmax(spec[ring])] == pytest.approx(16.0, abs=1.0)


def test_actuator_never_passes_its_end_stop(sim):
    top = sim.linkage.mechanical_stroke_range_m[1] * sim.linkage.units.bits_per_m
    r = sim.run(
        Scenario(
            7000,
            7546,
            ControllerSpec("p", kp=1000.0),
            None,
            effects=HardwareEffects(saturation=False, current_limit=False),
            duration_s=5,
        )
    )
    assert np.max(r.position_bits) <= round(top)
    stroke = r.position_bits / sim.linkage.units.bits_per_m
    assert np.max(stroke) < sim.linkage.lock_stroke_m


def test_fixed_point_controller_stays_close_to_float(sim):
    a = sim.run(Scenario(1000, 4000, PI_24_5, TRAP_350, effects=CORR)).position_bits
    b = sim.run(
        Scenario(
            1000, 4000, ControllerSpec("pi", kp=2.4, ki=5, fixed_point=True), TRAP_350, effects=CORR
        )
    ).position_bits
    assert np.max(np.abs(a - b)) <= 5


def test_delay_and_correction_change_the_response(sim):
    base = sim.run(Scenario(1000, 1100, PI_24_5, effects=HardwareEffects.ideal())).metrics
    late = sim.run(
        Scenario(1000, 1100, PI_24_5, effects=HardwareEffects.ideal().replace(delay=True))
    ).metrics
    assert late.overshoot_pct > base.overshoot_pct
    # the correction gain scales the drive: the saturated actuator runs 1.5x faster
    # (SPEC 10: c * 255 ~ 380 BITS/s vs 450-500 on the hardware)
    slow = sim.run(Scenario(1000, 4000, PI_24_5, duration_s=5))
    fast = sim.run(Scenario(1000, 4000, PI_24_5, effects=CORR, duration_s=5))
    v0, v1 = np.max(slow.velocity_bits_s), np.max(fast.velocity_bits_s)
    assert v0 == pytest.approx(30 * 255 / 20 - 30 * 30 / 20, rel=0.02)  # (u - deadzone) c
    assert v1 / v0 == pytest.approx(1.5, rel=0.03)


def test_moves_in_degrees_go_through_the_inverse_kinematics(sim):
    sc = Scenario.from_degrees(
        23.4, 60.4, sim.linkage, controller=PI_24_5, trajectory=TRAP_350, effects=CORR
    )
    assert sc.start_bits == pytest.approx(1000, abs=1) and sc.target_bits == pytest.approx(
        3999, abs=1
    )
    r = sim.run(sc)
    assert r.elevation_deg[-1] == pytest.approx(60.4, abs=0.05)


def test_scalar_metrics_and_series_lengths(sim):
    r = sim.run(Scenario(1000, 1100, PI_24_5, TRAP_350, duration_s=3))
    n = 301
    for k, v in r.series().items():
        assert v.shape == (n,), k
    assert np.all(np.isfinite(r.position_bits))


@pytest.mark.parametrize(
    "kw, err, message",
    [
        (
            {"target_bits": 9000},
            OutOfRangeError,
            r"target_bits must be within 158\.1\.\.7546\.5 BITS",
        ),
        ({"start_bits": 10}, OutOfRangeError, "operating range 11.6..118 deg"),
        ({"duration_s": -1}, ConfigError, "duration_s must be within"),
        ({"target_bits": float("nan")}, ConfigError, "finite"),
        ({"plant": "rigid"}, ConfigError, "plant must be one of"),
        ({"plant_dt_s": 0.5}, ConfigError, "plant_dt_s"),
    ],
)
def test_bad_scenarios_are_refused(sim, kw, err, message):
    with pytest.raises(err, match=message):
        sim.run(Scenario(**kw))


def test_closed_loop_stepping_equals_the_run(sim):
    sc = Scenario(1000, 1400, PI_24_5, TRAP_350, duration_s=3)
    r = sim.run(sc)
    loop = sim.loop(sc)
    pos = [loop.step().position_bits for _ in range(len(r.time_s))]
    assert np.array_equal(pos, r.position_bits)


def test_closed_loop_command_and_stop(sim):
    loop = sim.loop(Scenario(2000, 2000, PI_24_5, TRAP_350, effects=CORR))
    loop.command(5000)
    for _ in range(300):
        loop.step()
    assert loop.moving and loop.position_bits > 2500
    v0 = loop.trajectory.velocity
    stop_at = loop.stop()
    assert stop_at == pytest.approx(loop.trajectory.position + v0 * v0 / (2 * 350), abs=1e-6)
    for _ in range(600):
        loop.step()
    assert not loop.moving
    assert abs(loop.position_bits - stop_at) <= 5
    with pytest.raises(OutOfRangeError, match="target_bits must be within"):
        loop.command(9000)


def test_disturbance_onset_delays_the_load_and_wind(sim):
    # issue 13: physical wind (1/2 rho V^2 c_d A torque, 125 N at 50 deg and 15 m/s) is inside
    # the 366 N breakaway; 30 m/s (500 N) on the back-drivable jack moves it once it acts
    hold = round(sim.linkage.bits_from_elevation(50.0))
    d = Disturbances(wind_m_s=30.0, onset_s=2.0)
    fx = CORR.replace(back_drivable=True)
    r = sim.run(Scenario(hold, hold, PI_24_5, disturbances=d, effects=fx, duration_s=6))
    before = r.time_s < 2.0
    assert np.all(r.error_bits[before] == 0)
    assert np.max(np.abs(r.error_bits[~before])) >= 2
    with pytest.raises(ConfigError, match="onset_s"):
        Disturbances(onset_s=-1)


def test_closed_loop_speed_change_is_validated_and_the_sample_has_every_signal(sim):
    from vsatctl.sim.kernel.schema import SIGNAL_NAMES
    from vsatctl.sim.run.engine import LoopSample

    assert LoopSample._fields == SIGNAL_NAMES
    loop = sim.loop(Scenario(2000, 2000, PI_24_5, TRAP_350, effects=CORR))
    with pytest.raises(ConfigError, match="vmax_bits_s must be within"):
        loop.command(3000, vmax_bits_s=-5.0)
    no_traj = sim.loop(Scenario(2000, 2000, PI_24_5))
    with pytest.raises(ConfigError, match="needs a loop with a trajectory"):
        no_traj.command(3000, vmax_bits_s=100.0)
    loop.command(3000, vmax_bits_s=100.0)
    s = [loop.step() for _ in range(200)]
    steps = np.diff([x.desired_bits for x in s])
    assert np.max(steps) == pytest.approx(100.0 * loop.T)  # the set point moves at 100 BITS/s
    assert isinstance(s[-1].saturated, bool) and s[-1].time_s == pytest.approx(1.99)
