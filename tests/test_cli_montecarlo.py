"""CLI: `vsatctl montecarlo` (issue 8: JSON contract, reproducibility, study files, errors)."""

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

from vsatctl.cli.main import main

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "montecarlo_spread.toml"


def run(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_json_keys_and_same_result_twice(capsys):
    args = ["montecarlo", "--n", "400", "--seed", "1", "--json"]
    code, out, err = run(capsys, *args)
    assert code == 0, err
    d = json.loads(out)
    assert {"n", "summary", "failures", "worst"} <= set(d) and d["n"] == 400
    for metric in ("overshoot_pct", "settling_time_s", "steady_state_error_bits", "peak_u_bits"):
        assert {"min", "p50", "p95", "max"} <= set(d["summary"][metric])
    # issue 15: the physical specs by default, per spec and "any" (never summed), windup
    # counted apart, the degree metrics with their pointing loss in dB
    f = d["failures"]
    assert set(f) == {"count", "rate", "by_spec", "specs", "rate_ci95", "judged_at"}
    lo, hi = f["rate_ci95"]
    assert f["judged_at"] == "rigid elevation" and lo <= f["rate"] <= hi
    assert set(f["by_spec"]) == {"final_error_deg", "overshoot_deg", "settling_deg", "any"}
    assert f["by_spec"]["any"] == f["count"]
    assert f["specs"]["overshoot_max_deg"] == 0.2 and f["specs"]["max_overshoot_pct"] is None
    assert isinstance(d["windup"], int) and 0 <= d["windup"] <= 400
    for metric in ("overshoot_deg", "final_error_deg", "overshoot_db", "final_error_db"):
        assert d["summary"][metric]["min"] >= 0
    assert d["summary"]["overshoot_db"]["max"] > d["summary"]["final_error_db"]["max"]
    # issue 13: the loop is the profile's [loop] (one set of defaults; its plant is "actuator")
    assert d["plant"] == "actuator" and d["effects"]["gravity"] == "linkage"
    assert d["effects"]["correction"] == 1.5
    assert d["controller"]["kind"] == "pi" and d["trajectory"]["vmax_bits_s"] == 500
    assert d["trajectory"]["shape"] == "scurve" and d["shaper"]["kind"] == "mzv"
    code, out2, _ = run(capsys, *args, "--workers", "1")
    assert out2 == out
    code, out3, _ = run(capsys, "montecarlo", "--n", "400", "--seed", "2", "--json")
    assert out3 != out


def test_table_output_and_plot(capsys, tmp_path):
    png = tmp_path / "mc.png"
    code, out, err = run(capsys, "montecarlo", "--n", "300", "--seed", "3", "--plot", str(png))
    assert code == 0, err
    for text in (
        "overshoot",
        "its pointing loss (Tx)",
        "|final pointing error|",
        "settling time (+/-0.05 deg)",
        "failures at the rigid elevation:",
        "windup",
        "final error deg",
        "worst cases",
        "their parameters",
        "300 runs in",
    ):
        assert text in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "montecarlo" in err  # the progress bar, on stderr


def test_options_reach_the_loop_and_the_specs(capsys):
    code, out, err = run(
        capsys,
        "montecarlo",
        "--n",
        "200",
        "--controller",
        "pid-lpf",
        "--trajectory",
        "none",
        "--plant",
        "flexible",
        "--gravity",
        "off",
        "--correction",
        "1.0",
        "--max-overshoot",
        "50",
        "--max-u",
        "100000",
        "--max-sse",
        "20",
        "--max-settling",
        "30",
        "--worst",
        "2",
        "--duration",
        "8",
        "--json",
    )
    assert code == 0, err
    d = json.loads(out)
    assert d["controller"]["kind"] == "pid-lpf" and d["trajectory"] is None
    assert d["plant"] == "flexible" and d["effects"]["correction"] == 1.0
    assert d["failures"]["specs"]["max_overshoot_pct"] == 50
    assert d["failures"]["specs"]["max_settling_s"] == 30
    # the percent options join the physical specs (issue 15)
    assert {"overshoot_pct", "steady_state_error_bits", "peak_u_bits"} <= set(
        d["failures"]["by_spec"]
    )
    assert "settling_deg" in d["failures"]["by_spec"]
    assert d["duration_s"] == 8 and len(d["worst"]) == 2


def test_spread_file(capsys):
    code, out, err = run(capsys, "montecarlo", "--n", "200", "--spread", str(EXAMPLE), "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["spread"]["load_at"] == ["reflector", "feedhorn"]
    assert d["failures"]["specs"]["max_settling_s"] == 20.0
    code, out, err = run(
        capsys,
        "montecarlo",
        "--n",
        "200",
        "--spread",
        str(EXAMPLE),
        "--max-settling",
        "25",
        "--json",
    )
    assert json.loads(out)["failures"]["specs"]["max_settling_s"] == 25


@pytest.mark.parametrize(
    "content, match",
    [
        ("[loop]\nfrom = 1000\n", "sampled"),
        ("[loop]\nkp = -1\n", "kp"),
        ("[spread]\nwind_m_s = [0, 99]\n", "wind_m_s"),
        ("[specs]\nmax_os = 3\n", "unknown key"),
        ('[loop]\nvmax = 300\ntrajectory = "none"\n', "trajectory"),
    ],
    ids=["sampled-option", "bad-gain", "bad-range", "bad-spec", "vmax-without-trajectory"],
)
def test_bad_study_files_give_one_line(capsys, tmp_path, content, match):
    f = tmp_path / "study.toml"
    f.write_text(content)
    code, out, err = run(capsys, "montecarlo", "--n", "10", "--spread", str(f), "--json")
    assert code == 2 and out == ""
    assert match in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize(
    "args, match",
    [
        (["--n", "0"], "n must be"),
        (["--spread", "nowhere.toml"], "file not found"),
        (["--plant", "rigid"], "plant"),
        (["--workers", "0"], "workers"),
        (["--max-overshoot", "-2"], "max_overshoot_pct"),
    ],
)
def test_bad_options_give_one_line(capsys, args, match):
    code, out, err = run(capsys, "montecarlo", *args, "--json")
    assert code == 2 and out == ""
    assert match in err and len(err.strip().splitlines()) == 1


def test_scheduler_option(capsys):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=1,
        threads_per_worker=2,
        processes=False,
        protocol="tcp",
        dashboard_address=None,
    ) as cluster:
        code, out, err = run(
            capsys,
            "montecarlo",
            "--n",
            "300",
            "--seed",
            "1",
            "--json",
            "--scheduler",
            cluster.scheduler_address,
        )
    assert code == 0, err
    code, local, _ = run(capsys, "montecarlo", "--n", "300", "--seed", "1", "--json")
    assert out == local


def test_subprocess_smoke():
    p = subprocess.run(
        [sys.executable, "-m", "vsatctl", "montecarlo", "--n", "100", "--json"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["n"] == 100


@pytest.mark.slow
def test_issue_8_done_when_10000_runs_twice_the_same():
    # Issue 8 "Done when": montecarlo --n 10000 --seed 1 --json finishes (target < 15 s as a
    # whole command, reported, not asserted: shared machines) and gives the same result twice.
    outs = []
    for _ in range(2):
        t0 = time.perf_counter()
        p = subprocess.run(
            [
                sys.executable,
                "-m",
                "vsatctl",
                "montecarlo",
                "--n",
                "10000",
                "--seed",
                "1",
                "--json",
            ],
            capture_output=True,
            text=True,
            timeout=600,
        )
        assert p.returncode == 0, p.stderr
        outs.append(p.stdout)
        print(f"montecarlo --n 10000 --seed 1 --json: {time.perf_counter() - t0:.1f} s")
    assert outs[0] == outs[1]
    d = json.loads(outs[0])
    assert d["n"] == 10000
    # issue 15 "Done when": by_spec for the physical specs, pointing loss in dB in summary
    assert {"final_error_deg", "overshoot_deg", "settling_deg", "any"} == set(
        d["failures"]["by_spec"]
    )
    assert {"overshoot_db", "final_error_db"} <= set(d["summary"])


def test_workers_and_chunk_size_out_of_range_are_one_line_errors(capsys):
    # issue 13: --workers 100000 would start 100000 threads; --chunk-size 0 never ends
    for args, msg in ((["--workers", "100000"], "workers must be"),
                      (["--chunk-size", "0"], "chunk_size must be")):  # fmt: skip
        code, out, err = run(capsys, "montecarlo", "--n", "10", *args)
        assert code == 2 and msg in err and "Traceback" not in err
        assert len(err.strip().splitlines()) == 1


def test_the_table_title_names_the_trajectory(capsys):
    code, out, err = run(capsys, "montecarlo", "--n", "20", "--seed", "1")
    assert code == 0, err
    flat = " ".join(out.split())  # the title wraps
    assert ("S-curve V 500 (540 down) BITS/s, A 2000 BITS/s^2, J 8000 BITS/s^3, 20 % below the "
            "top speed, governor 3 BITS at 800 BITS/s^2 + MZV shaper (2.55 Hz, zeta 0.05)"
            ) in flat  # fmt: skip
    assert "peak speed" in out
    thesis = ("--trajectory", "trapezoid", "--vmax", "350", "--accel", "350", "--shaper", "none")
    code, out, err = run(capsys, "montecarlo", "--n", "20", "--seed", "1", *thesis)
    assert code == 0, err
    assert "trapezoid V 350 BITS/s, A 350 BITS/s^2," in out and "shaper" not in out


def test_the_api_default_is_the_command_default(capsys):
    # one set of defaults: run_montecarlo(n) sweeps the loop `vsatctl montecarlo` sweeps (the
    # profile's [loop], built in the beyond-PI loop), to the same numbers
    from vsatctl.jsonable import to_jsonable
    from vsatctl.sim.montecarlo.sweep import run_montecarlo

    code, out, err = run(capsys, "montecarlo", "--n", "256", "--seed", "5", "--json")
    assert code == 0, err
    cli = json.loads(out)
    api = to_jsonable(run_montecarlo(256, seed=5).to_dict())
    assert api["controller"] == cli["controller"] and api["trajectory"] == cli["trajectory"]
    assert api["controller"]["kind"] == "pi" and api["controller"]["kp"] == 16.0
    assert api["trajectory"]["shape"] == "scurve" and api["plant"] == cli["plant"] == "actuator"
    assert api["summary"] == cli["summary"] and api["failures"] == cli["failures"]
