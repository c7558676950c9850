"""`vsatctl bench`: the simulator benchmark of issue 8 (speed against python-control, batch
throughput, memory)."""

from __future__ import annotations

from typing import Annotated

import typer

from .common import JsonOpt, emit_json, fmt, kv_table, parse_floats, stderr, stdout

Opt = typer.Option


def bench(
    sizes: Annotated[
        str, Opt("--sizes", help="Batch sizes for the throughput test, comma-separated.")
    ] = "1,100,10000",
    repeats: Annotated[int, Opt("--repeats", help="Repeats of the single-move timing.")] = 20,
    python_control: Annotated[
        bool,
        Opt("--python-control/--no-python-control", help="Run the python-control baseline."),
    ] = True,
    memory: Annotated[bool, Opt("--memory/--no-memory", help="Measure peak memory.")] = True,
    workers: Annotated[
        int | None, Opt("--workers", help="Threads (default: the available cores).")
    ] = None,
    montecarlo: Annotated[
        bool,
        Opt("--montecarlo/--no-montecarlo", help="Time 100 000 Monte-Carlo scenarios."),
    ] = True,
    json: JsonOpt = False,
) -> None:
    """Benchmark the simulator: one move against python-control, batch throughput, memory."""
    from ..errors import ConfigError
    from ..sim.benchmark import run_benchmark

    vals = parse_floats("--sizes", sizes, tuple(range(1, 11)))
    if not all(v >= 1 and v == int(v) and v <= 1_000_000 for v in vals):
        raise ConfigError(f"--sizes must be integers within 1..1000000, got {sizes!r}")
    if repeats < 1:
        raise ConfigError(f"--repeats must be >= 1, got {repeats}")
    if workers is not None and workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {workers}")
    log = (lambda s: stderr.print(s)) if not json else None
    r = run_benchmark(
        sizes=tuple(int(v) for v in vals),
        repeats=repeats,
        python_control=python_control,
        memory=memory,
        workers=workers,
        montecarlo_n=100_000 if montecarlo else None,
        log=log,
    )
    if json:
        emit_json(r)
        return
    rows = [
        ("one 15-s move (a), vsatctl", r["single_move_s"] * 1e3, "ms"),
        ("python-control nlsys at T (fastest form)", r["python_control_fastest_s"], "s"),
        ("python-control nlsys at the 1-ms step", r["python_control_s"], "s"),
        ("python-control driving the compiled step", r.get("python_control_compiled_step_s"),
         "s"),
        ("same step as plain Python", r["plain_python_s"], "s"),
        ("speed-up vs python-control (fastest form)", r["speedup_vs_python_control"], "x"),
        ("max |difference| of the trajectories", r["max_abs_diff_bits"], "BITS"),
    ]  # fmt: skip
    rows += [(f"batch of {n} scenarios (b)", t, "s") for n, t in r["batch_s"].items()]
    rows += [
        ("throughput", r["scenarios_per_s"], "scenarios/s"),
        ("simulated time per scenario (mean)", r["mean_simulated_s_per_scenario"], "s"),
        ("100 000 Monte-Carlo scenarios, wall (default loop)", r["montecarlo_1e5_s"], "s"),
        ("the same, the thesis's loop (nonlinear plant)", r.get("montecarlo_1e5_thesis_loop_s"),
         "s"),
        ("peak memory (c), tracemalloc", r["peak_mem_mb"], "MB"),
        ("process peak RSS", r["peak_rss_mb"], "MB"),
        ("JIT warm-up in this process", r["jit_warmup_s"], "s"),
        ("numba compile (empty cache)", r.get("jit_compile_s"), "s"),
        ("numba cache load", r.get("jit_cache_load_s"), "s"),
    ]
    stdout.print(kv_table(f"vsatctl bench ({r['workers']} workers)", rows, digits=4))
    met = ", ".join(
        f"{k} {'met' if v else 'NOT met'}" for k, v in r["targets"].items() if v is not None
    )
    stdout.print(f"targets: {met}")
    stdout.print(f"total {fmt(r['total_s'], 3)} s")
