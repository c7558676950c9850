"""SIL: the generated control core (host cc) against the Python fixed-point blocks, and against
an exact-integer oracle of the same difference equations."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from vsatctl.control import ControllerSpec, TrajectorySpec, TrapezoidTrajectory, build_controller
from vsatctl.control.coefficients import ctrl_params
from vsatctl.firmware import sil
from vsatctl.firmware.params import firmware_loop, traj_params
from vsatctl.firmware.toolchain import ToolchainError, host_cc

try:
    host_cc()
except ToolchainError as exc:  # pragma: no cover - depends on the machine
    pytest.skip(str(exc), allow_module_level=True)


@pytest.fixture(scope="module")
def fl(profile):
    return firmware_loop(profile)


@pytest.fixture(scope="module")
def lib(fl):
    return sil.core_library(fl)


@pytest.fixture(scope="module")
def trap_lib(thesis_profile):
    """The core built for a trapezoid loop (the built-in loop's S-curve build compiles the
    trapezoid out)."""
    return sil.core_library(firmware_loop(thesis_profile))


@pytest.fixture(scope="module")
def sil_result(profile):
    return sil.run_sil(profile, n=100_000, seed=7)


# --- exact oracle (test only): the difference equations of vsatctl.control in integers ------
def rdiv(num: int, den: int) -> int:
    """num/den rounded half away from zero, exactly."""
    q = (2 * abs(num) + den) // (2 * den)
    return q if num >= 0 else -q


GUARD = 2**24  # the recursive blocks' output guard (control.fixedpoint.OUTPUT_GUARD), counts


class ExactCore:
    """The x100 fixed-point equations of the Python blocks (pid.py, filters.py docstrings),
    evaluated in exact integers; errors in q = 1/rate^2 counts."""

    def __init__(self, cp, rate: int, q: int, scale: int):
        self.cp, self.rate, self.q, self.den = cp, rate, q, scale * q
        self.reset()

    def reset(self):
        self.acc = self.xd = self.e1 = self.u1 = 0
        self.lpf = [0, 0, 0, 0]
        self.notch = [0, 0, 0, 0]

    def _biquad(self, c, st_, r):
        r1, r2, y1, y2 = st_
        y = rdiv(c[0] * r + c[1] * r1 + c[2] * r2 - (c[3] * y1 + c[4] * y2) * self.q, self.den)
        y = max(-GUARD, min(GUARD, y))  # recursive outputs held within 2^24 counts
        st_[:] = [r, r1, y, y1]
        return y

    def step(self, e: int) -> int:
        cp, u = self.cp, 0
        lim = cp.acc_limit_q
        if cp.kind == "p":
            u = rdiv(cp.kp * e, self.den)
        elif cp.kind == "lead":
            b0, b1, a1 = cp.lead
            u = rdiv(b0 * e + b1 * self.e1 - a1 * self.u1 * self.q, self.den)
            u = max(-GUARD, min(GUARD, u))
            self.e1, self.u1 = e, u
        elif cp.kind in ("pi", "pid"):
            d = e * self.rate - self.xd
            if cp.has_lpf:
                d = self._biquad(cp.lpf, self.lpf, d) * self.q
            u = rdiv(cp.kp * e + cp.kd * d + cp.kit * (e + self.acc), self.den)
            self.xd = e * self.rate
            self.acc = max(-lim, min(lim, self.acc + e))
        if cp.has_notch:
            u = self._biquad(cp.notch, self.notch, e if cp.kind == "none" else u * self.q)
        return u


SPECS = sil.sil_specs()


@pytest.mark.parametrize("name", list(SPECS))
def test_core_equals_exact_integer_oracle(name, fl, lib):
    """C == the exact x100 arithmetic on every vector, exact halves included (0 mismatches)."""
    rng = np.random.default_rng(3)
    errors, reset, _, _ = sil.error_sequences(20_000, rng, fl, [])
    cp = ctrl_params(SPECS[name], fl.period_s, fl.scale, fl.q)
    u_c, _, _ = sil.c_controller(lib, cp.flat(), errors, reset)
    oracle = ExactCore(cp, fl.rate_hz, fl.q, fl.scale)
    u_x = np.empty(len(errors), dtype=np.int64)
    for k, (e, r) in enumerate(zip(errors.tolist(), reset.tolist(), strict=True)):
        if r:
            oracle.reset()
        u_x[k] = oracle.step(e)
    assert np.array_equal(u_c, u_x)


def test_an_unstable_filter_is_held_at_the_output_guard_alike(fl, lib):
    """An unstable recursion (a forward-Euler lead pole at 265 rad/s: |1 - pT| = 1.65) grows
    until its output reaches the guard of 2^24 counts, where the C and the Python block hold
    it identically (no 64-bit overflow)."""
    spec = ControllerSpec("lead", lead=(1.0, 1.0, 265.0), method="forward_euler", fixed_point=True)
    cp = ctrl_params(spec, fl.period_s, fl.scale, fl.q)
    errors = np.tile(np.array([1, -3, 2, 5], dtype=np.int64) * fl.q, 250)
    reset = np.zeros(len(errors), dtype=np.uint8)
    reset[0] = 1
    u_c, _, _ = sil.c_controller(lib, cp.flat(), errors, reset)
    block = build_controller(spec, fl.period_s)
    assert [block.step(e / fl.q) for e in errors.tolist()] == u_c.tolist()
    assert np.abs(u_c).max() == GUARD


def test_sil_every_kind_100k_vectors_bit_exact(sil_result):
    """Issue 16: >= 100 000 vectors per kind, 0 mismatches (the Python fixed-point blocks are
    the exact x100 integer arithmetic, exact halves included)."""
    d = sil_result.to_dict()
    assert set(d) >= {"vectors", "mismatches", "first_mismatch"}
    kinds = set(d["per_kind"])
    assert {"p", "lead", "pi", "pid", "pi-notch", "pid-lpf", "notch", "trapezoid"} <= kinds
    assert {"feed-forward K=1", "anti-windup conditional", "anti-windup back-calculation"} <= kinds
    assert {"shaper zv", "shaper zvd", "shaper mzv", "shaper ei", "shaper 2hump-ei"} <= kinds
    assert "shaper mzv (velocity/acceleration)" in kinds
    # the S-curves, each with the profile's governor, and one governed at a 0.5-BIT lead
    for sc in ("S-curve V=500/540 A=2000 J=8000 governor 3/800",
               "S-curve V=500/460 A=2000 J=8000 governor 3/800",
               "S-curve V=350/350 A=350 J=3500 governor 3/800",
               "S-curve V=500/540 A=2000 J=8000 governor 0.5/5000"):  # fmt: skip
        assert any(k.startswith(sc) for k in kinds), (sc, kinds)
    for k, v in d["per_kind"].items():
        assert v["vectors"] >= 100_000, k
        assert v["mismatches"] == 0, (k, d["first_mismatch"])
    assert d["mismatches"] == 0 and d["first_mismatch"] is None
    # the vectors do reach the cases binary floating point gets wrong
    assert d["per_kind"]["pi"]["exact_halves"] > 100 and d["per_kind"]["trapezoid"]["exact_halves"]


def test_exact_halves_are_rounded_away_from_zero_by_both(fl, lib):
    """PI 2.4/5 on whole counts: the exact value is often k + 1/2; the C and the Python block
    both round it away from zero (re-derived: the earlier float blocks misrounded some of them,
    e.g. 2.4 e + 0.05 (e + x) = -245.49999999999997 for the exact -245.5)."""
    spec = ControllerSpec("pi", kp=2.4, ki=5.0, fixed_point=True)
    cp = ctrl_params(spec, fl.period_s, fl.scale, fl.q)
    rng = np.random.default_rng(11)
    errors = rng.integers(-8191, 8192, 50_000) * fl.q
    reset = np.zeros(len(errors), dtype=np.uint8)
    reset[0] = 1
    u_c, _, ties = sil.c_controller(lib, cp.flat(), errors, reset)
    block = build_controller(spec, fl.period_s)
    acc, halves, float_wrong = 0, 0, 0
    for k, e in enumerate(errors.tolist()):
        u_py = block.step(e / fl.q)
        exact = Fraction(cp.kp * e + cp.kit * (e + acc), fl.scale * fl.q)
        acc += e
        assert u_py == u_c[k]
        if exact.denominator == 2:
            halves += 1
            assert ties[k] and abs(u_c[k]) == abs(exact) + Fraction(1, 2)  # away from zero
            v = 2.4 * (e / fl.q) + 0.05 * (e / fl.q + (acc - e) / fl.q)  # the old float blocks
            float_wrong += math.copysign(math.floor(abs(v) + 0.5), v) != u_c[k]
    assert halves > 100 and float_wrong > 0  # binary floats alone would misround some


@settings(max_examples=60, deadline=None)
@given(
    kind=st.sampled_from(["p", "pi", "pid"]),
    kp=st.integers(0, 1000).map(lambda v: v / 100),
    ki=st.integers(1, 2000).map(lambda v: v / 100),
    errors=st.lists(st.integers(-8191 * 10_000, 8191 * 10_000), min_size=1, max_size=200),
)
def test_core_equals_python_blocks(kind, kp, ki, errors, fl, lib):
    """Implementation equality (hypothesis): the C and the Python blocks, every output."""
    kw = {"kp": kp if kp or kind == "p" else 0.01}
    if kind == "p" and kw["kp"] == 0:
        kw["kp"] = 0.01
    if kind != "p":
        kw["ki"] = ki
    spec = ControllerSpec(kind, fixed_point=True, **kw)
    cp = ctrl_params(spec, fl.period_s, fl.scale, fl.q)
    e = np.array(errors, dtype=np.int64)
    reset = np.zeros(len(e), dtype=np.uint8)
    reset[0] = 1
    u_c, _, _ = sil.c_controller(lib, cp.flat(), e, reset)
    block = build_controller(spec, fl.period_s)
    assert [block.step(v / fl.q) for v in errors] == u_c.tolist()


@settings(max_examples=80, deadline=None)
@given(
    start=st.integers(159, 7546),
    target=st.integers(159, 7546),
    vmax=st.integers(10, 1000),
    accel=st.integers(10, 2000),
    decel=st.integers(10, 2000),
    rule=st.sampled_from(["exact", "thesis"]),
)
# issue 28: a short move the thesis rule brakes at its midpoint (2008.5 BITS to go, at 200.4
# BITS/s) with D = 13 > A = 10 stops 464 BITS short and creeps in at D T = 0.13 BITS/s: the
# move takes 3607.5 s.  C and Python agreed bit for bit; the Python side was sampled with its
# 3600-s default horizon and padded with the target, 0.98 BITS ahead of the C.
@example(start=159, target=4176, vmax=214, accel=10, decel=13, rule="thesis")
def test_trapezoid_matches_python(start, target, vmax, accel, decel, rule, fl, trap_lib):
    """C trapezoid == the Python fixed-point trapezoid, period by period, on the 1/rate^2
    grid, decisions at an exact equality included, over the whole move, however long."""
    spec = TrajectorySpec(vmax, accel, decel, stop_rule=rule)
    gen = TrapezoidTrajectory(spec, fl.period_s, fixed_point=True)
    py = gen.sample(start, target, max_time_s=None).position_bits[1:]
    assert gen.done and py[-1] == target  # the oracle itself ran to the end
    # as many periods as the move takes (a slow 10-BITS/s move of 1400 BITS takes > 100 000)
    n = max(100_000, len(py) + 10)
    c, _ = sil.c_trajectory(trap_lib, traj_params(spec, fl.rate_hz).flat(), start, target, n)
    m = max(len(py), len(c))
    py_q = np.full(m, target * fl.q)
    py_q[: len(py)] = np.rint(py * fl.q)
    c_q = np.full(m, target * fl.q)
    c_q[: len(c)] = c
    assert np.array_equal(py_q, c_q)
    assert c_q[-1] == target * fl.q  # reaches the target exactly


def test_loop_saturates_stops_at_limits_and_stalls(fl, lib):
    """The loop's guards: |u| <= u_max, never drives outward past a limit, stall stop."""
    n = 400
    hi = fl.limit_hi
    # held far below the target: saturates at +u_max
    u, _ = sil.c_loop(lib, fl, 4000, np.full(n, 1000))
    assert u.max() == fl.u_max and u.min() >= -fl.u_max
    # the sensor reads past the upper limit while the target is at it: never drives outward
    u, _ = sil.c_loop(lib, fl, hi, np.r_[np.full(10, hi - 300), np.full(n, hi + 5)])
    assert np.all(u[10:] <= 0)
    # the stall stop is off by default (SPEC 5): a stalled reading keeps the drive on
    assert fl.stall_periods == 0
    u, _ = sil.c_loop(lib, fl, 2000, np.full(250, 1990))
    assert np.all(u[100:] > 0)  # still driving long after 2 s of no movement


def test_the_stall_stop_when_the_profile_sets_it(profile):
    """With [loop] stall_stop_s = 2: no movement for 200 periods off target zeroes the
    drive, and it stays zero."""
    fl2 = firmware_loop(profile.replace(loop={"stall_stop_s": 2.0}))
    lib2 = sil.core_library(fl2)
    assert fl2.stall_periods == 200
    u, _ = sil.c_loop(lib2, fl2, 2000, np.full(fl2.stall_periods + 50, 1990))
    assert u[fl2.stall_periods - 1] > 0 and np.all(u[fl2.stall_periods :] == 0)


def test_cli_sil_json(run_cli):
    code, out = run_cli(["firmware", "sil", "--n", "2000", "--json"])
    assert code == 0
    import json

    d = json.loads(out)
    assert d["vectors"] >= 2000 * 10 and d["mismatches"] == 0 and d["first_mismatch"] is None


def test_cli_sil_exits_1_naming_the_first_mismatch(monkeypatch, capsys):
    """A mismatch is a failure: exit 1, the first mismatch named (a block made to differ)."""
    from vsatctl.control import pid

    real = pid.pi_step

    def off_by_one(kp, kit, lim, fx, e, acc):
        u, acc = real(kp, kit, lim, fx, e, acc)
        return (u + 1.0 if e == 255.0 else u), acc

    monkeypatch.setattr(pid, "pi_step", off_by_one)
    from vsatctl.cli.main import main

    assert main(["firmware", "sil", "--n", "2000"]) == 1
    cap = capsys.readouterr()
    assert "first mismatch" in cap.out and "SIL failed" in cap.err and "'pi'" not in cap.err
    assert "PI Kp=2.4 Ki=5" in cap.err


@pytest.fixture
def run_cli(capsys):
    from vsatctl.cli.main import main

    def run(args):
        code = main(args)
        return code, capsys.readouterr().out

    return run
