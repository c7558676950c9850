"""Physical specs: the evaluator of moves in degrees and dB (issue 15 item 1).

Reference moves are built by hand in elevation (degrees) and turned into BITS through the
inverse kinematics, so every expected metric is read off the construction (tolerance: the
forward/inverse kinematics round trip, < 1e-9 deg).
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vsatctl.design.specs import CORE_SPECS, PhysicalSpecs, evaluate_metrics, evaluate_series
from vsatctl.errors import ConfigError
from vsatctl.kinematics import ElevationLinkage
from vsatctl.sim.montecarlo.sweep import MC_CONTROLLER, MC_EFFECTS, MC_TRAJECTORY
from vsatctl.sim.run.batch import simulate_batch
from vsatctl.sim.run.scenario import Scenario

LK = ElevationLinkage()
SPECS = PhysicalSpecs.from_profile()
DT = 0.1
TOL = 1e-9  # deg: kinematics round trip


def bits(el_deg):
    return np.array([float(LK.bits_from_elevation(e)) for e in el_deg])


def judge(path_deg, start_deg, target_deg, **kw):
    return evaluate_series(
        bits(path_deg),
        float(LK.bits_from_elevation(start_deg)),
        float(LK.bits_from_elevation(target_deg)),
        dt_s=DT,
        **kw,
    )


# 20 -> 22 deg: error e = [-2, -1, +0.3, +0.15, +0.04, 0, 0] deg at t = 0, 0.1, ... 0.6 s
UP = [20.0, 21.0, 22.3, 22.15, 22.04, 22.0, 22.0]
# the mirror image downwards: 22 -> 20 deg, the same |e|, overshoot below the target
DOWN = [22.0, 21.0, 19.7, 19.85, 19.96, 20.0, 20.0]


@pytest.mark.parametrize(
    ("path", "start", "target"), [(UP, 20, 22), (DOWN, 22, 20)], ids=["up", "down"]
)
def test_hand_built_move_gives_the_constructed_metrics_in_both_directions(path, start, target):
    ev = judge(path, start, target)
    m = {k: float(v[0]) for k, v in ev.metrics.items()}
    assert m["overshoot_deg"] == pytest.approx(0.3, abs=TOL)  # the excursion past the target
    assert m["final_error_deg"] == pytest.approx(0.0, abs=TOL)
    # |e| < 0.2 from sample 3 on (0.15, 0.04, 0, 0): t = 0.3 s
    assert m["time_to_transmit_s"] == pytest.approx(0.3)
    # |e| <= 0.05 from sample 4 on: 0.4 s
    assert m["settling_abs_s"] == pytest.approx(0.4)
    # |e| > 0.5 at samples 0 and 1: 0.2 s of inhibited transmission
    assert m["inhibit_s"] == pytest.approx(0.2)
    # 0.3 deg is 12 (0.3 / 1.20606)^2 = 0.742 dB at 14.5 GHz (see test_beam)
    assert m["overshoot_db"] == pytest.approx(12 * (0.3 / 1.2060616126436783) ** 2, rel=1e-6)
    assert ev.names == CORE_SPECS
    assert ev.by_spec() == {
        "final_error": 0,
        "overshoot": 1,
        "time_to_transmit": 0,
        "settling": 0,
        "any": 1,
    }


def test_a_move_that_stops_short_has_no_overshoot_and_its_error_keeps_its_sign():
    # 22 -> 20 deg stopping 0.15 deg above the target (never passing it)
    ev = judge([22.0, 21.0, 20.3, 20.15, 20.15], 22, 20)
    assert ev.metrics["overshoot_deg"][0] == 0.0
    assert ev.metrics["final_error_deg"][0] == pytest.approx(+0.15, abs=TOL)
    assert math.isnan(ev.metrics["settling_abs_s"][0])  # 0.15 > 0.05 at the end
    assert ev.metrics["time_to_transmit_s"][0] == pytest.approx(0.3)  # 0.15 < 0.2 from 0.3 s
    assert ev.by_spec() == {
        "final_error": 1,
        "overshoot": 0,
        "time_to_transmit": 0,
        "settling": 1,
        "any": 1,
    }  # two specs broken, one failed move
    # and the same short stop going up: the error is negative
    up = judge([20.0, 21.0, 21.85, 21.85], 20, 22)
    assert up.metrics["final_error_deg"][0] == pytest.approx(-0.15, abs=TOL)
    assert up.metrics["overshoot_deg"][0] == 0.0


def test_never_within_the_transmit_threshold_at_the_end_is_not_reached_and_fails():
    ev = judge([20.0, 21.0, 21.5, 21.7], 20, 22)  # still 0.3 deg short at the end
    assert math.isnan(ev.metrics["time_to_transmit_s"][0])
    assert ev.fails[0, CORE_SPECS.index("time_to_transmit")]


def test_thresholds_are_strict_below_for_transmit_and_inclusive_for_the_band():
    specs = SPECS.replace(transmit_error_deg=0.25, settling_band_deg=0.25)
    # the error ends exactly at 0.25 deg (0.25 is exact in binary, well above the round trip)
    ev = judge([20.0, 21.0, 21.75, 21.75], 20, 22, specs=specs)
    assert abs(ev.metrics["final_error_deg"][0] + 0.25) < 1e-9
    # "below 0.25" is not reached at exactly 0.25; "within +/-0.25" is, from 0.2 s
    # (the kinematics round trip may put it a hair either side: accept the one it is)
    e = abs(float(ev.metrics["final_error_deg"][0]))
    if e >= 0.25:
        assert math.isnan(ev.metrics["time_to_transmit_s"][0])
    if e <= 0.25:
        assert ev.metrics["settling_abs_s"][0] == pytest.approx(0.2)


def test_a_move_of_zero_length_counts_any_departure_as_overshoot():
    ev = judge([60.0, 60.12, 59.9, 60.0], 60, 60)
    assert ev.metrics["overshoot_deg"][0] == pytest.approx(0.12, abs=TOL)
    assert math.isnan(ev.metrics["overshoot_pct"][0])
    assert ev.metrics["time_to_transmit_s"][0] == 0.0  # never 0.2 deg away


def test_a_bit_is_worth_more_degrees_high_in_the_range():
    # one BIT of final error at 110 deg is ~0.0226 deg, at 20 deg ~0.0136 deg (kinematics)
    e = []
    for el in (20.0, 110.0):
        t = float(LK.bits_from_elevation(el))
        ev = evaluate_series(np.array([t - 100, t + 1.0]), t - 100, t, dt_s=DT)
        e.append(float(ev.metrics["final_error_deg"][0]))
    assert e[0] == pytest.approx(0.013604, abs=1e-5) and e[1] == pytest.approx(0.022558, abs=1e-5)


def test_rows_of_different_lengths_equal_the_rows_judged_one_by_one():
    a, b = bits(UP), bits(DOWN[:5])
    pos = np.full((2, a.size), np.nan)
    pos[0], pos[1, : b.size] = a, b
    start = bits([20.0, 22.0])
    target = bits([22.0, 20.0])
    both = evaluate_series(pos, start, target, dt_s=DT)
    for i, row in enumerate((a, b)):
        one = evaluate_series(row, start[i], target[i], dt_s=DT)
        for k, v in one.metrics.items():
            np.testing.assert_array_equal(both.metrics[k][i], v[0], err_msg=k)
        np.testing.assert_array_equal(both.fails[i], one.fails[0])


def test_windup_is_reported_never_failed_and_the_percent_spec_is_optional():
    u = np.array([300.0, 120.0, -20.0, 5.0, 0.0, 0.0, 0.0])
    ev = judge(UP, 20, 22, u_calculated_bits=u)
    assert ev.metrics["peak_u_bits"][0] == 300.0 and ev.windup[0]
    assert "windup" not in ev.names
    pct = judge(UP, 20, 22, specs=SPECS.replace(max_overshoot_pct=5.0))
    assert pct.names == (*CORE_SPECS, "overshoot_pct")
    # 0.3 deg past a 2 deg move: about 15 % of the move in BITS (the slope varies a little)
    assert 14.0 < pct.metrics["overshoot_pct"][0] < 16.0
    assert pct.fails[0, -1]


def test_specs_from_the_profile_with_overrides():
    s = PhysicalSpecs.from_profile(overshoot_max_deg=0.3)
    assert (s.final_error_max_deg, s.overshoot_max_deg, s.transmit_error_deg) == (0.1, 0.3, 0.2)
    assert (s.transmit_inhibit_deg, s.settling_band_deg, s.windup_u_bits) == (0.5, 0.05, 255.0)
    with pytest.raises(ConfigError, match="unknown field"):
        PhysicalSpecs.from_profile(overshoot_deg=0.3)
    with pytest.raises(ConfigError, match="overshoot_max_deg must be a number > 0"):
        PhysicalSpecs(overshoot_max_deg=0.0)
    assert set(s.describe()) == set(CORE_SPECS)


@pytest.mark.parametrize(
    ("kwargs", "text"),
    [
        ({"position_bits": np.array([1000.0, np.inf])}, "must be finite"),
        ({"position_bits": np.array([1000.0, np.nan, 1000.0])}, "NaN may only follow"),
        ({"position_bits": np.array([[np.nan, np.nan]])}, "at least one sample"),
        ({"position_bits": np.array([1000.0, 9000.0])}, "within the mechanical stroke"),
        ({"dt_s": 0.0}, "dt_s must be a number > 0"),
        ({"target_bits": [1000.0, 1010.0]}, "one value per move"),
        ({"u_calculated_bits": np.zeros(3)}, "shape of position_bits"),
    ],
    ids=["inf", "nan-inside", "empty", "outside", "dt", "rows", "u-shape"],
)
def test_bad_series_are_clear_errors(kwargs, text):
    args = {
        "position_bits": np.array([1000.0, 1005.0]),
        "start_bits": 1000.0,
        "target_bits": 1010.0,
        "dt_s": 0.01,
    }
    args.update(kwargs)
    with pytest.raises(ConfigError, match=text):
        evaluate_series(
            args.pop("position_bits"), args.pop("start_bits"), args.pop("target_bits"), **args
        )


def test_batch_metrics_and_the_series_agree_on_a_simulated_move():
    """Implementation equality: overshoot and final error from the kernel's step metrics
    (evaluate_metrics) equal those from its series (evaluate_series, measured position)."""
    scs = [
        Scenario(
            s,
            t,
            controller=MC_CONTROLLER,
            trajectory=MC_TRAJECTORY,
            plant="nonlinear",
            effects=MC_EFFECTS,
            duration_s=d,
        )
        for s, t, d in ((1000, 1100, 6.0), (4100, 4000, 6.0), (7000, 4000, 20.0))
    ]
    r = simulate_batch(scs, series=True, workers=1)
    start = np.array([s.start_bits for s in scs])
    target = np.array([s.target_bits for s in scs])
    ser = evaluate_series(
        r.series["position_bits"],
        start,
        target,
        dt_s=r.period_s,
        u_calculated_bits=r.series["u_calculated_bits"],
    )
    met = evaluate_metrics(r.metrics, start, target)
    assert met.names == ("final_error", "overshoot")
    for k in ("overshoot_deg", "final_error_deg", "overshoot_pct", "peak_u_bits"):
        np.testing.assert_allclose(met.metrics[k], ser.metrics[k], rtol=1e-9, atol=1e-9, err_msg=k)
    # the thesis's PI overshoots every one of these moves by more than 0.2 deg
    assert ser.by_spec()["overshoot"] == 3


# --- implementation equality: the vectorised evaluator against a plain-Python oracle ----------
def _oracle(path_bits, start, target, dt, specs):
    el_t = float(LK.elevation_from_bits(target))
    e = [float(LK.elevation_from_bits(p, limits="mechanical")) - el_t for p in path_bits]
    sgn = (target > start) - (target < start)
    over = max(abs(x) for x in e) if sgn == 0 else max(0.0, max(sgn * x for x in e))

    def settle(outside):
        idx = [i for i, o in enumerate(outside) if o]
        if not idx:
            return 0.0
        return math.nan if idx[-1] == len(e) - 1 else (idx[-1] + 1) * dt

    return {
        "final_error_deg": e[-1],
        "overshoot_deg": over,
        "time_to_transmit_s": settle([abs(x) >= specs.transmit_error_deg for x in e]),
        "settling_abs_s": settle([abs(x) > specs.settling_band_deg for x in e]),
        "inhibit_s": dt * sum(abs(x) > specs.transmit_inhibit_deg for x in e),
    }


LO, HI = (s * LK.units.bits_per_m for s in LK.operating_stroke_range_m)
row = st.tuples(
    st.floats(LO, HI),  # start
    st.floats(LO, HI),  # target
    st.lists(st.floats(-30.0, 30.0), min_size=1, max_size=30),  # steps of a walk [BITS]
)


@settings(max_examples=60, deadline=None)
@given(rows=st.lists(row, min_size=1, max_size=4), same=st.booleans())
def test_vectorised_evaluator_equals_the_plain_python_oracle(rows, same):
    paths, starts, targets = [], [], []
    for start, target, steps in rows:
        if same:
            target = start  # moves of zero length too
        p = np.clip(target + np.cumsum(steps), LO, HI)  # a walk around the target
        paths.append(p)
        starts.append(start)
        targets.append(target)
    pos = np.full((len(rows), max(p.size for p in paths)), np.nan)
    for i, p in enumerate(paths):
        pos[i, : p.size] = p
    ev = evaluate_series(pos, starts, targets, dt_s=0.01, specs=SPECS)
    for i, p in enumerate(paths):
        ref = _oracle(p.tolist(), starts[i], targets[i], 0.01, SPECS)
        for k, v in ref.items():
            got = float(ev.metrics[k][i])
            if math.isnan(v):
                assert math.isnan(got), k
            else:
                assert got == pytest.approx(v, abs=1e-9), k
