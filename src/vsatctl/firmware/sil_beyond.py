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

import numpy as np

from ..control import ControllerSpec
from ..control.antiwindup import integrator_update
from ..control.feedforward import feedforward_step
from ..control.fixedpoint import fixed_format
from .params import FirmwareLoop, beyond_params
from .sil import c_antiwindup, c_feedforward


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


def compare_feedforward(lib, fl: FirmwareLoop, rng: np.random.Generator, n: int):
    """Per gain: (name, vectors, mismatches, first mismatch, exact halves)."""
    dt, q, rate = fl.period_s, fl.q, fl.rate_hz
    v_q, a_q = feedforward_inputs(n, rng, q, rate)
    fx = fixed_format(fl.scale, dt)
    out = []
    for name, spec in feedforward_specs(fl).items():
        bp = beyond_params(fl.profile, spec, None, dt, fl.scale, q)
        c = (bp.ff_inv_c, bp.ff_inv_ca, bp.ff_dz_up, bp.ff_dz_down, bp.ff_gain)
        coefs = [float(x) / fl.scale for x in c[:2]] + [float(c[2]), float(c[3])]
        coefs.append(c[4] / fl.scale)
        u_c = c_feedforward(lib, bp.flat(), v_q, a_q)
        u_py = np.array([feedforward_step(v / q, a / q, *coefs, fx)
                         for v, a in zip(v_q.tolist(), a_q.tolist(), strict=True)])  # fmt: skip
        bad = np.flatnonzero(u_py != u_c)
        first = _first(name, bad, v_bits_s=v_q / q, a_bits_s2=a_q / q, u_c=u_c, u_python=u_py)
        d = np.where(v_q != 0, v_q, a_q)
        dz = np.where(d > 0, bp.ff_dz_up, np.where(d < 0, bp.ff_dz_down, 0))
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
        bp = beyond_params(fl.profile, spec, None, dt, fl.scale, q)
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
