"""SIL of the beyond-PI blocks: the generated feed-forward and anti-windup against the Python
fixed-point blocks (``control.feedforward.feedforward_step``, ``control.antiwindup.
integrator_update``) on the same integer inputs.

Feed-forward inputs: the trapezoid's exact values (speeds in whole q per period, accelerations
in whole counts/s^2), arbitrary points of the q grid, zero velocity with either sign of
acceleration (the dead zone's direction at rest), the speed and acceleration limits.
Anti-windup inputs: accumulated errors within and beyond the limit, errors of both signs and
zero, commands saturated, exactly at the limit, one past it and far past it, of both signs.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..control import ControllerSpec
from ..control.antiwindup import integrator_update
from ..control.feedforward import DZ_STEP_BITS, DZ_TABLE_N, deadzone_at, feedforward_step
from ..control.fixedpoint import fixed_format
from ..control.fixedpoint import round_half_away as round_fw
from .params import FirmwareLoop, beyond_params
from .sil import c_antiwindup, c_feedforward, c_scurve


def _first(kind: str, bad: np.ndarray, **cols) -> dict | None:
    if not len(bad):
        return None
    k = int(bad[0])
    return {"kind": kind, "vector": k, **{n: float(v[k]) for n, v in cols.items()}}


def exact_halves(num: np.ndarray, den: int) -> int:
    """How many of the quotients num / den (int64) are exactly k + 1/2: the roundings binary
    floating point can get wrong, counted to show the vectors reach them."""
    two = 2 * np.abs(num.astype(np.int64))
    return int(np.count_nonzero((two % den == 0) & ((two // den) % 2 == 1)))


def feedforward_specs(fl: FirmwareLoop) -> dict[str, ControllerSpec]:
    base = dataclasses.replace(fl.controller, anti_windup=None, kt=None, acc_limit=None)
    base = dataclasses.replace(base, kind="pi") if base.kind not in ("pi", "pid") else base
    return {f"feed-forward K={k:g}": dataclasses.replace(base, feedforward=k)
            for k in (1.0, 0.55, 2.0, 10.0)}  # fmt: skip


def feedforward_inputs(n: int, rng: np.random.Generator, q: int, rate: int):
    """At least ``n`` (v_q, a_q): reference velocity [counts/s] and acceleration [counts/s^2]
    on the grid q."""
    vmax, amax = 100_000, 100_000
    v = [np.zeros(3), np.ones(2), -np.ones(2)]
    a = [np.array([0.0, q, -q]), np.array([q, -q]), np.array([q, -q])]
    edges = np.array([1, 350, 351, 1000, vmax])
    for s in (1, -1):
        v.append(s * edges * q)
        a.append(np.zeros(len(edges)))
        v.append(np.zeros(len(edges)))
        a.append(s * edges * q)
    total = sum(len(x) for x in v)
    while total < n:
        m = 10_000
        kind = int(rng.integers(0, 3))
        if kind == 0:  # a trapezoid's values: whole q per period, whole counts/s^2
            v.append(rng.integers(-vmax * rate, vmax * rate + 1, m) * rate)
            a.append(rng.choice([-1, 0, 1], m) * rng.integers(1, 2000, m) * q)
        elif kind == 1:  # anywhere on the grid
            v.append(rng.integers(-vmax * q, vmax * q + 1, m))
            a.append(rng.integers(-amax * q, amax * q + 1, m))
        else:  # small, near the sign changes
            v.append(rng.integers(-3 * q, 3 * q + 1, m))
            a.append(rng.integers(-3 * q, 3 * q + 1, m))
        total += m
    return np.concatenate(v).astype(np.int64), np.concatenate(a).astype(np.int64)


def feedforward_readings(n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` sensor readings [counts] for the dead-zone table: its breakpoints and one count
    either side, 0, the reading's full scale and past the table's end, and any count."""
    bp = np.arange(DZ_TABLE_N) * DZ_STEP_BITS
    edges = np.concatenate([bp, bp + 1, bp[1:] - 1, [0, 8191, 8193, 65535]])
    rest = rng.integers(0, 8192, max(n - len(edges), 0))
    return rng.permutation(np.concatenate([edges, rest])[:n]).astype(np.uint16)


def compare_feedforward(lib, fl: FirmwareLoop, rng: np.random.Generator, n: int):
    """Per gain: (name, vectors, mismatches, first mismatch, exact halves)."""
    dt, q, rate = fl.period_s, fl.q, fl.rate_hz
    v_q, a_q = feedforward_inputs(n, rng, q, rate)
    counts = feedforward_readings(len(v_q), rng)
    fx = fixed_format(fl.scale, dt)
    out = []
    for name, spec in feedforward_specs(fl).items():
        bp = beyond_params(fl.profile, fl.loop.effects, spec, None, dt, fl.scale, q)
        inv = [float(x) / fl.scale for x in (bp.ff_inv_c, bp.ff_inv_ca)]
        gain = bp.ff_gain / fl.scale
        if bp.ff_dz_up_table:
            tabs = [np.asarray(t, float) for t in (bp.ff_dz_up_table, bp.ff_dz_down_table)]
            dzs = [np.array([deadzone_at(float(r), t, fx) for r in counts.tolist()]) for t in tabs]
        else:
            dzs = [np.full(len(counts), float(bp.ff_dz_up)),
                   np.full(len(counts), float(bp.ff_dz_down))]
        u_c = c_feedforward(lib, bp.flat(), v_q, a_q, counts)
        u_py = np.array([feedforward_step(v / q, a / q, *inv, up, down, gain, fx)
                         for v, a, up, down in zip(v_q.tolist(), a_q.tolist(), dzs[0].tolist(),
                                                   dzs[1].tolist(), strict=True)])  # fmt: skip
        bad = np.flatnonzero(u_py != u_c)
        first = _first(name, bad, v_bits_s=v_q / q, a_bits_s2=a_q / q,
                       reading_bits=counts.astype(float), u_c=u_c, u_python=u_py)  # fmt: skip
        d = np.where(v_q != 0, v_q, a_q)
        dz = np.where(d > 0, dzs[0], np.where(d < 0, dzs[1], 0)).astype(np.int64)
        num = bp.ff_gain * (bp.ff_inv_c * v_q + bp.ff_inv_ca * a_q + dz * fl.scale * q)
        out.append((name, len(v_q), len(bad), first, exact_halves(num, fl.scale**2 * q)))
    return out


def antiwindup_specs(fl: FirmwareLoop) -> dict[str, ControllerSpec]:
    base = dataclasses.replace(fl.controller, feedforward=0.0, acc_limit=None, kt=None)
    if base.kind not in ("pi", "pid"):
        base = dataclasses.replace(base, kind="pi")
    return {
        "anti-windup conditional": dataclasses.replace(base, anti_windup="conditional"),
        "anti-windup back-calculation": dataclasses.replace(base, anti_windup="back-calculation"),
        "anti-windup back-calc kt 7.3": dataclasses.replace(
            base, anti_windup="back-calculation", kt=7.3
        ),
    }


def antiwindup_inputs(n: int, rng: np.random.Generator, q: int, emax: int, lim_q: int, umax: int):
    """At least ``n`` (x_q, e_q, u_cmd)."""
    xs, es, us = [], [], []
    edge_u = np.array([0, 1, -1, umax - 1, umax, umax + 1, -umax, -umax - 1, 3000, -3000])
    edge_x = np.array([0, lim_q, -lim_q, lim_q - q, 1 - lim_q, lim_q // 2])
    edge_e = np.array([0, 1, -1, q, -q, emax * q, -emax * q])
    g = np.stack(np.meshgrid(edge_x, edge_e, edge_u, indexing="ij")).reshape(3, -1)
    xs.append(g[0])
    es.append(g[1])
    us.append(g[2])
    total = g.shape[1]
    while total < n:
        m = 10_000
        xs.append(rng.integers(-(lim_q + lim_q // 4), lim_q + lim_q // 4 + 1, m))
        es.append(rng.integers(-emax * q, emax * q + 1, m))
        us.append(rng.integers(-3 * umax, 3 * umax + 1, m))
        total += m
    return tuple(np.concatenate(v).astype(np.int64) for v in (xs, es, us))


def compare_antiwindup(lib, fl: FirmwareLoop, rng: np.random.Generator, n: int):
    """Per mode: (name, vectors, mismatches, first mismatch, exact halves)."""
    dt, q = fl.period_s, fl.q
    fx = fixed_format(fl.scale, dt)
    out = []
    for name, spec in antiwindup_specs(fl).items():
        bp = beyond_params(fl.profile, fl.loop.effects, spec, None, dt, fl.scale, q)
        x, e, u = antiwindup_inputs(n, rng, q, 2**fl.adc_bits - 1, bp.aw_limit_q, fl.u_max)
        x_c = c_antiwindup(lib, bp.flat(), fl.u_max, x, e, u)
        lim, kt_ki = bp.aw_limit_q / q, bp.aw_kt_ki / fl.scale
        um = float(fl.u_max)
        x_py = np.array([
            integrator_update(xi / q, ei / q, float(ui), max(-um, min(um, float(ui))),
                              bp.aw_mode, lim, kt_ki, fx)
            for xi, ei, ui in zip(x.tolist(), e.tolist(), u.tolist(), strict=True)
        ])  # fmt: skip
        x_py_q = np.rint(x_py * q).astype(np.int64)
        bad = np.flatnonzero((x_py_q != x_c) | (x_py_q / q != x_py))
        first = _first(name, bad, acc_bits=x / q, error_bits=e / q, u_cmd=u, acc_c=x_c / q,
                       acc_python=x_py)  # fmt: skip
        halves = 0
        if bp.aw_mode == 3:  # the correction's rounding
            halves = exact_halves(bp.aw_kt_ki * (np.clip(u, -fl.u_max, fl.u_max) - u), fl.scale)
        out.append((name, len(x), len(bad), first, halves))
    return out


def shaper_inputs(n: int, rng: np.random.Generator, q: int, emax: int):
    """At least ``n`` references [q] with restart flags: steps, trapezoid-like ramps (whole q
    per period), random walks and arbitrary points of the grid over the sensor range."""
    segs = [np.full(200, emax * q), np.r_[np.zeros(100), np.full(300, emax * q)]]
    segs.append(np.tile([0, emax * q], 200))
    total = sum(len(s) for s in segs)
    while total < n:
        m = int(rng.integers(50, 3000))
        kind = int(rng.integers(0, 3))
        if kind == 0:  # a ramp at a whole speed, then a hold
            r0 = int(rng.integers(0, emax * q))
            v = int(rng.integers(-35_000, 35_001))
            seg = np.clip(r0 + v * np.minimum(np.arange(m), m // 2), 0, emax * q)
        elif kind == 1:
            walk = np.cumsum(rng.integers(-20_000, 20_001, m)) + int(rng.integers(0, emax * q))
            seg = np.clip(walk, 0, emax * q)
        else:
            seg = rng.integers(0, emax * q + 1, m)
        segs.append(seg)
        total += m
    r = np.concatenate(segs).astype(np.int64)
    reset = np.concatenate([np.r_[1, np.zeros(len(s) - 1)] for s in segs]).astype(np.uint8)
    return r, reset


def _shaper_halves(fl, r: np.ndarray, reset: np.ndarray) -> int:
    """Exact halves among the shaper's sums (each restart at rest, as the C)."""
    starts = np.flatnonzero(reset)
    starts = np.r_[0, starts] if (not len(starts) or starts[0] != 0) else starts
    ends = np.r_[starts[1:], len(r)]
    total = 0
    for a, b in zip(starts.tolist(), ends.tolist(), strict=True):
        seg = r[a:b]
        num = np.zeros(len(seg), dtype=np.int64)
        for n_i, a_i in zip(fl.shaper_taps, fl.shaper_amps, strict=True):
            past = np.r_[np.full(n_i, seg[0]), seg][: len(seg)]
            num += a_i * past
        total += exact_halves(num, fl.q)
    return total


def signal_inputs(n: int, rng: np.random.Generator, q: int, vmax_q: int, amax_q: int):
    """At least ``n`` signed velocities/accelerations [q] with restart flags: the S-curve's and
    the trapezoid's shapes (ramps, plateaus, sign changes), random walks and arbitrary values
    up to the limits the generator allows (scale x |x| < 2^31)."""
    segs = [np.full(200, vmax_q), np.full(200, -vmax_q), np.tile([amax_q, -amax_q], 200)]
    total = sum(len(s) for s in segs)
    while total < n:
        m = int(rng.integers(50, 3000))
        kind = int(rng.integers(0, 3))
        lim = vmax_q if rng.random() < 0.5 else amax_q
        if kind == 0:  # a ramp to a plateau and back, either sign
            k = np.arange(m)
            seg = np.minimum(np.minimum(k, m - k) * int(rng.integers(1, lim // 20 + 2)), lim)
            seg = seg * (1 if rng.random() < 0.5 else -1)
        elif kind == 1:
            seg = np.clip(np.cumsum(rng.integers(-lim // 50, lim // 50 + 1, m)), -lim, lim)
        else:
            seg = rng.integers(-lim, lim + 1, m)
        segs.append(seg)
        total += m
    x = np.concatenate(segs).astype(np.int64)
    reset = np.concatenate([np.r_[1, np.zeros(len(s) - 1)] for s in segs]).astype(np.uint8)
    return x, reset


def compare_shaper_signal(profile, rng: np.random.Generator, n: int):
    """The velocity/acceleration shaper (32-bit sums) of the issue-14 loop's MZV against the
    Python block on signed inputs: (name, vectors, mismatches, first mismatch, exact halves)."""
    from ..control.shaper import InputShaper
    from .params import firmware_loop
    from .sil import c_shaper, core_library

    fl = firmware_loop(profile.replace(loop={"shaper": "mzv", "feedforward": 0.0}))
    lib = core_library(fl)
    q = fl.q
    lim = (2**31 - 1) // fl.scale
    x, reset = signal_inputs(n, rng, q, min(lim, 2000 * q), lim)
    y_c = c_shaper(lib, fl, x, reset, signal=True)
    block = InputShaper(fl.shaper, fl.period_s)
    y_py = np.empty(len(x))
    for k, (v, z) in enumerate(zip(x.tolist(), reset.tolist(), strict=True)):
        if z or k == 0:
            block.reset(0.0)
        y_py[k] = block.step(v / q)
    y_py_q = np.rint(y_py * q).astype(np.int64)
    bad = np.flatnonzero((y_py_q != y_c) | (np.abs(y_py * q - y_py_q) > 1e-6))
    first = _first("shaper mzv (velocity/acceleration)", bad, x_q=x, y_c=y_c / q, y_python=y_py)
    num = np.zeros(len(x), dtype=np.int64)
    starts = np.flatnonzero(reset)
    for a, b in zip(starts.tolist(), [*starts[1:].tolist(), len(x)], strict=True):
        seg = x[a:b]
        for n_i, a_i in zip(fl.shaper_taps, fl.shaper_amps, strict=True):
            num[a:b] += a_i * np.r_[np.zeros(n_i, dtype=np.int64), seg][: len(seg)]
    return ("shaper mzv (velocity/acceleration)", len(x), len(bad), first, exact_halves(num, q))


def compare_shapers(profile, rng: np.random.Generator, n: int):
    """Per shaper kind (each its own generated configuration): (name, vectors, mismatches,
    first mismatch, exact halves)."""
    from ..control.shaper import KINDS, InputShaper
    from .params import firmware_loop
    from .sil import c_shaper, core_library

    out = []
    for kind in KINDS:
        fl = firmware_loop(profile.replace(loop={"shaper": kind, "feedforward": 0.0}))
        lib = core_library(fl)
        r, reset = shaper_inputs(n, rng, fl.q, 2**fl.adc_bits - 1)
        y_c = c_shaper(lib, fl, r, reset)
        block = InputShaper(fl.shaper, fl.period_s)
        q = fl.q
        y_py = np.empty(len(r))
        for k, (x, z) in enumerate(zip(r.tolist(), reset.tolist(), strict=True)):
            if z or k == 0:
                block.reset(x / q)
            y_py[k] = block.step(x / q)
        y_py_q = np.rint(y_py * q).astype(np.int64)
        bad = np.flatnonzero((y_py_q != y_c) | (np.abs(y_py * q - y_py_q) > 1e-6))
        first = _first(f"shaper {kind}", bad, r_bits=r / q, y_c=y_c / q, y_python=y_py)
        out.append((f"shaper {kind}", len(r), len(bad), first, _shaper_halves(fl, r, reset)))
    return out


# --- the S-curve ------------------------------------------------------------------------------
def scurve_programs(n: int, rng: np.random.Generator, lo: int, hi: int, per_move: int = 2500):
    """Operation sequences for the S-curve: (op, start, target) per period, at least ``n``
    periods.  op 1 resets at rest at start heading for target, 2 retargets, 3 stops (the
    nearest whole count the generator can stop at), 0 steps on.  Moves: random, short (1..60
    counts), onto and between the operating limits, retargets mid-move (reversals among them),
    stops mid-move and retargets of a move at rest."""
    ops, starts, targets = [], [], []

    def move(a: int, b: int, events: list[tuple[int, int, int]], length: int):
        op = np.zeros(length, dtype=np.uint8)
        st = np.full(length, a, dtype=np.int32)
        tg = np.full(length, b, dtype=np.int32)
        op[0] = 1
        for k, code, t in events:
            if 0 < k < length:
                op[k] = code
                tg[k:] = t
        ops.append(op)
        starts.append(st)
        targets.append(tg)
        return length

    fixed = [(lo, hi), (hi, lo), (lo, lo + 1), (hi, hi - 1), (1000, 4000), (4000, 1000),
             (1000, 1100), (1100, 1000), (2000, 2000)]  # fmt: skip
    total = 0
    for a, b in fixed:
        total += move(a, b, [], per_move)
    total += move(1000, 4000, [(300, 2, 1500)], per_move)  # reversal while cruising up
    total += move(4000, 1000, [(120, 2, 4500)], per_move)  # reversal while accelerating down
    total += move(1000, 4000, [(400, 3, 0)], per_move)  # stop while cruising
    total += move(2000, 2000, [(10, 2, 2003)], 600)  # retarget at rest
    while total < n:
        kind = int(rng.integers(0, 5))
        a = int(rng.integers(lo, hi + 1))
        if kind == 0:  # random move
            b = int(rng.integers(lo, hi + 1))
            ev = []
        elif kind == 1:  # short move
            b = int(np.clip(a + rng.integers(-60, 61), lo, hi))
            ev = []
        elif kind == 2:  # retargets mid-move (anywhere in range: reversals included)
            b = int(rng.integers(lo, hi + 1))
            ks = np.sort(rng.integers(1, 800, int(rng.integers(1, 4))))
            ev = [(int(k), 2, int(rng.integers(lo, hi + 1))) for k in ks]
        elif kind == 3:  # a stop mid-move
            b = int(rng.integers(lo, hi + 1))
            ev = [(int(rng.integers(1, 600)), 3, 0)]
        else:  # onto a limit, from near it or far
            b = lo if rng.random() < 0.5 else hi
            ev = []
        total += move(a, b, ev, per_move)
    return np.concatenate(ops), np.concatenate(starts), np.concatenate(targets)


def compare_scurve(lib, fl: FirmwareLoop, rng: np.random.Generator, n: int, spec=None):
    """The C S-curve against ``control.scurve`` in fixed point over at least ``n`` periods:
    (name, vectors, mismatches, first mismatch, exact halves).  Every period compares the
    desired position, the velocity and acceleration handed to the feed-forward, and done."""
    from ..control.scurve import P_UNITS, SCurveTrajectory, fixed_limits, stop_units

    tr_spec = spec or fl.trajectory
    sc = tr_spec.scurve(fixed_point=True)
    gen = SCurveTrajectory(sc, fl.period_s)
    vu, vd, at, rate = fixed_limits(sc.vmax_bits_s, sc.vmax_down, sc.accel_bits_s2, fl.period_s)
    op, st, tg = scurve_programs(n, rng, fl.limit_lo, fl.limit_hi)
    # the governor's input: a lead of the reference over the reading that crosses its limit
    # both ways (any lead when it is off: it must change nothing then)
    gov = [0, 0]
    if sc.governor_bits is not None:  # quantised as firmware.params.scurve_params does
        gov = [int(round_fw(sc.governor_bits * 100.0)),
               int(math.floor(sc.governor_decel_bits_s2 * fl.period_s * 100.0 + 1e-9))]
    span = 2 * max(gov[0], 100)
    lead = rng.integers(-span, span + 1, size=len(op))
    out_c, v_c, a_c, done_c = c_scurve(lib, [vu, vd, at, *gov], op, st, tg, lead)
    q, units, step = fl.q, int(P_UNITS), 100 // rate
    m = len(op)
    out_py = np.empty(m, dtype=np.int64)
    v_py, a_py = np.empty(m, dtype=np.int64), np.empty(m, dtype=np.int64)
    done_py = np.empty(m, dtype=np.uint8)
    sums = np.empty(m, dtype=np.int64)
    s = gen._s
    for k, (o, a, b) in enumerate(zip(op.tolist(), st.tolist(), tg.tolist(), strict=True)):
        if o == 1:
            gen.reset(a, b)
        elif o == 2:
            gen.retarget(b)
        elif o == 3:  # the nearest whole count the inner generator can stop at, outward
            p, v = int(s[0]), int(s[1])
            d = step * stop_units(abs(v), at)
            gen.retarget(-(-(p + d) // units) if v >= 0 else (p - d) // units)
        out_py[k] = round(gen.step(lead[k] / 100.0) * q)
        v_py[k], a_py[k] = round(gen.velocity * q), round(gen.acceleration * q)
        done_py[k] = gen.done
        sums[k] = int(s[4])
    bad = np.flatnonzero((out_py != out_c) | (v_py != v_c) | (a_py != a_c) | (done_py != done_c))
    name = (f"S-curve V={sc.vmax_bits_s:g}/{sc.vmax_down:g} A={sc.accel_bits_s2:g} "
            f"J={sc.jerk_bits_s3:g}")  # fmt: skip
    if sc.governor_bits is not None:
        name += f" governor {sc.governor_bits:g}/{sc.governor_decel_bits_s2:g}"
    first = _first(name, bad, op=op, target=tg, desired_c=out_c / q, desired_python=out_py / q,
                   v_c=v_c / q, v_python=v_py / q, a_c=a_c / q, a_python=a_py / q)  # fmt: skip
    # the reference's roundings of an exact half (window sums of k + 1/2 hundredths)
    halves = exact_halves(sums[done_py == 0], 100 * gen.window)
    return name, m, len(bad), first, halves


#: the S-curves of the SIL besides the profile's own: the issue-14 loop's (down slower than up)
#: and the thesis's trapezoid limits with a jerk of 10 A
SIL_SCURVES = (
    {"vmax_bits_s": 500.0, "vmax_down_bits_s": 460.0, "accel_bits_s2": 2000.0,
     "jerk_bits_s3": 8000.0},
    # a governor that fires on any lead over 0.5 BIT and cuts 50 BITS/s a period
    {"vmax_bits_s": 500.0, "vmax_down_bits_s": 540.0, "accel_bits_s2": 2000.0,
     "jerk_bits_s3": 8000.0, "governor_bits": 0.5, "governor_decel_bits_s2": 5000.0},
    {"vmax_bits_s": 350.0, "vmax_down_bits_s": None, "accel_bits_s2": 350.0,
     "jerk_bits_s3": 3500.0},
)  # fmt: skip


def compare_scurves(profile, rng: np.random.Generator, n: int):
    """The profile's S-curve (if its loop has one) and :data:`SIL_SCURVES`, each its own
    generated configuration (the window is a compile-time size), over ``n`` periods each."""
    from .params import firmware_loop
    from .sil import core_library

    loops = []
    if profile.loop.trajectory == "scurve":  # the [loop] data: its own S-curve
        loops.append(profile)
    for lim in SIL_SCURVES:
        loops.append(profile.replace(loop={"trajectory": "scurve", **lim}))
    out, seen = [], set()
    for prof in loops:
        fl = firmware_loop(prof)
        key = (*fl.scurve.flat(), fl.scurve.n)
        if key in seen:
            continue
        seen.add(key)
        out.append(compare_scurve(core_library(fl), fl, rng, n))
    return out
