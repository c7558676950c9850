"""The simulator benchmark of issues 8 and 12 (``vsatctl bench``, ``benchmarks/``).

(a) One 15-s 1000 -> 4000 BITS move, PI 2.4/5 + the 350/350 trapezoid, full nonlinear plant
    with every hardware effect (integer BITS and PWM, saturation, current limit, dead-zone
    stiction, coulomb + viscous friction, the one-period delay, gravity through the linkage,
    correction gain 1.5), simulated by vsatctl and, on the same step
    (:func:`vsatctl.sim.kernel.step.step_period` - no third copy of the model), by python-control
    as a discrete-time ``control.nlsys`` run by ``control.input_output_response`` in two
    forms: stepped at the controller period T with the plant steps inside its update (its
    fastest form for this loop: ``python_control_fastest_s``, the headline), and stepped at
    the 1-ms plant step with the controller every 10th step (``python_control_s``).  Beside
    them, the same step as plain Python (numba disabled, in a subprocess:
    ``plain_python_s``).  Every time is the median of several runs.
(b) Batch throughput: N = 1, 100, 10 000 Monte-Carlo scenarios of the default sweep (the
    profile's ``[loop]``, what ``vsatctl montecarlo`` runs), and ``montecarlo_1e5_s``: 100 000
    of them, wall time on the available cores; beside it the same 100 000 with the thesis's
    loop on the nonlinear plant (``montecarlo_1e5_thesis_loop_s``) and both as whole
    ``vsatctl montecarlo`` processes.
(c) Peak memory (tracemalloc) of the 10 000 sweep and the working memory of one chunk for two
    sweep sizes (it must not grow with N), beside the process's peak RSS.

Compile time (an empty numba cache, in a subprocess) and cache-load time are reported apart.
"""

from __future__ import annotations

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
from ..profile import Profile
from .kernel import step as K
from .kernel.schema import NM, NS, NSIG, STATE, M, P, S
from .kernel.table import pack_scenarios
from .montecarlo.sweep import KEPT, MC_CONTROLLER, MC_EFFECTS, MC_TRAJECTORY, run_montecarlo
from .run.batch import default_workers, set_metric_options, simulate_batch, warm_up
from .run.scenario import Scenario

TARGETS = {
    "speedup_vs_python_control": 100.0,  # at least, against python-control's fastest form
    "max_abs_diff_bits": 0.0,  # at most: the same trajectory exactly
    "single_move_s": 1e-3,  # at most
    "batch_10000_s": 10.0,  # at most
    "montecarlo_1e5_s": 10.0,  # at most, on 2 cores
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


# --- python-control baseline (on the kernel's step) -------------------------------------------
def _bench_row(profile: Profile | None, scenario: Scenario | None):
    sc = scenario or bench_scenario()
    table = pack_scenarios([sc], profile)
    set_metric_options(table)
    return sc, table


def python_control_systems(profile: Profile | None = None, scenario: Scenario | None = None):
    """The benchmark's closed loop as two discrete-time ``control.nlsys`` on the kernel's step.

    ``fastest``: dt = T, the state is the kernel's row state (schema.STATE) and the update is
    one :func:`~vsatctl.sim.kernel.step.step_period` (the plant steps inside it).  ``one_ms``:
    dt = h, the state adds the period's force, its decay and the plant-step counter; the
    controller's half of the period runs every ``n_sub``-th update.  Input: the target
    (held); output: the potentiometer reading.  Returns ``{form: (sys, x0, timepts, stride)}``.
    """
    from .._lazy import control

    sc, table = _bench_row(profile, scenario)
    f, s0, fext = table.F[0], table.S[0].copy(), table.fext
    n_steps, n_sub = int(f[P.N_STEPS]), int(f[P.N_SUB])
    T, h = float(f[P.PERIOD_S]), float(f[P.PLANT_DT_S])
    sig = np.zeros(NSIG)
    bpm, int_bits, adc = f[P.BITS_PER_M], f[P.INTEGER_BITS] != 0, f[P.ADC_MAX_BITS]

    def out(t, xs, u, params):
        return np.array([K.read_sensor(xs[S.X], bpm, int_bits, adc)])

    def update_period(t, xs, u, params):
        st = np.array(xs, dtype=float)
        K.step_period(f, st, fext, sig)
        return st

    def update_plant_step(t, xs, u, params):
        st = np.array(xs[:NS], dtype=float)
        force, decay, j = float(xs[NS]), float(xs[NS + 1]), int(xs[NS + 2])
        if j == 0:
            force = K.begin_period(f, st, fext, sig)
            decay = K.plant_decay(f, st)
        K.plant_substeps(f, st, force, decay, 1)
        j += 1
        if j == n_sub:
            K.end_period(f, st, sig)
            j = 0
        return np.concatenate([st, [force, decay, float(j)]])

    names = [c.name for c in STATE]
    fastest = control.nlsys(
        update_period, out, inputs=["target_bits"], outputs=["position_bits"], states=names,
        dt=T, name="vsat_elevation_loop_T",
    )  # fmt: skip
    one_ms = control.nlsys(
        update_plant_step, out, inputs=["target_bits"], outputs=["position_bits"],
        states=[*names, "force", "decay", "plant_step"], dt=h, name="vsat_elevation_loop_h",
    )  # fmt: skip
    return {
        "fastest": (fastest, s0, np.arange(n_steps) * T, 1),
        "one_ms": (one_ms, np.concatenate([s0, [0.0, 0.0, 0.0]]),
                   np.arange((n_steps - 1) * n_sub + 1) * h, n_sub),
    }  # fmt: skip


def run_python_control(
    form: str = "fastest", profile: Profile | None = None, scenario: Scenario | None = None,
    repeats: int = 1,
):  # fmt: skip
    """Simulate a baseline form; returns (position_bits at each period, median seconds)."""
    from .._lazy import control

    sc = scenario or bench_scenario()
    sys, x0, timepts, stride = python_control_systems(profile, sc)[form]
    u = np.full(timepts.size, float(sc.target_bits))
    times, resp = [], None
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        resp = control.input_output_response(sys, timepts, u, x0)
        times.append(time.perf_counter() - t0)
    return np.asarray(resp.outputs).reshape(-1)[::stride], statistics.median(times)


def python_control_measure(repeats: int = 3) -> dict:
    """Both python-control forms of the benchmark move: median seconds and the readings.
    Run it with numba disabled (``NUMBA_DISABLE_JIT=1``) for python-control with the model in
    plain Python, as a python-control user writes it."""
    sc = bench_scenario()
    y_f, fast_s = run_python_control("fastest", scenario=sc, repeats=repeats)
    y_1, ms_s = run_python_control("one_ms", scenario=sc, repeats=min(repeats, 3))
    return {"fastest_s": fast_s, "one_ms_s": ms_s, "fastest": y_f.tolist(), "one_ms": y_1.tolist()}


def plain_python_run(repeats: int = 3) -> dict:
    """The benchmark move on the kernel run as plain Python (call with numba disabled):
    median seconds and the final reading."""
    sc, table = _bench_row(None, None)
    times, out = [], np.zeros((1, NM))
    for _ in range(repeats):
        t = pack_scenarios([sc])
        set_metric_options(t)
        t0 = time.perf_counter()
        K.run_rows(t.F, t.S, t.fext, out, np.zeros((1, NSIG, 1)), int(t.n_steps[0]), False, True)
        times.append(time.perf_counter() - t0)
    return {"seconds": statistics.median(times), "final_bits": float(out[0, M.FINAL_BITS])}


def _subprocess_json(code: str, env: dict) -> dict | None:
    """Run ``code`` (which prints one JSON object) in a fresh interpreter."""
    import json
    import subprocess
    import sys

    try:
        p = subprocess.run(
            [sys.executable, "-c", code], env={**os.environ, **env}, capture_output=True,
            text=True, timeout=900, check=True,
        )  # fmt: skip
        return json.loads(p.stdout.strip().splitlines()[-1])
    except (subprocess.SubprocessError, ValueError, IndexError, OSError):
        return None


#: The Monte-Carlo sweeps whose whole-process cost the benchmark reports: the default loop
#: (the profile's [loop]) and the issue-14 loop the project is about to make the default
#: (PI 16/10 with feed-forward and conditional anti-windup, the S-curve 500/460 BITS/s,
#: 2000 BITS/s^2, jerk 8000, the MZV shaper at zeta 0.05, the nonlinear plant).
SWEEPS: dict[str, tuple[str, ...]] = {
    "default": (),  # the profile's [loop] (built in: the beyond-PI loop)
    "thesis": (
        "--plant", "nonlinear", "--kp", "2.4", "--ki", "5", "--feedforward", "0",
        "--anti-windup", "none", "--trajectory", "trapezoid", "--vmax", "350", "--accel", "350",
        "--shaper", "none",
    ),
}  # fmt: skip
#: run_montecarlo's arguments for the thesis's loop (the same as SWEEPS["thesis"])
THESIS_SWEEP = dict(controller=MC_CONTROLLER, trajectory=MC_TRAJECTORY, plant="nonlinear",
                    effects=MC_EFFECTS, shaper=None)  # fmt: skip


def sweep_cost(loop_args: tuple[str, ...] = (), n: int = 100_000, seed: int = 1) -> dict | None:
    """The whole-process cost of ``vsatctl montecarlo --n N --seed S --json <loop_args>`` in a
    fresh interpreter, as ``/usr/bin/time -v`` reports it: wall [s], CPU [s] (user + system),
    peak RSS [MB], with the machine's 1-minute load average before and after (the machine is
    shared: the wall time means little without it).  None if the run failed."""
    import subprocess
    import sys

    cmd = [sys.executable, "-m", "vsatctl", "montecarlo", "--n", str(n), "--seed", str(seed),
           "--json", *loop_args]  # fmt: skip
    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    hwm_kb = 0
    try:
        p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        while True:
            pid, status, ru = os.wait4(p.pid, os.WNOHANG)
            if pid:
                break
            # the child's own high-water mark (its ru_maxrss would include this process's
            # RSS: Linux carries the forking parent's peak across exec)
            hwm_kb = max(hwm_kb, _vm_hwm_kb(p.pid))
            time.sleep(0.02)
    except OSError:  # pragma: no cover - no fork
        return None
    wall = time.perf_counter() - t0
    p.returncode = os.waitstatus_to_exitcode(status)
    if p.returncode != 0:
        return None
    return {
        "n": n,
        "wall_s": wall,
        "cpu_s": ru.ru_utime + ru.ru_stime,
        "peak_rss_mb": hwm_kb / 1024 if hwm_kb else None,
        "load_1min_before": load0,
        "load_1min_after": os.getloadavg()[0],
    }


def _vm_hwm_kb(pid: int) -> int:
    """Peak resident set (VmHWM) of process ``pid`` [kB]; 0 if unknown (gone, not Linux)."""
    try:
        with open(f"/proc/{pid}/status") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1])
    except (OSError, ValueError, IndexError):
        pass
    return 0


def measure_jit() -> dict:
    """Compile time of the kernel with an empty numba cache, then its cache-load time (each
    in a fresh interpreter, import excluded)."""
    import tempfile

    code = (
        "import json, time; import vsatctl.sim.run.batch as b; t = time.perf_counter(); "
        "b.warm_up(); print(json.dumps({'s': time.perf_counter() - t}))"
    )
    with tempfile.TemporaryDirectory() as cache:
        env = {"NUMBA_CACHE_DIR": cache}
        cold = _subprocess_json(code, env)
        warm = _subprocess_json(code, env)
    return {
        "jit_compile_s": None if cold is None else cold["s"],
        "jit_cache_load_s": None if warm is None else warm["s"],
    }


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


def _bench_python_control(out: dict, sc: Scenario, y, single: float, repeats: int,
                          subprocesses: bool, say) -> None:
    """(a) python-control on the same move: its fastest form, the 1-ms plant step and driving
    the compiled step; the speedups and the largest difference of the positions."""
    reps = max(3, repeats // 4)
    # python-control with the model as plain Python (the same step, numba disabled)
    pc = None
    if subprocesses:
        code = (
            "import json; from vsatctl.sim.benchmark import python_control_measure; "
            f"print(json.dumps(python_control_measure({reps})))"
        )
        pc = _subprocess_json(code, {"NUMBA_DISABLE_JIT": "1"})
    y_c, comp_s = run_python_control("fastest", scenario=sc, repeats=reps)
    out["python_control_compiled_step_s"] = comp_s
    if pc is None:  # no subprocess: python-control driving the compiled step
        y_1, ms_s = run_python_control("one_ms", scenario=sc, repeats=3)
        pc = {"fastest_s": comp_s, "one_ms_s": ms_s, "fastest": y_c, "one_ms": y_1}
    y_f, y_1 = np.asarray(pc["fastest"]), np.asarray(pc["one_ms"])
    diff = max(float(np.max(np.abs(y - a))) for a in (y_f, y_1, y_c))
    fast_s, ms_s = pc["fastest_s"], pc["one_ms_s"]
    out |= {
        "python_control_fastest_s": fast_s,
        "python_control_s": ms_s,
        "speedup_vs_python_control": fast_s / single,
        "speedup_vs_python_control_1ms": ms_s / single,
        "max_abs_diff_bits": diff,
        "python_control_final_bits": float(y_f[-1]),
    }
    say(
        f"(a) python-control nlsys at T (its fastest form): {fast_s:.4f} s "
        f"({fast_s / single:.0f}x); at the 1-ms plant step: {ms_s:.3f} s "
        f"({ms_s / single:.0f}x); driving the compiled step: {comp_s:.4f} s; "
        f"max |diff| {diff:g} BITS"
    )


def _bench_plain_python(out: dict, single: float, say) -> None:
    """(a) the same step as plain Python, and numba's compile and cache-load times (each in a
    fresh interpreter)."""
    code = (
        "import json; from vsatctl.sim.benchmark import plain_python_run; "
        "print(json.dumps(plain_python_run()))"
    )
    plain = _subprocess_json(code, {"NUMBA_DISABLE_JIT": "1"})
    if plain is not None:
        out["plain_python_s"] = plain["seconds"]
        out["speedup_vs_plain_python"] = plain["seconds"] / single
        out["plain_python_final_bits"] = plain["final_bits"]
        say(f"(a) the same step as plain Python: {plain['seconds']:.3f} s")
    out |= measure_jit()
    say(f"numba compile {out['jit_compile_s']} s, cache load {out['jit_cache_load_s']} s")


def _bench_batch(out: dict, sizes, repeats: int, seed: int, w: int, say) -> int:
    """(b) Monte-Carlo sweeps of each size; returns the largest size."""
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
    return big


def _bench_large_sweep(out: dict, montecarlo_n: int, seed: int, w: int, subprocesses: bool,
                       say) -> None:
    """(b) the large sweep with the default and the thesis's loop, and (with subprocesses)
    each sweep as a whole ``vsatctl montecarlo`` process."""
    cpu0, t_mc = time.process_time(), time.perf_counter()
    run_montecarlo(montecarlo_n, seed=seed, workers=w)
    wall = time.perf_counter() - t_mc
    out["montecarlo_1e5_s" if montecarlo_n == 100_000 else f"montecarlo_{montecarlo_n}_s"] = (
        wall
    )
    out["montecarlo_cpu_s"] = time.process_time() - cpu0
    say(f"(b) {montecarlo_n} Monte-Carlo scenarios: {wall:.2f} s wall, "
        f"{out['montecarlo_cpu_s']:.1f} CPU-s")  # fmt: skip
    cpu0, t_mc = time.process_time(), time.perf_counter()
    run_montecarlo(montecarlo_n, seed=seed, workers=w, **THESIS_SWEEP)
    wall = time.perf_counter() - t_mc
    name = "montecarlo_1e5" if montecarlo_n == 100_000 else f"montecarlo_{montecarlo_n}"
    out[f"{name}_thesis_loop_s"] = wall
    out["montecarlo_thesis_loop_cpu_s"] = time.process_time() - cpu0
    say(f"(b) the same with the thesis's loop (nonlinear plant): {wall:.2f} s wall, "
        f"{out['montecarlo_thesis_loop_cpu_s']:.1f} CPU-s")  # fmt: skip
    if subprocesses:  # each sweep as a user runs it: a whole `vsatctl montecarlo` process
        out["montecarlo_sweeps"] = {}
        for name, args in SWEEPS.items():
            c = sweep_cost(args, montecarlo_n, seed=1)
            out["montecarlo_sweeps"][name] = c
            if c is not None:
                say(
                    f"(b) `vsatctl montecarlo --n {montecarlo_n}` {name} loop: "
                    f"{c['wall_s']:.2f} s wall, {c['cpu_s']:.1f} CPU-s, peak RSS "
                    f"{c['peak_rss_mb'] or 0:.0f} MB (load {c['load_1min_before']:.1f})"
                )


def _bench_memory(out: dict, big: int, seed: int, w: int, say) -> None:
    """(c) peak memory and the chunk's working memory at two sizes."""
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


def _bench_environment(out: dict, jit_s: float, w: int) -> None:
    """The process's peak memory, the technique and the versions."""
    try:
        import resource

        out["max_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    except ImportError:  # pragma: no cover - not on POSIX
        out["max_rss_mb"] = None
    out["peak_rss_mb"] = out["max_rss_mb"]
    out["jit_warmup_s"] = jit_s
    out["technique"] = (
        "one numba step (sim/kernel/step.py) per row, rows in chunks on threads; pose reuse and "
        "an exact fixed-point exit"
    )
    out["workers"] = w
    out["cpu_count"] = os.cpu_count()
    out["python"] = platform.python_version()
    out["numba"] = _version("numba")
    out["numpy"] = np.__version__
    out["control"] = _version("control")


def _targets(out: dict, memory: bool) -> dict:
    """Each target met (True/False) or not measured (None)."""
    targets = {}
    for key, limit in TARGETS.items():
        v = out.get(key)
        if v is None:
            targets[key] = None
        elif key == "speedup_vs_python_control":
            targets[key] = bool(v >= limit)
        else:
            targets[key] = bool(v <= limit)
    if memory:
        targets["memory_bounded"] = out["memory_bounded"]
    return targets


def run_benchmark(
    *,
    sizes: tuple[int, ...] = (1, 100, 10_000),
    repeats: int = 20,
    python_control: bool = True,
    memory: bool = True,
    workers: int | None = None,
    seed: int = 0,
    montecarlo_n: int | None = 100_000,
    subprocesses: bool = True,
    log: Callable[[str], None] | None = None,
) -> dict:
    """Run benchmarks (a)-(c); returns the JSON object of ``vsatctl bench --json``.
    ``montecarlo_n`` None skips the large sweep; ``subprocesses`` False skips the plain-Python
    run and the compile-time measurement (each a fresh interpreter)."""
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
        "python_control_fastest_s": None,
        "python_control_s": None,
        "speedup_vs_python_control": None,
        "speedup_vs_python_control_1ms": None,
        "max_abs_diff_bits": None,
        "plain_python_s": None,
        "speedup_vs_plain_python": None,
    }
    y = r.series["position_bits"][0]
    if python_control:
        _bench_python_control(out, sc, y, single, repeats, subprocesses, say)
    if subprocesses:
        _bench_plain_python(out, single, say)
    out["vsatctl_final_bits"] = float(r.metrics["final_bits"][0])
    out["move_overshoot_pct"] = float(r.metrics["overshoot_pct"][0])
    w = default_workers() if workers is None else workers
    big = _bench_batch(out, sizes, repeats, seed, w, say)
    out["montecarlo_1e5_s"] = out["montecarlo_1e5_thesis_loop_s"] = None
    if montecarlo_n:
        _bench_large_sweep(out, montecarlo_n, seed, w, subprocesses, say)
    if memory:
        _bench_memory(out, big, seed, w, say)
    else:
        out["peak_mem_mb"] = None
    _bench_environment(out, jit_s, w)
    out["targets"] = _targets(out, memory)
    out["targets_met"] = all(v for v in out["targets"].values() if v is not None)
    out["total_s"] = time.perf_counter() - t0
    return out


def _sim_seconds(res) -> np.ndarray:
    """Simulated seconds of each run of a sweep (planned move time + settling window)."""
    from .montecarlo.sweep import job_profile, move_time_s

    job = res.job
    return move_time_s(job, res.values["move_bits"], job_profile(job)) + job.settle_window_s


def _version(name: str) -> str | None:
    try:
        from importlib.metadata import version

        return version(name)
    except Exception:  # pragma: no cover
        return None


__all__ = [
    "bench_scenario",
    "measure_jit",
    "plain_python_run",
    "python_control_measure",
    "python_control_systems",
    "run_benchmark",
    "run_python_control",
    "SWEEPS",
    "sweep_cost",
]
