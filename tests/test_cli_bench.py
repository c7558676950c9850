"""CLI: `vsatctl bench` (issue 8, deliverable 4).  Times are reported, never asserted."""

import json

import pytest

from vsatctl.cli.main import main

KEYS = {
    "single_move_s",
    "python_control_fastest_s",
    "python_control_s",
    "plain_python_s",
    "montecarlo_1e5_s",
    "montecarlo_1e5_thesis_loop_s",
    "jit_compile_s",
    "jit_cache_load_s",
    "peak_rss_mb",
    "speedup_vs_python_control",
    "max_abs_diff_bits",
    "batch_10000_s",
    "scenarios_per_s",
    "peak_mem_mb",
}


def run(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_quick_bench_json_has_the_contract_keys(capsys):
    code, out, err = run(
        capsys, "bench", "--json", "--sizes", "1,20", "--repeats", "3", "--no-memory",
        "--no-montecarlo",
    )  # fmt: skip
    assert code == 0, err
    d = json.loads(out)
    assert KEYS <= set(d)
    assert d["max_abs_diff_bits"] == 0.0  # python-control on the same step: the same answer
    assert d["batch_10000_s"] is None and set(d["batch_s"]) == {"1", "20"}
    assert d["python_control_s"] > 0 and d["speedup_vs_python_control"] > 0
    assert d["python_control_fastest_s"] < d["python_control_s"]  # T beats the 1-ms form
    assert d["plain_python_final_bits"] == d["vsatctl_final_bits"]
    assert d["montecarlo_1e5_s"] is None and d["montecarlo_1e5_thesis_loop_s"] is None
    assert d["jit_cache_load_s"] > 0
    assert d["vsatctl_final_bits"] == d["python_control_final_bits"]


def test_bench_table(capsys):
    code, out, err = run(
        capsys, "bench", "--sizes", "5", "--repeats", "2", "--no-python-control", "--no-memory",
        "--no-montecarlo",
    )  # fmt: skip
    assert code == 0, err
    assert "one 15-s move" in out and "targets:" in out


@pytest.mark.parametrize(
    "args, match",
    [
        (["--sizes", "0"], "--sizes"),
        (["--sizes", "a,b"], "--sizes"),
        (["--repeats", "0"], "--repeats"),
    ],
)
def test_bad_options(capsys, args, match):
    code, out, err = run(capsys, "bench", *args, "--json")
    assert code == 2 and out == "" and match in err


@pytest.mark.slow
def test_full_bench_json(capsys):
    code, out, err = run(capsys, "bench", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert KEYS <= set(d) and d["batch_10000_s"] is not None
    assert d["max_abs_diff_bits"] == 0.0
    assert d["memory_bounded"] is True and d["montecarlo_1e5_s"] > 0
    # both sweeps ran (which is faster is the benchmark's figure, not a test's: the default
    # loop's capped moves are longer, the thesis loop hunts longer)
    assert d["montecarlo_1e5_thesis_loop_s"] > 0
    print(json.dumps({k: d[k] for k in sorted(KEYS)}))
