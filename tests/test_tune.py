"""`vsatctl tune` (issue 15 item 2): search space, evaluation with common random numbers,
Wilson interval, determinism, the profile copy and the CLI contract.  Tiny budgets and
samples only; the full run is measured in benchmarks/bench_tune.py."""

import json
import tomllib

import numpy as np
import pytest

from vsatctl.cli.main import main
from vsatctl.design.evaluate import evaluate_moves, evaluate_sample
from vsatctl.design.space import (
    BASELINE,
    BASELINE_PARAMS,
    SEARCH_SPACE,
    loop_from_params,
)
from vsatctl.design.specs import PhysicalSpecs
from vsatctl.design.tune import (
    chunk_mapper,
    loop_from_table,
    loop_table,
    tune,
    wilson_ci95,
    write_profile,
)
from vsatctl.errors import ConfigError
from vsatctl.profile import builtin_profile_text, load_profile
from vsatctl.sim.montecarlo.sweep import MC_CONTROLLER, MC_TRAJECTORY, SpreadSpec

PROF = load_profile()
SPECS = PhysicalSpecs.from_profile(PROF)
SPREAD = SpreadSpec().resolve(PROF)
TINY = dict(budget=3, seed=5, n=256, verify_n=256)


@pytest.fixture(scope="module")
def tiny_result():
    return tune(**TINY, workers=2)


def test_wilson_interval_matches_the_hand_computed_score_interval():
    # Wilson (1927): (p + z^2/2n +- z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n), z = 1.95996;
    # k = 2, n = 1000 by hand: 0.000548644 .. 0.00726281; k = 0: 0 .. z^2/(n + z^2)
    lo, hi = wilson_ci95(2, 1000)
    assert lo == pytest.approx(0.000548643588, rel=1e-8)
    assert hi == pytest.approx(0.007262807863, rel=1e-8)
    z2 = 1.959963984540054**2
    assert wilson_ci95(0, 256) == pytest.approx((0.0, z2 / (256 + z2)), rel=1e-9)


def test_the_baseline_point_is_the_thesis_loop_and_selectors_come_first():
    assert BASELINE.controller == MC_CONTROLLER
    assert BASELINE.trajectory.vmax_bits_s == MC_TRAJECTORY.vmax_bits_s
    assert BASELINE.trajectory.decel == MC_TRAJECTORY.decel
    seen = set()
    for d in SEARCH_SPACE:  # every row's selectors are sampled before it
        assert all(name in seen for name, _ in d.requires), d.name
        seen.add(d.name)
    assert BASELINE.effects.correction == 1.5  # hardware, not in the space
    assert "correction" not in seen


def test_a_point_builds_its_loop_and_rows_that_do_not_apply_are_ignored():
    loop = loop_from_params(
        {
            "controller": "pi",
            "kp": 3.0,
            "ki": 2.0,
            "kd": 0.5,
            "anti_windup": "none",
            "acc_limit": 100.0,
            "trajectory": "none",
            "vmax_bits_s": 400.0,
        }
    )
    assert loop.controller.kind == "pi" and loop.controller.kd is None
    assert loop.controller.acc_limit is None and loop.trajectory is None
    lpf = loop_from_params(
        {
            "controller": "pid-lpf",
            "lpf_wc_rad_s": 40.0,
            "anti_windup": "clamp-sum",
            "acc_limit": 500.0,
        }
    )
    assert lpf.controller.lpf == (40.0, 0.7) and lpf.controller.acc_limit == 500.0
    with pytest.raises(ConfigError, match="unknown tuning parameter"):
        loop_from_params({"gain": 1.0})


def test_common_random_numbers_same_seed_same_sample_whatever_the_workers():
    with chunk_mapper(1) as m1, chunk_mapper(2) as m2:
        a = evaluate_sample(BASELINE, PROF, SPECS, n=300, seed=4, spread=SPREAD, mapper=m1)
        b = evaluate_sample(BASELINE, PROF, SPECS, n=300, seed=4, spread=SPREAD, mapper=m2)
        c = evaluate_sample(BASELINE, PROF, SPECS, n=300, seed=5, spread=SPREAD, mapper=m2)
    np.testing.assert_array_equal(a.fails, b.fails)
    for k in a.metrics:
        np.testing.assert_array_equal(a.metrics[k], b.metrics[k])
    assert not np.array_equal(a.metrics["time_to_transmit_s"], c.metrics["time_to_transmit_s"])
    # the thesis's PI overshoots by more than 0.2 deg nearly everywhere (issue 14: ~0.5-0.8 deg)
    assert a.by_spec()["overshoot"] > 0.9 * a.n and a.by_spec()["any"] == a.count


def test_representative_moves_cover_sizes_directions_and_elevations():
    mo = evaluate_moves(BASELINE, PROF, SPECS)
    d = mo.to_dict()
    moves = [(r["start_deg"], r["target_deg"]) for r in d["moves"]]
    sizes = {abs(b - a) for a, b in moves}
    assert min(sizes) <= 2 and max(sizes) >= 45
    assert any(b > a for a, b in moves) and any(b < a for a, b in moves)
    assert min(min(m) for m in moves) <= 20 and max(max(m) for m in moves) >= 105
    t = mo.evaluation.metrics["time_to_transmit_s"]
    assert np.all(np.isfinite(t)) and mo.objective_s == pytest.approx(float(np.mean(t)))


def test_tiny_tune_is_deterministic_and_starts_from_the_baseline(tiny_result):
    d = tiny_result.to_dict()
    again = tune(**TINY, workers=1).to_dict()
    assert json.dumps(d, sort_keys=True, default=str) == json.dumps(
        again, sort_keys=True, default=str
    )
    assert d["trials"][0]["params"] == BASELINE_PARAMS
    assert d["trials"][0]["objective_s"] == pytest.approx(d["baseline"]["objective_s"])
    assert len(d["trials"]) == 3
    lo, hi = d["failure_rate_ci95"]
    assert lo <= d["failure_rate"] <= hi
    assert d["baseline"]["loop"]["controller"]["kp"] == 2.4


def test_the_pareto_front_holds_no_dominated_trial(tiny_result):
    front = tiny_result.pareto()
    assert front
    for p in front:
        for t in tiny_result.trials:
            better = t.objective_s <= p.objective_s and t.failure_rate <= p.failure_rate
            strictly = t.objective_s < p.objective_s or t.failure_rate < p.failure_rate
            assert not (better and strictly)


def test_bad_arguments_are_clear_errors():
    for kw, text in (
        ({"budget": 0}, "budget must be an integer within 1..10000"),
        ({"max_failure_rate": 1.5}, "max_failure_rate must be a fraction"),
        ({"n": 2.5}, "n must be an integer"),
        ({"workers": 0}, "workers must be an integer >= 1"),
    ):
        with pytest.raises(ConfigError, match=text):
            tune(**{**TINY, **kw})


def test_loop_table_round_trips_and_the_profile_copy_keeps_its_comments(tiny_result, tmp_path):
    for loop in (
        BASELINE,
        tiny_result.winner.loop,
        loop_from_params({"controller": "pid-lpf", "trajectory": "none"}),
    ):
        assert loop_from_table(loop_table(loop)) == loop
    out = write_profile(tiny_result, tmp_path / "tuned.toml")
    text = out.read_text()
    assert "# Pointing specs in physical units" in text  # a comment of the source kept
    assert text.startswith(builtin_profile_text().splitlines()[0])
    data = tomllib.loads(text)
    assert loop_from_table(data["loop"]) == tiny_result.winner.loop
    assert data["linkage"] == tomllib.loads(builtin_profile_text())["linkage"]
    with pytest.raises(ConfigError, match="unknown key"):
        loop_from_table({"gains": {}})


def run(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_json_contract_plot_and_profile(capsys, tmp_path):
    png, prof = tmp_path / "t.png", tmp_path / "p.toml"
    args = ["tune", "--budget", "2", "--n", "256", "--verify-n", "256", "--seed", "2"]
    code, out, err = run(capsys, *args, "--json", "--plot", str(png), "--write-profile", str(prof))
    assert code == 0, err
    d = json.loads(out)
    for key in (
        "objective_s",
        "failure_rate",
        "failure_rate_ci95",
        "loop",
        "trials",
        "pareto",
        "baseline",
    ):
        assert key in d
    assert set(d["loop"]) == {"controller", "trajectory", "plant", "effects", "shaper"}
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "loop" in tomllib.loads(prof.read_text())
    # the written profile loads and its [loop] is the winning loop, every setting (the winner
    # of two trials is the beyond-PI loop: S-curve and MZV shaper keys included)
    from vsatctl.design.space import profile_loop

    written = load_profile(prof)
    assert profile_loop(written, plant=written.loop.plant).to_dict() == d["loop"]
    assert d["loop"]["shaper"]["kind"] == "mzv" and written.loop.jerk_bits_s3 == 8000.0
    code, out2, _ = run(capsys, *args, "--json", "--workers", "1")
    assert out2 == out
    code, text, err = run(capsys, *args, "--overshoot-deg", "0.3")
    assert code == 0, err
    assert "thesis" in text and "Pareto front" in text and "tune" in err


@pytest.mark.parametrize(
    ("args", "text"),
    [
        (["--max-failure-pct", "0"], "--max-failure-pct must be within 0..100"),
        (["--budget", "0"], "budget must be an integer within 1..10000"),
        (["--band-deg", "-1"], "settling_band_deg must be a number > 0"),
        (["--plot", "x.pdf"], "use .png or .svg"),
        (["--plant", "rigid"], "plant must be one of"),
    ],
)
def test_cli_bad_options_exit_2_with_one_line(capsys, args, text):
    code, out, err = run(capsys, "tune", *args)
    assert code == 2 and text in err and len(err.strip().splitlines()) == 1


def test_cli_scheduler_gives_the_local_result(capsys):
    distributed = pytest.importorskip("distributed")
    args = ["tune", "--budget", "2", "--n", "256", "--verify-n", "256", "--seed", "3", "--json"]
    with distributed.LocalCluster(
        n_workers=1,
        threads_per_worker=2,
        processes=False,
        protocol="tcp",
        dashboard_address=None,
    ) as cluster:
        code, out, err = run(capsys, *args, "--scheduler", cluster.scheduler_address)
    assert code == 0, err
    code, local, _ = run(capsys, *args)
    assert out == local
    code, _, err = run(capsys, *args, "--scheduler", "   ")
    assert code == 2 and "scheduler must be an address" in err


def test_subprocess_smoke():
    import subprocess
    import sys

    cmd = [
        sys.executable,
        "-m",
        "vsatctl",
        "tune",
        "--budget",
        "1",
        "--n",
        "256",
        "--verify-n",
        "256",
        "--json",
    ]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["trials"][0]["params"] == BASELINE_PARAMS


def test_physical_montecarlo_reports_per_spec_any_and_db():
    from vsatctl.design.evaluate import run_physical_montecarlo

    d = run_physical_montecarlo(256, seed=1, workers=1).to_dict(SPECS)
    f = d["failures"]
    assert set(f["by_spec"]) == {"final_error", "overshoot", "time_to_transmit", "settling", "any"}
    assert f["by_spec"]["any"] == f["count"] <= 256  # never the sum of the columns
    assert f["rate_ci95"][0] <= f["rate"] <= f["rate_ci95"][1]
    for k in ("overshoot_db", "final_error_db", "time_to_transmit_s", "inhibit_s"):
        assert k in d["summary"]
    # dB follows deg through the beam model: the extremes map onto each other (monotone map)
    s = d["summary"]
    for q in ("min", "max"):
        assert s["overshoot_db"][q] == pytest.approx(SPECS.beam.loss_db(s["overshoot_deg"][q]))
    with pytest.raises(ConfigError, match="n must be an integer"):
        run_physical_montecarlo(0)


def test_an_s_curve_loop_with_feedforward_round_trips_through_the_profile_loop_table():
    from vsatctl.control.pid import ControllerSpec
    from vsatctl.control.trajectory import TrajectorySpec
    from vsatctl.design.space import design_loop
    from vsatctl.design.tune import loop_from_table, loop_table
    from vsatctl.plant.effects import HardwareEffects

    loop = design_loop(
        ControllerSpec("pi", kp=8, ki=5, feedforward=1.0, anti_windup="conditional"),
        TrajectorySpec(500, 2000, shape="scurve", jerk_bits_s3=8000),
        plant="nonlinear",
        effects=HardwareEffects(correction=1.5),
    )
    table = loop_table(loop)
    assert table["trajectory"] == "scurve" and "shape" not in table
    back = loop_from_table(table)
    assert (back.controller, back.trajectory, back.effects) == (
        loop.controller,
        loop.trajectory,
        loop.effects,
    )
