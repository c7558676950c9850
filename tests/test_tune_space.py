"""`vsatctl tune`'s search space with the issue-14 blocks (S-curve, input shaper): its limits
come from the actuator and the S-curve's window, every point round-trips through a written
profile, the study starts from the thesis's and the beyond-PI loop, and a shaped S-curve
candidate runs on the simulation kernel (not silently dropped)."""

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from vsatctl.control.scurve import window_periods
from vsatctl.control.shaper import KINDS as SHAPER_KINDS
from vsatctl.design.evaluate import evaluate_moves, plan_s
from vsatctl.design.space import (
    BASELINE,
    BASELINE_PARAMS,
    BEYOND_PI_PARAMS,
    DESIGN_EFFECTS,
    MAX_SCURVE_WINDOW,
    SEARCH_SPACE,
    beyond_pi_loop,
    loop_from_params,
    params_from_loop,
    profile_loop,
    search_space,
)
from vsatctl.design.specs import PhysicalSpecs, evaluate_series
from vsatctl.design.tune import loop_from_table, loop_table, seeds, tune, write_loop_profile
from vsatctl.loop import resolve_loop
from vsatctl.plant.time_optimal import ActuatorLimits
from vsatctl.profile import load_profile
from vsatctl.sim import Simulator
from vsatctl.sim.run.scenario import Scenario

PROF = load_profile()
SPECS = PhysicalSpecs.from_profile(PROF)
ROWS = {d.name: d for d in SEARCH_SPACE}


def test_the_space_holds_the_s_curve_and_the_shaper_with_the_registries_choices():
    assert ROWS["trajectory"].choices == ("trapezoid", "scurve", "none")
    assert ROWS["shaper"].choices == ("none", *SHAPER_KINDS)
    assert ROWS["anti_windup"].choices == ("none", "clamp-sum", "conditional", "back-calculation")
    for name in ("jerk_bits_s3", "vmax_down_ratio"):
        assert ROWS[name].requires == (("trajectory", ("scurve",)),)
    assert ROWS["decel_bits_s2"].requires == (("trajectory", ("trapezoid",)),)
    assert ROWS["shaper_zeta"].requires == (("shaper", SHAPER_KINDS),)
    assert "shaper_freq_hz" not in ROWS  # fixed at the profile's feedhorn mode


def test_speed_limits_are_the_actuators_and_the_jerk_keeps_the_window_within_64_periods():
    # SPEC 5 / issue 14: c = 1.5 x 1.5 = 2.25 BITS/s per bit, u_max 255, dead zone +30 / -15:
    # 2.25 x (255 - 30) = 506.25 BITS/s up, 2.25 x (255 - 15) = 540 BITS/s down (exact)
    act = ActuatorLimits.from_profile(PROF, correction=DESIGN_EFFECTS.correction)
    assert act.speeds(1.0)[0] == pytest.approx(506.25, abs=1e-12)
    assert act.speeds(-1.0)[0] == pytest.approx(540.0, abs=1e-12)
    assert ROWS["vmax_bits_s"].high == pytest.approx(506.25, abs=1e-12)
    # the fastest down speed the space can give is below the actuator's top speed down
    assert ROWS["vmax_down_ratio"].high * ROWS["vmax_bits_s"].high <= 540.0
    # the longest window: the highest acceleration with the lowest jerk; the shortest is 1
    t = PROF.controller.period_s
    a_lo, a_hi = ROWS["accel_bits_s2"].low, ROWS["accel_bits_s2"].high
    j_lo, j_hi = ROWS["jerk_bits_s3"].low, ROWS["jerk_bits_s3"].high
    assert window_periods(a_hi, j_lo, t) == MAX_SCURVE_WINDOW == 64
    assert window_periods(a_hi * (1 - 1e-9), j_lo, t) <= 64
    assert window_periods(a_lo, j_hi, t) == 1 and window_periods(a_hi, j_hi, t) == 1
    # the space follows another profile's actuator (a 20 % weaker actuator: 20 % lower speeds)
    other = PROF.model_copy(
        update={"actuator": PROF.actuator.model_copy(update={"model_gain_c": 1.2})}
    )
    assert search_space(other)[10].high == pytest.approx(0.8 * 506.25)


def _value(d, draw):
    if d.choices is not None:
        return draw(st.sampled_from(d.choices))
    if d.log:
        x = draw(st.floats(math.log(d.low), math.log(d.high)))
        return min(max(math.exp(x), d.low), d.high)
    return draw(st.floats(d.low, d.high))


@st.composite
def points(draw):
    """A point of the search space, drawn row by row as the sampler does."""
    params: dict = {}
    for d in SEARCH_SPACE:
        if d.applies(params):
            params[d.name] = _value(d, draw)
    return params


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(points())
def test_params_from_loop_inverts_loop_from_params(p):
    loop = loop_from_params(p)
    assert loop_from_params(params_from_loop(loop)) == loop
    if loop.trajectory is not None and loop.trajectory.shape == "scurve":
        tr = loop.trajectory
        # the firmware's speed unit, within the actuator's top speed down
        assert tr.vmax_down_bits_s == pytest.approx(
            p["vmax_down_ratio"] * p["vmax_bits_s"], abs=5e-3
        )
        assert tr.vmax_down_bits_s <= 540.0
        assert window_periods(tr.accel_bits_s2, tr.jerk_bits_s3, 0.01) <= MAX_SCURVE_WINDOW
    assert (loop.shaper is None) == (p["shaper"] == "none")


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(points())
def test_every_point_round_trips_through_a_written_profile(tmp_path_factory, p):
    """--write-profile writes the loop as [loop] keys the profile model has; the written
    profile loads and gives the same loop (controller, trajectory, shaper, plant, effects)."""
    loop = loop_from_params(p)
    path = write_loop_profile(loop, tmp_path_factory.mktemp("prof") / "tuned.toml")
    table = loop_table(loop)
    if loop.shaper is not None:
        assert {"shaper", "shaper_zeta", "shaper_freq_hz"} <= set(table)
    if loop.trajectory is not None and loop.trajectory.shape == "scurve":
        assert {"jerk_bits_s3", "vmax_down_bits_s"} <= set(table)
    prof = load_profile(path)
    back = profile_loop(prof, plant=prof.loop.plant)
    assert back == loop
    assert replace(loop_from_table(table), effects=loop.effects) == loop
    assert resolve_loop(prof).effects == loop.effects


def test_the_study_is_seeded_with_the_thesis_and_the_beyond_pi_loop():
    base, beyond = seeds(PROF, SEARCH_SPACE)
    assert base == BASELINE_PARAMS and beyond == BEYOND_PI_PARAMS
    loop = beyond_pi_loop()
    assert loop == loop_from_params(BEYOND_PI_PARAMS) and loop.has_beyond_pi()
    assert not BASELINE.has_beyond_pi()
    tr, sh = loop.trajectory, loop.shaper
    assert (tr.shape, tr.vmax_bits_s, tr.vmax_down_bits_s, tr.jerk_bits_s3) == (
        "scurve", 500.0, 540.0, 8000.0)  # fmt: skip
    assert (tr.governor_bits, tr.governor_decel_bits_s2, tr.speed_margin) == (3.0, 800.0, 0.2)
    assert (sh.kind, sh.zeta) == ("mzv", 0.05)
    assert sh.freq_hz == pytest.approx(PROF.antenna.feedhorn_wd_rad_s / (2 * math.pi))
    r = tune(budget=2, seed=3, n=256, verify_n=256, workers=2).to_dict()
    assert [t["params"] for t in r["trials"]] == [BASELINE_PARAMS, BEYOND_PI_PARAMS]
    # the beyond-PI loop passes where the thesis's does not (0 of 10 000 measured, issue 14)
    assert r["trials"][0]["feasible"] is False and r["trials"][1]["feasible"] is True
    assert r["verified"] and r["winner_trial"] == 1 and r["loop"]["shaper"]["kind"] == "mzv"


def test_a_profile_loop_with_beyond_pi_blocks_is_the_beyond_pi_loop(tmp_path):
    mine = loop_from_params({**BEYOND_PI_PARAMS, "kp": 12.0, "shaper": "zvd"})
    prof = load_profile(write_loop_profile(mine, tmp_path / "p.toml"))
    assert beyond_pi_loop(prof) == replace(mine, effects=DESIGN_EFFECTS)
    assert seeds(prof, SEARCH_SPACE)[1] == params_from_loop(mine)


def test_a_shaped_s_curve_candidate_runs_on_the_kernel():
    """The shaper and the S-curve reach the kernel: each changes the simulated moves and the
    planned duration, and the design's moves are the simulator's runs of the same scenario."""
    loop = replace(beyond_pi_loop(), plant="flexible")
    no_shaper = replace(loop, shaper=None)
    trapezoid = replace(
        no_shaper, trajectory=replace(loop.trajectory, shape="trapezoid", jerk_bits_s3=None,
                                      vmax_down_bits_s=None, governor_bits=None,
                                      governor_decel_bits_s2=None, speed_margin=None))  # fmt: skip
    d = np.array([300.0, -3000.0])
    t = PROF.controller.period_s
    p_loop, p_plain, p_trap = (plan_s(x, PROF, d) for x in (loop, no_shaper, trapezoid))
    # the shaper adds its last impulse, the S-curve its window of N = ceil(2000/(8000 T)) = 25
    np.testing.assert_allclose(p_loop - p_plain, loop.shaper.duration_s(t), atol=1e-9)
    # MZV (Singhose): last impulse at 3/4 of the damped period, 0.75 / 2.546 Hz = 0.295 s,
    # quantised to the 0.01 s period
    assert loop.shaper.duration_s(t) == pytest.approx(0.30, abs=1e-9)
    assert np.all(p_plain - p_trap >= 25 * t - 1e-9)
    moves = [(20.0, 22.0), (110.0, 60.0)]
    m = {k: evaluate_moves(x, PROF, SPECS, moves_deg=moves) for k, x in
         (("loop", loop), ("plain", no_shaper), ("trap", trapezoid))}  # fmt: skip
    tt = {k: v.evaluation.metrics["time_to_transmit_s"] for k, v in m.items()}
    assert not np.array_equal(tt["loop"], tt["plain"])
    assert not np.array_equal(tt["plain"], tt["trap"])
    # the same move through the simulator (one scenario, its own run): judged the same way it
    # transmits at the same instant as in the design's batch (both run the one kernel)
    lk = Simulator(PROF).linkage
    a, b = (float(np.rint(lk.bits_from_elevation(x))) for x in moves[1])
    dur = float(m["loop"].duration_s[1])
    run = Simulator(PROF).run(
        Scenario.from_loop(loop, start_bits=a, target_bits=b, duration_s=dur)
    )
    assert run.scenario.shaper == loop.shaper and run.scenario.trajectory.shape == "scurve"
    ev = evaluate_series(
        run.stroke_m[None, :] * lk.units.bits_per_m,
        np.array([a]),
        np.array([b]),
        dt_s=t,
        specs=SPECS,
        linkage=lk,
    )
    assert ev.metrics["time_to_transmit_s"][0] == pytest.approx(tt["loop"][1], abs=1e-9)
    assert abs(run.metrics.final_bits - b) <= 1.0
