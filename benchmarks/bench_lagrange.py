"""Cost of the Lagrange dynamics primitives as the simulator's kernel calls them (issue 13).

Prints nanoseconds per call of ``axis_terms`` (one pose + M, M', gravity + load + wind, B)
and of ``lagrange_terms`` inside a compiled loop, for both moment-arm modes, and the one-off
compile/cache-load time.  Asserts nothing (shared, noisy machines).
Run: python benchmarks/bench_lagrange.py
"""

from __future__ import annotations

import statistics
import time

from numba import njit

from vsatctl.plant import lagrange as L
from vsatctl.plant.lagrange import NonlinearDynamics


@njit(cache=True)
def _axis_loop(n, prm, load_kg, wind_m_s):
    acc = 0.0
    for i in range(n):
        m, dm, f, b = L.axis_terms(
            0.01 + 1.8e-7 * (i % 1000000), prm, True, load_kg, 0.14, wind_m_s
        )
        acc += f + m + dm + b
    return acc


@njit(cache=True)
def _terms_loop(n, prm):
    acc = 0.0
    for i in range(n):
        m, dm, q, arm, b = L.lagrange_terms(0.01 + 1.8e-7 * (i % 1000000), prm)
        acc += q + m + dm + arm + b
    return acc


def _ns_per_call(fn, n, *args, repeats=7):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn(n, *args)
        times.append(time.perf_counter() - t0)
    return statistics.median(times) / n * 1e9


def main(n: int = 1_000_000) -> None:
    t0 = time.perf_counter()
    dyn = NonlinearDynamics()
    _axis_loop(10, dyn.params, 0.0, 0.0)
    _terms_loop(10, dyn.params)
    print(f"compile / cache load: {time.perf_counter() - t0:.2f} s")
    for arm in ("lagrange", "thesis-eq-3.18"):
        prm = NonlinearDynamics(moment_arm=arm).params
        a = _ns_per_call(_axis_loop, n, prm, 0.0, 0.0)
        w = _ns_per_call(_axis_loop, n, prm, 14.0, 15.0)
        t = _ns_per_call(_terms_loop, n, prm)
        print(
            f"{arm:15s} axis_terms {a:6.1f} ns/call (gravity), {w:6.1f} ns/call "
            f"(+ load + wind); lagrange_terms {t:6.1f} ns/call"
        )


if __name__ == "__main__":
    main()
