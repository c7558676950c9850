"""The benchmark's whole-process sweep measurement (sim.benchmark.sweep_cost): a real
`vsatctl montecarlo` process, its wall, CPU-s and peak RSS (bench_simulation.py prints them
for both 100 000-scenario sweeps)."""

import numpy as np

from vsatctl.sim.benchmark import SWEEPS, THESIS_SWEEP, sweep_cost


def test_sweep_cost_measures_a_real_montecarlo_process():
    assert set(SWEEPS) == {"default", "thesis"}
    ballast = np.ones(60_000_000)  # 480 MB here: the child's own peak must not include it
    c = sweep_cost(SWEEPS["thesis"], n=256, seed=1)
    del ballast
    assert c is not None and c["n"] == 256
    # a Python process with numpy and numba loaded: tens of MB at least, and it did work
    assert 50 < c["peak_rss_mb"] < 400
    assert 0 < c["cpu_s"] and 0 < c["wall_s"] < 600
    assert c["load_1min_before"] >= 0 and c["load_1min_after"] >= 0


def test_sweep_cost_reports_a_failed_run_as_none():
    assert sweep_cost(("--plant", "no-such-plant"), n=256) is None


def test_the_python_control_baselines_run_on_the_kernel_state():
    # the 1-ms form appends its own states to the kernel's (schema.STATE): names must not clash
    from vsatctl.sim.benchmark import bench_scenario, run_python_control
    from vsatctl.sim.kernel.schema import STATE

    names = [c.name for c in STATE]
    assert len(set(names)) == len(names) and not {"force", "decay", "plant_step"} & set(names)
    sc = bench_scenario().replace(duration_s=0.3)
    y_fast, _ = run_python_control("fastest", scenario=sc)
    y_ms, _ = run_python_control("one_ms", scenario=sc)
    assert y_fast.size == y_ms.size == 31 and (y_fast == y_ms).all()


def test_the_thesis_sweep_is_the_same_loop_from_the_command_line_and_the_api(capsys):
    import json

    from vsatctl.cli.main import main
    from vsatctl.jsonable import to_jsonable
    from vsatctl.sim.montecarlo.sweep import run_montecarlo

    assert main(["montecarlo", "--n", "128", "--seed", "2", "--json", *SWEEPS["thesis"]]) == 0
    cli = json.loads(capsys.readouterr().out)
    api = to_jsonable(run_montecarlo(128, seed=2, **THESIS_SWEEP).to_dict())
    assert cli["controller"] == api["controller"] and cli["trajectory"] == api["trajectory"]
    assert cli["summary"] == api["summary"] and cli["failures"] == api["failures"]
    assert api["failures"]["rate"] > 0.9  # the thesis loop overshoots 0.2 deg nearly always


def test_a_small_sweep_is_named_by_its_size_beside_the_thesis_loop():
    from vsatctl.sim.benchmark import run_benchmark

    d = run_benchmark(sizes=(8,), repeats=1, python_control=False, memory=False,
                      montecarlo_n=256, subprocesses=False)  # fmt: skip
    assert d["montecarlo_1e5_s"] is None and d["montecarlo_1e5_thesis_loop_s"] is None
    assert d["montecarlo_256_s"] > 0 and d["montecarlo_256_thesis_loop_s"] > 0
    assert d["targets"]["montecarlo_1e5_s"] is None  # a target only at its own size
