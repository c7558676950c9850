"""The S-curve's following-error governor (control.scurve.governed_speeds).

A plan at the nominal actuator's top speed is what makes a move near time-optimal, and what a
heavier or stiffer antenna cannot follow: the reference runs ahead, the error grows past the
PI's linear range, and when the plan stops the dish arrives at full speed and overshoots.
The governor slows the plan while the reference leads the reading by more than a threshold.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vsatctl import load_profile
from vsatctl.control import ControllerSpec, TrajectorySpec
from vsatctl.control.scurve import SCurveSpec, SCurveTrajectory, governed_speeds, scurve_state
from vsatctl.control.shaper import ShaperSpec
from vsatctl.errors import ConfigError
from vsatctl.plant.effects import HardwareEffects
from vsatctl.sim.montecarlo.sweep import run_montecarlo

T = 0.01


def _moving(v_inner: float, fixed: bool = False) -> np.ndarray:
    s = scurve_state(4)
    s[1] = v_inner * (100.0 if fixed else 1.0)
    return s


def test_off_and_below_threshold_leave_the_caps():
    s = _moving(400.0)
    assert governed_speeds(s, 500.0, 540.0, 2000.0, T, 99.0, 0.0, 200.0, False) == (500, 540)
    assert governed_speeds(s, 500.0, 540.0, 2000.0, T, 40.0, 40.0, 200.0, False) == (500, 540)
    # a lead against the motion (the dish ahead of the plan) does not slow it
    assert governed_speeds(s, 500.0, 540.0, 2000.0, T, -80.0, 40.0, 200.0, False) == (500, 540)


@pytest.mark.parametrize("fixed", [False, True])
def test_a_lead_lowers_the_cap_of_the_direction_of_motion_only(fixed):
    up, down = governed_speeds(_moving(400.0, fixed), 500.0, 540.0, 2000.0, T, 41.0, 40.0,
                               200.0, fixed)  # fmt: skip
    assert up == pytest.approx(400.0 - 200.0 * T) and down == 540.0  # 2 BITS/s a period
    up, down = governed_speeds(_moving(-400.0, fixed), 500.0, 540.0, 2000.0, T, -41.0, 40.0,
                               200.0, fixed)  # fmt: skip
    assert up == 500.0 and down == pytest.approx(398.0)
    # never below one period's acceleration step, so the move always finishes
    up, _ = governed_speeds(_moving(5.0, fixed), 500.0, 540.0, 2000.0, T, 900.0, 40.0, 200.0,
                            fixed)  # fmt: skip
    assert up == pytest.approx(2000.0 * T)


def test_fixed_point_caps_are_whole_hundredths():
    # the x100 reading 1234 and reference 1274.01: a lead of 40.01 BITS > 40 (exactly, not
    # by a float's luck); the cap is a whole number of 0.01 BIT/s
    up, _ = governed_speeds(_moving(333.33, True), 500.0, 500.0, 2000.0, T, 1274.01 - 1234.0,
                            40.0, 123.0, True)  # fmt: skip
    assert up * 100 == pytest.approx(round(up * 100), abs=1e-9)
    assert up == pytest.approx(333.33 - 1.23)
    same, _ = governed_speeds(_moving(333.33, True), 500.0, 500.0, 2000.0, T, 1274.0 - 1234.0,
                              40.0, 123.0, True)  # fmt: skip
    assert same == 500.0  # a lead of exactly 40.00 is not beyond 40


@settings(max_examples=60, deadline=None)
@given(
    start=st.integers(200, 7500),
    dist=st.integers(-4000, 4000).filter(lambda d: abs(d) >= 1),
    seed=st.integers(0, 2**31),
    gov=st.floats(0.5, 60.0),
    decel=st.floats(10.0, 4000.0),
)
def test_a_governed_plan_keeps_its_limits_and_arrives_exactly(start, dist, seed, gov, decel):
    target = min(max(start + dist, 150), 7600)
    spec = SCurveSpec(500.0, 2000.0, 8000.0, vmax_down_bits_s=540.0, governor_bits=gov,
                      governor_decel_bits_s2=decel)  # fmt: skip
    tr = SCurveTrajectory(spec, T)
    tr.reset(start, target)
    rng = np.random.default_rng(seed)
    p, v, a = [tr.position], [0.0], [0.0]
    for _ in range(200_000):
        p.append(tr.step(float(rng.uniform(-2, 2) * gov)))  # the lead crosses the threshold
        v.append(tr.velocity)
        a.append(tr.acceleration)
        if tr.done:
            break
    assert tr.done and p[-1] == target
    v, a = np.array(v), np.array(a)
    assert np.abs(v).max() <= 540.0 * (1 + 1e-9)
    assert np.abs(a).max() <= 2000.0 * (1 + 1e-9)
    jerk = np.diff(a) / T
    assert np.abs(jerk).max() <= 8000.0 * (1 + 1e-6) + 1e-2
    steps = np.diff(np.array(p))
    assert np.all(steps * np.sign(target - start) >= -1e-9)  # monotone: never backs up


def test_governor_settings_are_checked():
    with pytest.raises(ConfigError, match="governor_bits"):
        TrajectorySpec(500, 2000, shape="scurve", governor_bits=-1.0)
    with pytest.raises(ConfigError, match="governor_decel"):
        TrajectorySpec(500, 2000, shape="scurve", governor_bits=40.0, governor_decel_bits_s2=0)
    with pytest.raises(ConfigError, match="need --trajectory scurve"):
        TrajectorySpec(500, 2000, governor_bits=40.0)
    # only the threshold given: the default deceleration
    assert TrajectorySpec(500, 2000, shape="scurve", governor_bits=40.0).governor_decel_bits_s2


def _mc(governor_bits):
    prof = load_profile()
    tr = TrajectorySpec(500, 2000, shape="scurve", jerk_bits_s3=8000, vmax_down_bits_s=540,
                        governor_bits=governor_bits)  # fmt: skip
    return run_montecarlo(
        3000,
        controller=ControllerSpec("pi", kp=16, ki=10, feedforward=1, anti_windup="conditional"),
        trajectory=tr,
        shaper=ShaperSpec.from_profile(prof, "mzv", zeta=0.05),
        effects=HardwareEffects(correction=1.5, delay=True),
        seed=1,
    )


def test_the_governor_removes_the_overshoot_of_a_plan_the_drive_cannot_follow():
    # PI 16/10 + FF on an S-curve at 500 up / 540 down BITS/s (the nominal actuator's top
    # speed): loaded antennas of the default spread cannot follow it and overshoot the 0.2 deg
    # transient spec (measured: 3.6 % of 10 000, seed 1); governed at a 40-BITS lead, none
    free = _mc(None)
    governed = _mc(40.0)
    assert free.failures.by_spec["overshoot_deg"] > 0
    assert governed.failures.by_spec["any"] == 0
    assert governed.summary["overshoot_deg"].max < free.summary["overshoot_deg"].max


@settings(max_examples=40, deadline=None)
@given(
    start=st.integers(200, 7500),
    dist=st.integers(-4000, 4000).filter(lambda d: abs(d) >= 5),
    seed=st.integers(0, 2**31),
)
def test_the_governed_fixed_point_plan_stays_within_the_s_curves_bound(start, dist, seed):
    # the firmware's x100 form against the float form under the same leads (far from the
    # 40-BITS limit, so both see the same firings): the plan within the S-curve's own
    # fixed-point bound (0.01 BIT; measured 0.0063 over 40 random moves) and of the same length
    from vsatctl.control.scurve import FIXED_POINT_BOUND_BITS

    target = min(max(start + dist, 150), 7600)
    rng = np.random.default_rng(seed)
    lags = np.where(rng.random(20_000) < 0.3, 120.0, 8.0) * np.sign(target - start)
    runs = []
    for fixed in (False, True):
        tr = SCurveTrajectory(SCurveSpec(500.0, 2000.0, 8000.0, fixed, 540.0, 40.0, 200.0), T)
        tr.reset(start, target)
        out = []
        for lag in lags:
            out.append(tr.step(float(lag)))
            if tr.done:
                break
        runs.append(np.array(out))
    assert len(runs[0]) == len(runs[1]) and runs[1][-1] == target
    assert np.abs(runs[0] - runs[1]).max() <= FIXED_POINT_BOUND_BITS


@pytest.mark.xfail(strict=True, reason="KNOWN DEFECT (found by the randomised CI run, "
                   "2026-12-25): the governed x100 plan strays 0.0124 BIT from the float one, "
                   "past the S-curve's 0.01-BIT bound (rare: 0 of 1500 other random moves)")
def test_the_governed_fixed_point_plan_found_by_the_randomised_run():
    test_the_governed_fixed_point_plan_stays_within_the_s_curves_bound.hypothesis.inner_test(
        start=200, dist=3405, seed=100000
    )
