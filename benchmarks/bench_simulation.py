"""Issues 8 and 12 benchmark: vsatctl against python-control on one move, Monte-Carlo
throughput, memory, compile time.

(a) one 15-s 1000 -> 4000 BITS move, PI 2.4/5 + trapezoid 350/350, nonlinear plant with all
    hardware effects, by vsatctl and by python-control on the same step (sim/kernel.py):
    a discrete ``nlsys`` stepped at the controller period T with the plant steps inside its
    update (its fastest form, ``python_control_fastest_s``, model as plain Python), the same
    at the 1-ms plant step (``python_control_s``), python-control driving the compiled step
    (its own overhead), and the step as plain Python; medians of several runs; the largest
    difference of the trajectories;
(b) Monte-Carlo throughput for N = 1, 100, 10 000 and 100 000 scenarios (wall, 2 cores), and
    both 100 000-scenario sweeps (the default loop and the issue-14 loop) as whole
    ``vsatctl montecarlo`` processes: wall, CPU-s and peak RSS, with the machine's load;
(c) tracemalloc peak and chunk working memory beside the process's peak RSS; numba compile
    and cache-load times.

Targets (issues 8, 12): >= 100x python-control's fastest form with 0 BITS difference, one
move <= 1 ms, 10 000 scenarios <= 10 s, 100 000 <= 10 s on 2 cores, bounded memory.
Prints figures; asserts nothing (shared, noisy machines).
Run: python benchmarks/bench_simulation.py [--json]   (the same as `vsatctl bench --json`)
"""

from __future__ import annotations

import json
import sys

from vsatctl.sim.benchmark import run_benchmark


def main(argv: list[str]) -> None:
    as_json = "--json" in argv
    result = run_benchmark(log=None if as_json else print)
    if as_json:
        print(json.dumps(result, indent=1))
        return
    print()
    for key in (
        "single_move_s",
        "python_control_fastest_s",
        "python_control_s",
        "python_control_compiled_step_s",
        "plain_python_s",
        "speedup_vs_python_control",
        "max_abs_diff_bits",
        "batch_10000_s",
        "scenarios_per_s",
        "montecarlo_1e5_s",
        "peak_mem_mb",
        "peak_rss_mb",
        "jit_compile_s",
        "jit_cache_load_s",
    ):
        v = result.get(key)
        print(f"{key:32s} {'-' if v is None else f'{v:.6g}'}")
    for name, c in (result.get("montecarlo_sweeps") or {}).items():
        if c is None:
            print(f"montecarlo {name:21s} failed")
            continue
        rss = "-" if c["peak_rss_mb"] is None else f"{c['peak_rss_mb']:.0f}"
        print(
            f"montecarlo {name:21s} {c['wall_s']:.2f} s wall, {c['cpu_s']:.1f} CPU-s, "
            f"peak RSS {rss} MB (load {c['load_1min_before']:.1f} -> "
            f"{c['load_1min_after']:.1f})"
        )
    print(
        "targets:",
        ", ".join(
            f"{k} {'met' if v else 'NOT met'}"
            for k, v in result["targets"].items()
            if v is not None
        ),
    )


if __name__ == "__main__":
    main(sys.argv[1:])
