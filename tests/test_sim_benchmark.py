"""The benchmark's whole-process sweep measurement (sim.benchmark.sweep_cost): a real
`vsatctl montecarlo` process, its wall, CPU-s and peak RSS (bench_simulation.py prints them
for both 100 000-scenario sweeps)."""

from vsatctl.sim.benchmark import SWEEPS, sweep_cost


def test_sweep_cost_measures_a_real_montecarlo_process():
    assert set(SWEEPS) == {"default", "beyond_pi"}
    c = sweep_cost(SWEEPS["beyond_pi"], n=256, seed=1)
    assert c is not None and c["n"] == 256
    # a Python process with numpy and numba loaded: tens of MB at least, and it did work
    assert 50 < c["peak_rss_mb"] < 4000
    assert 0 < c["cpu_s"] and 0 < c["wall_s"] < 600
    assert c["load_1min_before"] >= 0 and c["load_1min_after"] >= 0


def test_sweep_cost_reports_a_failed_run_as_none():
    assert sweep_cost(("--plant", "no-such-plant"), n=256) is None
