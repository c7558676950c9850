"""Issue 14's blocks in the one closed-loop step: each block's firmware fixed point (x100)
against its float form inside the loop, what each block does to the move (the reason it
exists), and the same blocks through the batch, the Monte-Carlo and the stepped loop (serve).

Bounds in the fixed-point tests are the blocks' own stated ones (control.scurve
FIXED_POINT_BOUND_BITS, control.shaper.fixed_point_bound) or a whole count of the reading
where the loop closes through integer BITS and PWM (a fixed-point loop is a different loop,
so only its outcome can be compared: final position, overshoot, settling)."""

import math

import numpy as np
import pytest

from vsatctl import load_profile
from vsatctl.control import ControllerSpec, TrajectorySpec
from vsatctl.control.scurve import FIXED_POINT_BOUND_BITS
from vsatctl.control.shaper import KINDS as SHAPERS
from vsatctl.control.shaper import ShaperSpec, fixed_point_bound
from vsatctl.loop import resolve_loop
from vsatctl.plant import HardwareEffects
from vsatctl.sim import Scenario, Simulator
from vsatctl.sim.montecarlo.sweep import run_montecarlo
from vsatctl.sim.run.batch import simulate_batch
from vsatctl.sim.run.bound import move_bound

PROFILE = load_profile()
SIM = Simulator(PROFILE)
EVERY = HardwareEffects(correction=1.5, delay=True)
SCURVE = TrajectorySpec(500, 2000, shape="scurve", jerk_bits_s3=2000 / 0.15, vmax_down_bits_s=530)
FEED = ShaperSpec.from_profile(PROFILE, "zvd")


def _fast(fixed=False, **kw) -> Scenario:
    ctrl = ControllerSpec("pi", kp=8, ki=5, feedforward=1, anti_windup="conditional",
                          fixed_point=fixed)  # fmt: skip
    kw.setdefault("trajectory", SCURVE)
    kw.setdefault("plant", "nonlinear")
    kw.setdefault("effects", EVERY)
    return Scenario(1000, 4000, ctrl, duration_s=10.0, **kw)


def _both(sc: Scenario):
    fp = sc.replace(controller=ControllerSpec(**{**sc.controller.to_dict(), "fixed_point": True}))
    return SIM.run(sc), SIM.run(fp)


# --- fixed point against float, block by block, inside the loop -------------------------------
@pytest.mark.parametrize("a, b", [(1000, 4000), (4000, 1000), (2000, 2007), (3000, 2950)])
def test_scurve_reference_in_fixed_point_within_its_bound_of_the_float_form(a, b):
    # the reference is open loop: the fixed-point S-curve of the same move stays within the
    # generator's stated bound, and arrives on the target exactly
    sc = _fast().replace(start_bits=float(a), target_bits=float(b), plant="actuator")
    fl, fp = _both(sc)
    assert np.max(np.abs(fp.desired_bits - fl.desired_bits)) <= FIXED_POINT_BOUND_BITS + 1e-9
    assert fp.desired_bits[-1] == fl.desired_bits[-1] == b


@pytest.mark.parametrize("kind", SHAPERS)
def test_shaper_on_the_reference_in_fixed_point_within_its_bound(kind):
    # no trajectory: the shaper turns the step into its staircase; x100 amplitudes and the
    # 0.01-BIT output stay within control.shaper.fixed_point_bound of the float taps
    sp = ShaperSpec.from_profile(PROFILE, kind)
    sc = _fast(trajectory=None, shaper=sp, plant="actuator")
    fl, fp = _both(sc)
    bound = float(fixed_point_bound(sp, 4000.0, PROFILE.controller.period_s))
    assert np.max(np.abs(fp.desired_bits - fl.desired_bits)) <= bound
    # x100 amplitudes sum to 1 exactly: the fixed-point reference lands on the target
    assert fp.desired_bits[-1] == 4000.0 and abs(fl.desired_bits[-1] - 4000.0) <= 1e-9


@pytest.mark.parametrize(
    "ctrl",
    [
        {"feedforward": 1.0},
        {"feedforward": 1.0, "anti_windup": "conditional"},
        {"anti_windup": "back-calculation"},
        {"anti_windup": "back-calculation", "kt": 3.0},
        {"feedforward": 0.7, "anti_windup": "clamp-sum", "acc_limit": 400.0},
    ],
    ids=lambda c: ",".join(f"{k}={v}" for k, v in c.items()),
)
def test_feedforward_and_antiwindup_in_fixed_point_follow_the_float_loop(ctrl):
    # PI 8/5 (coefficients exact in 0.01), every effect: the x100 loop ends where the float
    # loop does, within a count, with the same overshoot and settling within a few periods
    for a, b in ((1000, 4000), (4000, 1000)):
        sc = Scenario(a, b, ControllerSpec("pi", kp=8, ki=5, **ctrl), SCURVE, plant="nonlinear",
                      effects=EVERY, shaper=FEED, duration_s=10.0)  # fmt: skip
        fl, fp = _both(sc)
        assert abs(fp.metrics.final_bits - fl.metrics.final_bits) <= 1.0
        assert abs(fp.metrics.overshoot_pct - fl.metrics.overshoot_pct) * 30 <= 2.0  # BITS
        assert abs(fp.metrics.settling_time_s - fl.metrics.settling_time_s) <= 0.1
        # the controller's output differs by the firmware's roundings, not by a drift
        tail = slice(-200, None)
        assert np.max(np.abs(fp.u_calculated_bits[tail] - fl.u_calculated_bits[tail])) <= 40


# --- what each block is for ---------------------------------------------------------------------
def test_feedforward_takes_the_cruise_drive_off_the_integrator():
    # the thesis PI carries the ~185-bit cruise drive in its integral (issue 14); with the
    # model's feed-forward the integral holds only the model error
    base = Scenario(1000, 4000, ControllerSpec("pi", kp=2.4, ki=5), TrajectorySpec(350, 350),
                    plant="nonlinear", effects=EVERY)  # fmt: skip
    ff = base.replace(controller=ControllerSpec("pi", kp=2.4, ki=5, feedforward=1))
    r0, r1 = SIM.run(base), SIM.run(ff)
    cruise = (r0.time_s > 3) & (r0.time_s < 7)
    i0 = np.abs(0.05 * r0.accumulated_error_bits[cruise]).mean()
    i1 = np.abs(0.05 * r1.accumulated_error_bits[cruise]).mean()
    assert i0 > 100 and i1 < i0 / 4
    # so there is nothing to unwind at the end: the constant ~32-BIT overshoot goes
    assert r0.metrics.overshoot_pct * 30 > 20 and r1.metrics.overshoot_pct * 30 < 5


def test_conditional_integration_removes_the_windup_overshoot():
    # a fast trapezoid the actuator cannot follow: the plain PI winds up and overshoots by
    # tens of BITS; conditional integration (and back-calculation) do not
    tr = TrajectorySpec(700, 2000)
    runs = {
        aw: SIM.run(
            Scenario(
                1000,
                4000,
                ControllerSpec("pi", kp=2.4, ki=5, anti_windup=aw),
                tr,
                plant="nonlinear",
                effects=EVERY,
            )
        )  # fmt: skip
        for aw in ("none", "conditional", "back-calculation")
    }
    over = {k: r.metrics.overshoot_pct * 30 for k, r in runs.items()}  # BITS
    assert over["none"] > 20
    assert over["conditional"] < over["none"] / 4
    assert over["back-calculation"] < over["none"] / 2


def test_scurve_jerk_is_bounded_and_it_arrives_exactly():
    r = SIM.run(_fast(plant="actuator"))
    d = r.desired_bits
    dt = PROFILE.controller.period_s
    jerk = np.diff(d, 3) / dt**3
    assert np.max(np.abs(jerk)) <= SCURVE.jerk_bits_s3 * (1 + 1e-6) + 1e-6
    assert d[-1] == 4000.0 and np.max(d) == 4000.0  # monotone, no overshoot of the reference


def test_a_shaper_cuts_the_feedhorn_residual_after_the_move():
    # flexible plant: the ZVD shaper on the S-curve's reference (the profile's mode) leaves
    # a fraction of the unshaped residual vibration of the tip
    def residual(shaper):
        r = SIM.run(_fast(plant="flexible", shaper=shaper))
        moving = np.flatnonzero(r.desired_bits != r.desired_bits[-1])
        end = r.time_s[moving[-1] + 1]
        win = (r.time_s >= end) & (r.time_s <= end + 3.0)
        return np.abs(r.feedhorn_deflection_mm[win]).max()

    assert residual(FEED) < residual(None) / 5


def test_time_optimal_bound_and_ratio_in_the_result():
    r = SIM.run(_fast())
    bound = move_bound(r.scenario, PROFILE, band_deg=PROFILE.loop.band_deg)
    assert r.time_optimal_s == bound.rest_s and 5.8 < bound.rest_s < 6.1  # issue 14: 5.99 s
    s = r.summary()
    assert s["time_optimal_s"] == bound.rest_s
    assert s["time_optimal_band_s"] == bound.band_s < bound.rest_s
    # the ratio is the settling time to the absolute band (--band-deg) over the bound to it
    assert s["time_ratio"] == pytest.approx(r.metrics.settling_abs_s / bound.band_s)
    assert s["time_ratio"] >= 1.0
    # without the dead zone the bound is shorter (no friction to beat)
    no_dz = r.scenario.replace(effects=EVERY.replace(deadzone=False))
    assert move_bound(no_dz, PROFILE).rest_s < bound.rest_s


# --- every path runs the blocks ----------------------------------------------------------------
def test_batch_montecarlo_and_the_stepped_loop_run_the_blocks():
    sc = _fast(shaper=FEED)
    one = SIM.run(sc)
    batch = simulate_batch([sc, sc.replace(target_bits=1500.0)], PROFILE, series=True, workers=1)
    assert batch.metrics["final_bits"][0] == one.metrics.final_bits
    assert batch.metrics["settling_time_s"][0] == one.metrics.settling_time_s
    loop = SIM.loop(sc)
    pos = [loop.step().position_bits for _ in range(one.time_s.size)]
    assert np.array_equal(np.asarray(pos), one.position_bits)
    assert not loop.moving
    mc = run_montecarlo(64, controller=sc.controller, trajectory=SCURVE, effects=EVERY,
                        shaper=FEED, seed=3, workers=1, profile=PROFILE)  # fmt: skip
    d = mc.to_dict()
    # issue 15: judged in degrees (overshoot <= 0.2 deg); the percent spec is an option now
    assert d["failures"]["by_spec"]["overshoot_deg"] == 0 and math.isfinite(d["failures"]["rate"])


def test_the_positioner_daemon_loop_runs_every_block():
    # serve: the positioner's ClosedLoop with feed-forward, conditional anti-windup, the
    # S-curve and a shaper moves to a commanded elevation and comes to rest there
    from vsatctl.server.positioner import Positioner

    loop = resolve_loop(PROFILE).replace(controller=_fast().controller, trajectory=SCURVE,
                                         effects=EVERY, shaper=FEED)  # fmt: skip
    pos = Positioner(PROFILE, loop=loop)
    loop = pos.loop
    target = loop.position_bits + 400.0
    loop.command(target)
    for _ in range(600):
        loop.step()
    assert not loop.moving and abs(loop.position_bits - target) <= 1.0
