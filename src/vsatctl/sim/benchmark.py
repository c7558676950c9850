"""The simulator benchmark of issue 8 (``vsatctl bench``, ``benchmarks/bench_simulation.py``).

(a) One 15-s 1000 -> 4000 BITS move, PI 2.4/5 + the 350/350 trapezoid, full nonlinear plant
    with every hardware effect (integer BITS and PWM, saturation, current limit, dead-zone
    stiction, coulomb + viscous friction, the one-period delay, gravity through the linkage,
    correction gain 1.5), simulated by vsatctl's batch kernel and by python-control: the same
    closed loop built here as a discrete-time ``control.nlsys`` at the plant step (1 ms; the
    controller, the trapezoid and the held input are states updated every 10th step) and run
    with ``control.input_output_response``.  A continuous ``solve_ivp`` model is deliberately
    not used: it would neither be the same hybrid loop nor python-control's fastest form.
(b) Batch throughput: N = 1, 100, 10 000 Monte-Carlo scenarios (sampled from the default
    spread: random moves over the whole operating range, uncertain Mm, Ra, friction, dead
    zone, loads, wind; nonlinear plant).
(c) Peak memory (tracemalloc) of the 10 000 sweep, and the working memory of one chunk for two
    sweep sizes (it must not grow with N).

Timings are medians over repeats, measured after the JIT warm-up (reported apart).
"""

from __future__ import annotations

import math
import os
import platform
import statistics
import time
import tracemalloc
from collections.abc import Callable

import numpy as np

from ..control.pid import ControllerSpec
from ..control.trajectory import TrajectorySpec
from ..plant.effects import HardwareEffects
from ..plant.params import G_M_S2, AxisParams
from ..profile import Profile, load_profile
from . import kernel as K
from .batch import default_workers, simulate_batch, warm_up
from .montecarlo import KEPT, run_montecarlo
from .scenario import Scenario
from .table import context_for

TARGETS = {
    "speedup_vs_python_control": 100.0,  # at least
    "max_abs_diff_bits": 1.0,  # at most
    "single_move_s": 1e-3,  # at most
    "batch_10000_s": 10.0,  # at most
}


def bench_scenario() -> Scenario:
    """Benchmark (a): the 15-s large move with PI + trapezoid and all hardware effects."""
    return Scenario(
        1000,
        4000,
        ControllerSpec("pi", kp=2.4, ki=5.0),
        TrajectorySpec(350.0, 350.0),
        plant="nonlinear",
        effects=HardwareEffects(correction=1.5, delay=True, gravity="linkage"),
        duration_s=15.0,
    )


# --- python-control baseline -----------------------------------------------------------------
def python_control_loop(profile: Profile | None = None, scenario: Scenario | None = None):
    """The benchmark's closed loop as a discrete-time ``control.nlsys`` at the plant step.

    States: stroke x [m], velocity v [m/s], trajectory position and velocity [BITS, BITS/s],
    trajectory done flag, accumulated error [BITS], previous PWM output (the delay), the
    force held over the period [N], the mass and damping of that period, the step counter.
    Input: the target [BITS].  Output: the potentiometer reading [BITS].  Returns
    ``(sys, x0, timepts, n_sub)``.
    """
    from .._lazy import control

    prof = profile or load_profile()
    sc = scenario or bench_scenario()
    ctx = context_for(prof)
    lk = ctx.linkage
    p = AxisParams.from_profile(prof, lk)
    g = lk.geometry
    T = prof.controller.period_s
    n_sub = int(round(T / 0.001))
    h = T / n_sub
    fx, tr, cs = sc.effects, sc.trajectory, sc.controller
    kp, kit = cs.kp, cs.ki * T
    f_bit = p.newtons_per_bit * fx.correction
    up, down = p.deadzone_up_bits * f_bit, p.deadzone_down_bits * f_bit
    coulomb, visc = p.coulomb_n, p.viscous_n_s_per_m
    kin_up, kin_down = max(up, coulomb), max(-down, coulomb)
    i_lim = p.current_max_a / p.amps_per_bit
    c1, c2, l1, lr = g.c1, g.c2, g.crank_m, g.actuator_chassis_m
    r2 = c1 * c1 + c2 * c2
    ma, mm, ra = p.antenna_mass_kg, p.moving_mass_kg, p.antenna_radius_m
    ba = 2.0 * p.feedhorn_zeta * p.feedhorn_wn_rad_s * ma
    lever = mm * l1 - ma * ra

    def crank_coupler(x):
        c = (r2 + l1**2 - (lr + x) ** 2) / (2.0 * l1)
        th1 = math.atan2(c2, c1) + math.acos(max(-1.0, min(1.0, c / math.sqrt(r2))))
        tha = math.atan2(c2 - l1 * math.sin(th1), c1 - l1 * math.cos(th1))
        return th1, tha

    th_ref = crank_coupler(p.lumped_mass_stroke_m)[0]
    vmax, acc_t, dec_t = tr.vmax_bits_s, tr.accel_bits_s2, tr.decel

    def body(x, v, mass, damp, force, dt):
        """Exact solution of m v' + b v = F - friction over dt, stopping where v reaches 0
        and staying stuck inside the breakaway band."""
        b = damp + visc
        rate = b / mass
        left = dt
        for _ in range(4):
            if v == 0.0:
                if down <= force <= up or force == 0.0:
                    return x, 0.0
                s = 1.0 if force > 0 else -1.0
                if (force - s * (kin_up if s > 0 else kin_down)) * s <= 0.0:
                    return x, 0.0
            else:
                s = 1.0 if v > 0 else -1.0
            v_inf = (force - s * (kin_up if s > 0 else kin_down)) / b
            decay = math.exp(-rate * left)
            v_end = v_inf + (v - v_inf) * decay
            if v_end * s >= 0.0:
                return x + v_inf * left + (v - v_inf) * (1.0 - decay) / rate, v_end
            t0 = -math.log(v_inf / (v_inf - v)) / rate
            x += v_inf * t0 + (v - v_inf) * (1.0 - math.exp(-rate * t0)) / rate
            v = 0.0
            left -= t0
            if left <= 1e-12:
                break
        return x, v

    def reading(x):
        return min(max(float(round(x * p.bits_per_m)), 0.0), p.adc_max_bits)

    def updfcn(t, xs, u, params):
        x, v, tp, tv, done, acc, u_prev, force, mass, damp, k = xs.tolist()
        if int(k) % n_sub == 0:  # controller period: read, trajectory, PI, output
            target = float(u[0])
            meas = reading(x)
            if not done:
                rem = target - tp
                d = 1.0 if rem > 0 else -1.0
                dist, speed = abs(rem), tv * d
                if dist <= speed * speed / (2.0 * dec_t) + 0.5 * speed * T:
                    speed = max(speed - dec_t * T, dec_t * T)
                else:
                    speed = min(speed + acc_t * T, vmax)
                if speed * T >= dist:
                    tp, tv, done = target, 0.0, 1.0
                else:
                    tp, tv = tp + d * speed * T, d * speed
            e = tp - meas
            u_out = kp * e + kit * (e + acc)
            acc += e
            u_out = max(-p.u_max_bits, min(p.u_max_bits, float(round(u_out))))
            u_apply, u_prev = u_prev, u_out
            u_apply = max(-i_lim, min(i_lim, u_apply))
            th1, tha = crank_coupler(x)
            tb = th1 - th_ref
            den = l1 * l1 * math.cos(tha + tb)
            mass = p.mass_kg + ma * ra * ra / den
            damp = p.damping_n_s_per_m + ba / den
            gravity = -lever * G_M_S2 * math.sin(tb) / (l1 * math.cos(tha + tb))
            force = f_bit * u_apply + gravity
        x, v = body(x, v, mass, damp, force, h)
        if x < p.stroke_min_m:
            x, v = p.stroke_min_m, max(v, 0.0)
        elif x > p.stroke_max_m:
            x, v = p.stroke_max_m, min(v, 0.0)
        return np.array([x, v, tp, tv, done, acc, u_prev, force, mass, damp, k + 1.0])

    def outfcn(t, xs, u, params):
        return np.array([reading(float(xs[0]))])

    sys = control.nlsys(
        updfcn,
        outfcn,
        inputs=["target_bits"],
        outputs=["position_bits"],
        states=["x", "v", "p_des", "v_des", "done", "acc", "u_prev", "force", "m", "b", "k"],
        dt=h,
        name="vsat_elevation_loop",
    )
    x0 = np.array(
        [sc.start_bits / p.bits_per_m, 0, sc.start_bits, 0, 0, 0, 0, 0, p.mass_kg, 0, 0.0]
    )
    n = int(round(sc.duration_s / T)) * n_sub + 1
    timepts = np.arange(n) * h
    return sys, x0, timepts, n_sub


def run_python_control(profile: Profile | None = None, scenario: Scenario | None = None):
    """Simulate the baseline; returns (position_bits at each controller period, seconds)."""
    from .._lazy import control

    sc = scenario or bench_scenario()
    sys, x0, timepts, n_sub = python_control_loop(profile, sc)
    t0 = time.perf_counter()
    resp = control.input_output_response(
        sys, timepts, np.full(timepts.size, float(sc.target_bits)), x0
    )
    elapsed = time.perf_counter() - t0
    return np.asarray(resp.outputs).reshape(-1)[::n_sub], elapsed


# --- measurements ----------------------------------------------------------------------------
def _median_time(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def chunk_memory(n: int, **kw) -> tuple[float, float]:
    """(tracemalloc peak [MB] of a sweep of ``n``, that peak less the per-scenario values the
    sweep keeps for its quantiles [MB]: the chunks' working memory)."""
    tracemalloc.start()
    try:
        run_montecarlo(n, **kw)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    kept = n * (len(KEPT) * 8 + 4)
    return peak / 1e6, (peak - kept) / 1e6


def run_benchmark(
    *,
    sizes: tuple[int, ...] = (1, 100, 10_000),
    repeats: int = 20,
    python_control: bool = True,
    memory: bool = True,
    workers: int | None = None,
    seed: int = 0,
    log: Callable[[str], None] | None = None,
) -> dict:
    """Run benchmarks (a)-(c); returns the JSON object of ``vsatctl bench --json``."""
    say = log or (lambda s: None)
    t0 = time.perf_counter()
    jit_s = warm_up()
    say(f"kernel ready in {jit_s:.2f} s (numba {'on' if K.HAVE_NUMBA else 'missing'})")
    sc = bench_scenario()
    simulate_batch([sc], series=True)
    r = simulate_batch([sc], series=True)
    single = _median_time(lambda: simulate_batch([sc]), max(5, repeats))
    say(f"(a) one 15-s move: {single * 1e3:.3f} ms")
    out: dict = {
        "single_move_s": single,
        "python_control_s": None,
        "speedup_vs_python_control": None,
        "max_abs_diff_bits": None,
    }
    if python_control:
        y_pc, pc_s = run_python_control(scenario=sc)
        y = r.series["position_bits"][0][: y_pc.size]
        out["python_control_s"] = pc_s
        out["speedup_vs_python_control"] = pc_s / single
        out["max_abs_diff_bits"] = float(np.max(np.abs(y - y_pc)))
        out["python_control_final_bits"] = float(y_pc[-1])
        say(
            f"(a) python-control nlsys + input_output_response: {pc_s:.3f} s "
            f"({pc_s / single:.0f}x), max |diff| {out['max_abs_diff_bits']:g} BITS"
        )
    out["vsatctl_final_bits"] = float(r.metrics["final_bits"][0])
    out["move_overshoot_pct"] = float(r.metrics["overshoot_pct"][0])
    w = default_workers() if workers is None else workers
    batch: dict[str, float] = {}
    for n in sizes:
        reps = 1 if n >= 5000 else (3 if n >= 100 else max(5, repeats))
        t_n = _median_time(lambda n=n: run_montecarlo(n, seed=seed, workers=w), reps)
        batch[str(n)] = t_n
        say(f"(b) {n} Monte-Carlo scenarios: {t_n:.3f} s ({n / t_n:.0f} scenarios/s)")
    big = max(sizes)
    res = run_montecarlo(min(big, 2048), seed=seed, workers=w)
    out["batch_s"] = batch
    out["batch_10000_s"] = batch.get("10000")
    out["scenarios_per_s"] = big / batch[str(big)]
    out["scenarios_per_s_at_n"] = big
    out["mean_simulated_s_per_scenario"] = float(np.mean(_sim_seconds(res)))
    if memory:
        n_small, n_big = 2048, max(10_000, big)
        peak_small, work_small = chunk_memory(n_small, seed=seed, workers=w)
        peak_big, work_big = chunk_memory(n_big, seed=seed, workers=w)
        out["peak_mem_mb"] = peak_big
        out["peak_mem_n"] = n_big
        out["peak_mem_per_scenario_kb"] = peak_big * 1e3 / n_big
        out["kept_bytes_per_scenario"] = len(KEPT) * 8 + 4
        out["chunk_working_mem_mb"] = {str(n_small): work_small, str(n_big): work_big}
        out["memory_bounded"] = bool(work_big <= 1.5 * work_small + 1.0)
        say(
            f"(c) peak memory {peak_big:.1f} MB for {n_big} scenarios; chunk working memory "
            f"{work_small:.1f} MB (N={n_small}) vs {work_big:.1f} MB (N={n_big})"
        )
    else:
        out["peak_mem_mb"] = None
    try:
        import resource

        out["max_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    except ImportError:  # pragma: no cover - not on POSIX
        out["max_rss_mb"] = None
    out["jit_warmup_s"] = jit_s
    out["technique"] = "numba @njit(nogil, cache) time loop per scenario, chunks on threads"
    out["workers"] = w
    out["cpu_count"] = os.cpu_count()
    out["python"] = platform.python_version()
    out["numba"] = _version("numba")
    out["numpy"] = np.__version__
    out["control"] = _version("control")
    checks = {
        "speedup_vs_python_control": out["speedup_vs_python_control"],
        "max_abs_diff_bits": out["max_abs_diff_bits"],
        "single_move_s": out["single_move_s"],
        "batch_10000_s": out["batch_10000_s"],
    }
    targets = {}
    for key, limit in TARGETS.items():
        v = checks[key]
        if v is None:
            targets[key] = None
        elif key == "speedup_vs_python_control":
            targets[key] = bool(v >= limit)
        else:
            targets[key] = bool(v <= limit)
    if memory:
        targets["memory_bounded"] = out["memory_bounded"]
    out["targets"] = targets
    out["targets_met"] = all(v for v in targets.values() if v is not None)
    out["total_s"] = time.perf_counter() - t0
    return out


def _sim_seconds(res) -> np.ndarray:
    """Simulated seconds of each run of a sweep (planned move time + settling window)."""
    from .montecarlo import _job_profile, move_time_s

    job = res.job
    return move_time_s(job, res.values["move_bits"], _job_profile(job)) + job.settle_window_s


def _version(name: str) -> str | None:
    try:
        from importlib.metadata import version

        return version(name)
    except Exception:  # pragma: no cover
        return None


__all__ = ["bench_scenario", "python_control_loop", "run_benchmark", "run_python_control"]
