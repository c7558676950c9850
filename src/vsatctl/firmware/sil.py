"""``vsatctl firmware sil``: the generated control core, compiled with the host C compiler,
against the Python fixed-point blocks on the same error sequences (software in the loop).

The core is loaded with ctypes (the standard library: cffi is not a dependency of vsatctl and
the interface is four plain functions).  The C runs a whole sequence per call; the Python
blocks step the same errors one by one.  Sequences: random (whole counts, 1/Q fractions, random
walks), edge cases (saturating errors, sign changes, +/-1, +/-255, +/-256, the sensor's full
scale, the int32 limits of the error input, long one-signed runs that wind the accumulator up
to and through its limit, targets at the operating limits) and errors recorded from simulated
fixed-point moves.  Trapezoids: random, short, at-the-limit and asymmetric moves, both stop
rules.  S-curves (``sil_beyond``): random, short and at-the-limit moves, retargets mid-move
(reversals) and stops.
"""

from __future__ import annotations

import ctypes
import hashlib
import tempfile
from dataclasses import asdict, dataclass, field
from functools import cache
from pathlib import Path

import numpy as np

from ..control import ControllerSpec, TrajectorySpec, TrapezoidTrajectory, build_controller
from ..control.coefficients import ctrl_params
from ..control.pid import KINDS
from ..errors import ConfigError
from ..profile import Profile
from .generate import CORE_HEADERS, CORE_SOURCES, generate, template_text
from .params import FirmwareLoop, firmware_loop, traj_params
from .toolchain import HOST_SHARED_CFLAGS, host_cc, run

HOST_CFLAGS = (*HOST_SHARED_CFLAGS, "-DVSAT_SIL_TRACE")
INT32_MAX = 2**31 - 1


# --- the C side ----------------------------------------------------------------------------
@cache
def _compile(tree_key: str, config_h: str) -> ctypes.CDLL:
    """Compile the control core + the SIL shim into a shared library (cached per config)."""
    d = Path(tempfile.mkdtemp(prefix=f"vsat-sil-{tree_key[:8]}-"))
    for name in (*CORE_HEADERS, *CORE_SOURCES, "sil_shim.c"):
        (d / name).write_text(template_text(name), encoding="utf-8")
    (d / "vsat_config.h").write_text(config_h, encoding="utf-8")
    lib = d / "libvsat_sil.so"
    run(
        [host_cc(), *HOST_CFLAGS, "-o", str(lib), *CORE_SOURCES, "sil_shim.c"],
        "host cc (SIL)",
        cwd=d,
    )
    so = ctypes.CDLL(str(lib))
    i64p, i32p, u8p = (ctypes.POINTER(t) for t in (ctypes.c_int64, ctypes.c_int32, ctypes.c_uint8))
    so.vsat_sil_ctrl.argtypes = [i64p, i32p, u8p, i64p, i64p, u8p, ctypes.c_size_t]
    so.vsat_sil_ctrl.restype = None
    so.vsat_sil_traj.argtypes = [i64p, ctypes.c_int32, ctypes.c_int32, i32p, u8p, ctypes.c_size_t]
    so.vsat_sil_traj.restype = ctypes.c_size_t
    u16p, i16p = ctypes.POINTER(ctypes.c_uint16), ctypes.POINTER(ctypes.c_int16)
    so.vsat_sil_loop.argtypes = [
        i64p, i64p, i64p, i64p, i64p, ctypes.c_int16, u16p, i16p, u8p, ctypes.c_size_t,
    ]  # fmt: skip
    so.vsat_sil_shaper.argtypes = [i64p, i32p, u8p, i32p, ctypes.c_size_t]
    so.vsat_sil_shaper.restype = None
    so.vsat_sil_loop.restype = None
    so.vsat_sil_ff.argtypes = [i64p, i64p, i64p, u16p, i64p, ctypes.c_size_t]
    so.vsat_sil_ff.restype = None
    so.vsat_sil_aw.argtypes = [i64p, ctypes.c_int64, i64p, i64p, i64p, i64p, ctypes.c_size_t]
    so.vsat_sil_aw.restype = None
    so.vsat_sil_shaper_signal.argtypes = [i64p, i32p, u8p, i32p, ctypes.c_size_t]
    so.vsat_sil_shaper_signal.restype = None
    so.vsat_sil_scurve.argtypes = [
        i64p, u8p, i32p, i32p, i32p, i32p, i32p, i32p, u8p, ctypes.c_size_t
    ]  # fmt: skip
    so.vsat_sil_scurve.restype = None
    return so


def core_library(fl: FirmwareLoop) -> ctypes.CDLL:
    """The host build of the control core with ``fl``'s constants header."""
    with tempfile.TemporaryDirectory() as d:
        generate(fl, d)
        config_h = (Path(d) / "vsat_config.h").read_text(encoding="utf-8")
    return _compile(hashlib.sha256(config_h.encode()).hexdigest(), config_h)


def _arr(values, dtype) -> np.ndarray:
    return np.ascontiguousarray(values, dtype=dtype)


def _call(fn, *args):
    """``fn`` of ``args``, each array passed as a pointer to its elements (of its own dtype)."""
    return fn(*(
        a.ctypes.data_as(ctypes.POINTER(np.ctypeslib.as_ctypes_type(a.dtype)))
        if isinstance(a, np.ndarray) else a
        for a in args
    ))  # fmt: skip


def c_controller(lib, flat: list[int], error_q: np.ndarray, reset: np.ndarray):
    """Run the C controller over a sequence: (u, inner, ties) arrays (inner: the filtered
    derivative of a PID with low-pass, or the output before a notch)."""
    e = _arr(error_q, np.int32)
    u, inner = np.empty(len(e), dtype=np.int64), np.empty(len(e), dtype=np.int64)
    ties = np.empty(len(e), dtype=np.uint8)
    _call(lib.vsat_sil_ctrl, _arr(flat, np.int64), e, _arr(reset, np.uint8), u, inner, ties, len(e))
    return u, inner, ties


def c_trajectory(lib, flat: list[int], start: int, target: int, max_steps: int):
    """The C trapezoid's desired positions [q] per period, and whether a decision up to that
    period was taken at an exact equality."""
    out = np.empty(max_steps, dtype=np.int32)
    ties = np.empty(max_steps, dtype=np.uint8)
    n = _call(lib.vsat_sil_traj, _arr(flat, np.int64), int(start), int(target), out, ties,
              max_steps)  # fmt: skip
    return out[:n], ties[:n]


def c_loop(lib, fl: FirmwareLoop, target: int, counts: np.ndarray):
    """The host build of the whole loop over recorded sensor readings: (u, ties) per period
    (ties: a rounding of an exact half or a trajectory decision at an exact equality)."""
    sc = fl.scurve.flat() if fl.scurve is not None else [0] * 6
    flats = (
        fl.ctrl.flat(),
        fl.traj.flat() if fl.traj else [0, 0, 0, 0],
        [fl.traj_kind, fl.u_max, fl.limit_lo, fl.limit_hi, fl.stall_periods, *sc],
        fl.beyond.flat(),
        shaper_flat(fl),
    )
    c = _arr(counts, np.uint16)
    u = np.empty(len(c), dtype=np.int16)
    ties = np.empty(len(c), dtype=np.uint8)
    _call(lib.vsat_sil_loop, *(_arr(f, np.int64) for f in flats), int(target), c, u, ties, len(c))
    return u, ties


def shaper_flat(fl: FirmwareLoop) -> list[int]:
    """The shaper's taps as the SIL shim takes them: n, delays, amplitudes x scale."""
    return [len(fl.shaper_taps), *fl.shaper_taps, *fl.shaper_amps]


def c_shaper(lib, fl: FirmwareLoop, r_q: np.ndarray, reset: np.ndarray, *, signal=False):
    """The C shaper's output [q] over references [q] (restarting at rest where ``reset``: at
    the first reference, or at 0 for a ``signal``, the velocity/acceleration shaper)."""
    r = _arr(r_q, np.int32)
    y = np.empty(len(r), dtype=np.int32)
    fn = lib.vsat_sil_shaper_signal if signal else lib.vsat_sil_shaper
    _call(fn, _arr(shaper_flat(fl), np.int64), r, _arr(reset, np.uint8), y, len(r))
    return y


def c_scurve(lib, flat: list[int], op: np.ndarray, start: np.ndarray, target: np.ndarray,
             lead_x100: np.ndarray | None = None):  # fmt: skip
    """The C S-curve over a sequence of operations (0 step, 1 reset, 2 retarget, 3 stop before
    the step) and the governor's lead of each period [0.01 count] (default 0): (desired [q],
    velocity [q], acceleration [q], done) per period.  ``flat``: vmax up, down, A T, the
    governor's lead limit and step (:meth:`SCurveParams.flat`)."""
    o = _arr(op, np.uint8)
    n = len(o)
    ld = _arr(np.zeros(n) if lead_x100 is None else lead_x100, np.int32)
    out, v, a = (np.empty(n, dtype=np.int32) for _ in range(3))
    done = np.empty(n, dtype=np.uint8)
    _call(lib.vsat_sil_scurve, _arr([*flat, 0, 0, 0][:6], np.int64), o, _arr(start, np.int32),
          _arr(target, np.int32), ld, out, v, a, done, n)  # fmt: skip
    return out, v, a, done


def c_feedforward(
    lib, flat: list[int], v_q: np.ndarray, a_q: np.ndarray, counts: np.ndarray
) -> np.ndarray:
    """The C feed-forward [counts] over reference velocities and accelerations in q and
    sensor readings [counts]."""
    v = _arr(v_q, np.int64)
    u = np.empty(len(v), dtype=np.int64)
    _call(lib.vsat_sil_ff, _arr(flat, np.int64), v, _arr(a_q, np.int64), _arr(counts, np.uint16),
          u, len(v))  # fmt: skip
    return u


def c_antiwindup(lib, flat: list[int], u_max: int, acc_q, e_q, u_cmd) -> np.ndarray:
    """The C anti-windup update x(k+1) [q] of each (x, e, u_cmd), u_sat = sat(u_cmd)."""
    x, e, u = (_arr(v, np.int64) for v in (acc_q, e_q, u_cmd))
    out = np.empty(len(x), dtype=np.int64)
    _call(lib.vsat_sil_aw, _arr(flat, np.int64), int(u_max), x, e, u, out, len(x))
    return out


# --- the sequences -------------------------------------------------------------------------
def recorded_errors(profile: Profile, fl: FirmwareLoop) -> list[np.ndarray]:
    """Error sequences [BITS] recorded from simulated fixed-point moves of the firmware's loop
    (with and without its trajectory)."""
    from ..sim import Scenario, Simulator

    sim = Simulator(profile)
    spec, traj = fl.controller, fl.trajectory
    lo, hi = fl.limit_lo, fl.limit_hi
    moves = [(1000, 4000, traj), (1000, 1100, None), (4000, hi, traj), (3000, lo, None)]
    out = []
    for a, b, tr in moves:
        loop = fl.loop.replace(controller=spec, trajectory=tr)
        r = sim.run(Scenario.from_loop(loop, start_bits=float(a), target_bits=float(b)))
        out.append(np.asarray(r.error_bits))
    return out


def error_sequences(n: int, rng: np.random.Generator, fl: FirmwareLoop, recorded: list[np.ndarray]):
    """At least ``n`` errors [q] with reset flags and the name of each vector's family."""
    q, emax = fl.q, 2**fl.adc_bits - 1
    segs: list[tuple[str, np.ndarray]] = []
    for e in recorded:
        segs.append(("recorded", np.rint(e * q).astype(np.int64)))
    const = 3000
    for v in (emax, -emax, 255, -255, 1):
        segs.append(("saturation/accumulator", np.full(const, v * q)))
    for v in (1, 255, 256, emax):
        segs.append(("sign changes", np.tile([v * q, -v * q], 500)))
    segs.append(("int32 limits", np.tile([INT32_MAX, -INT32_MAX, INT32_MAX, 0], 50)))
    segs.append(
        (
            "one-signed run and unwind",
            np.concatenate([np.full(2000, emax * q), np.full(4000, -emax * q)]),
        )
    )
    segs.append(("small fractions", np.arange(-500, 501)))
    segs.append(("ties", np.repeat(np.arange(-400, 401), 3) * q // 2))
    for lim in (fl.limit_lo, fl.limit_hi):
        counts = lim + rng.integers(-40, 41, 1000)
        segs.append(("targets at the limits", (lim - counts) * q))
    total = sum(len(s) for _, s in segs)
    while total < n:
        length = int(rng.integers(1, 2000))
        kind = int(rng.integers(0, 3))
        if kind == 0:
            s = ("random counts", rng.integers(-emax, emax + 1, length) * q)
        elif kind == 1:
            s = ("random fractions", rng.integers(-emax * q, emax * q + 1, length))
        else:
            walk = np.clip(np.cumsum(rng.normal(0, 40, length)), -emax, emax)
            s = ("random walk", np.rint(walk * q).astype(np.int64))
        segs.append(s)
        total += length
    errors = np.concatenate([s for _, s in segs]).astype(np.int64)
    reset = np.concatenate([np.r_[1, np.zeros(len(s) - 1)] for _, s in segs]).astype(np.uint8)
    family = np.concatenate([np.full(len(s), i) for i, (_, s) in enumerate(segs)])
    names = [name for name, _ in segs]
    return errors, reset, family, names


# --- comparison ----------------------------------------------------------------------------
@dataclass
class SilResult:
    """``mismatches`` counts every vector where the C and the Python fixed-point blocks differ
    (both are the exact x100 integer arithmetic: any mismatch is a real difference).
    ``exact_halves``: vectors whose exact value is k + 1/2 (rounded away from zero by both) or
    whose trajectory decision is an exact equality -- the cases binary floating point would
    get wrong, counted to show the vectors reach them."""

    vectors: int = 0
    mismatches: int = 0
    first_mismatch: dict | None = None
    exact_halves: int = 0
    per_kind: dict = field(default_factory=dict)
    compiler: str = ""

    def to_dict(self) -> dict:
        return {**asdict(self), "binding": "ctypes"}

    def summary(self) -> str:
        lines = [
            f"SIL: control core ({self.compiler}, ctypes) against the Python fixed-point blocks"
        ]
        for k, v in self.per_kind.items():
            lines.append(
                f"  {k:<30} {v['vectors']:>9,} vectors  {v['mismatches']:>6} mismatches"
                f"  ({v['exact_halves']:,} exact halves)"
            )
        lines.append(
            f"  {'total':<30} {self.vectors:>9,} vectors  {self.mismatches:>6} mismatches"
            f"  ({self.exact_halves:,} exact halves)"
        )
        if self.first_mismatch:
            lines.append(f"first mismatch: {self.first_mismatch}")
        return "\n".join(lines)

    def add(self, kind: str, vectors: int, mism: int, first: dict | None, halves: int) -> None:
        self.vectors += vectors
        self.mismatches += mism
        self.exact_halves += halves
        self.per_kind[kind] = {"vectors": vectors, "mismatches": mism, "exact_halves": halves}
        if first is not None and self.first_mismatch is None:
            self.first_mismatch = first


def sil_specs() -> dict[str, ControllerSpec]:
    """Every controller kind of the fixed-point mode (thesis gains), plus anti-windup."""
    specs = {k: ControllerSpec(k, fixed_point=True) for k in KINDS}
    specs["pi acc_limit 500"] = ControllerSpec("pi", acc_limit=500.0, fixed_point=True)
    specs["pid-lpf acc_limit 300"] = ControllerSpec("pid-lpf", acc_limit=300.0, fixed_point=True)
    specs["lead tustin"] = ControllerSpec("lead", method="tustin", fixed_point=True)
    return specs


def compare_controller(
    lib, spec: ControllerSpec, fl: FirmwareLoop, errors, reset, family, names
) -> tuple[int, int, dict | None, int]:
    dt, scale, q = fl.period_s, fl.scale, fl.q
    cp = ctrl_params(spec, dt, scale, q)
    u_c, inner_c, ties = c_controller(lib, cp.flat(), errors, reset)
    block = build_controller(spec, dt, scale=scale)
    step, rst = block.step, block.reset
    e_bits = (errors / q).tolist()
    u_py = np.empty(len(errors))
    inner_py = np.zeros(len(errors))
    # the inner signal: the PID's filtered derivative, the chain's output before the notch
    chain = cp.has_notch and cp.kind != "none"
    if chain:  # the controller and the notch after it, stepped one after the other

        def step(e):
            v = block.controller.step(e)
            step.inner = v
            return block.filter.step(v)

    for k, (e, r) in enumerate(zip(e_bits, reset.tolist(), strict=True)):
        if r:
            rst()
        u_py[k] = step(e)
        if cp.has_lpf:
            inner_py[k] = block.derivative
        elif chain:
            inner_py[k] = step.inner
    inner = cp.has_lpf or chain
    if not inner:
        inner_c = inner_py
    bad = np.flatnonzero((u_py != u_c) | (inner_py != inner_c))
    first = None
    if len(bad):
        k = int(bad[0])
        first = {
            "kind": spec.label(),
            "vector": k,
            "family": names[family[k]],
            "error_bits": float(e_bits[k]),
            "u_c": int(u_c[k]),
            "u_python": float(u_py[k]),
            "exact_half": bool(ties[k]),
        }
    return len(errors), len(bad), first, int(np.count_nonzero(ties))


def compare_trajectories(lib, fl: FirmwareLoop, rng: np.random.Generator, n: int):
    """C and Python fixed-point trapezoids period by period: (vectors, mismatches, first,
    moves with a decision taken at an exact equality)."""
    lo, hi = fl.limit_lo, fl.limit_hi
    specs = [fl.trajectory if fl.traj is not None else TrajectorySpec()] + [
        TrajectorySpec(v, a, d, stop_rule=rule)
        for v, a, d in ((350, 350, None), (500, 400, 200), (350, 200, 200), (100, 1000, 50))
        for rule in ("exact", "thesis")
    ]
    vectors, mism, first, halves = 0, 0, None, 0
    moves = [(lo, hi), (hi, lo), (lo, lo + 1), (hi, hi - 7), (1000, 4000), (2000, 2000)]
    while vectors < n:
        for spec in specs:
            tp = traj_params(spec, fl.rate_hz)
            gen = TrapezoidTrajectory(spec, fl.period_s, fixed_point=True)
            for a, b in moves:
                # the whole move (a thesis-rule move with D > A can creep in for hours)
                py = gen.sample(a, b, max_time_s=None).position_bits[1:]
                c, ties = c_trajectory(lib, tp.flat(), a, b, max(len(py) + 10, 10))
                m = max(len(py), len(c), 1)
                vectors += m
                halves += int(len(c) > 0 and ties[-1])
                # after its last step a trapezoid holds the target
                py_q = np.full(m, b * fl.q, dtype=np.int64)
                py_q[: len(py)] = np.rint(py * fl.q)
                c_q = np.full(m, b * fl.q, dtype=np.int64)
                c_q[: len(c)] = c
                bad = np.flatnonzero(py_q != c_q)
                if len(py) and not np.array_equal(py, py_q[: len(py)] / fl.q):
                    bad = np.union1d(bad, [0])  # a Python position off the q grid
                if len(bad):
                    mism += len(bad)
                    if first is None:
                        first = {"kind": f"trapezoid {spec}", "move": [a, b],
                                 "period": int(bad[0])}  # fmt: skip
            moves = [tuple(int(v) for v in rng.integers(lo, hi + 1, 2)) for _ in range(8)]
            short = int(rng.integers(lo, hi - 60))
            moves += [(short, short + int(rng.integers(1, 60)))]
    return vectors, mism, first, halves


def run_sil(profile: Profile, *, n: int = 100_000, seed: int = 1) -> SilResult:
    """Every controller kind over at least ``n`` vectors, the trapezoids over ``n`` periods,
    and the feed-forward (four gains) and anti-windup (conditional, back-calculation) over
    ``n`` inputs each, every input shaper kind over ``n`` references and the S-curves (the
    profile's and two more) over ``n`` periods each, C against Python."""
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**63:
        raise ConfigError(f"seed must be an integer within 0..2^63-1, got {seed!r}")
    fl = firmware_loop(profile)
    lib = core_library(fl)
    rng = np.random.default_rng(seed)
    errors, reset, family, names = error_sequences(n, rng, fl, recorded_errors(profile, fl))
    res = SilResult(compiler=Path(host_cc()).name)
    for name, spec in sil_specs().items():
        res.add(name, *compare_controller(lib, spec, fl, errors, reset, family, names))
    res.add("trapezoid", *compare_trajectories(lib, fl, rng, n))
    from .sil_beyond import (
        compare_antiwindup,
        compare_feedforward,
        compare_scurves,
        compare_shaper_signal,
        compare_shapers,
    )

    for row in compare_feedforward(lib, fl, rng, n):
        res.add(*row)
    for row in compare_antiwindup(lib, fl, rng, n):
        res.add(*row)
    for row in compare_shapers(profile, rng, n):
        res.add(*row)
    res.add(*compare_shaper_signal(profile, rng, n))
    for row in compare_scurves(profile, rng, n):
        res.add(*row)
    return res
