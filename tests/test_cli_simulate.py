"""CLI: `vsatctl simulate` (contract keys, files, scenario files, bad input)."""

import json
from pathlib import Path

import pytest

from vsatctl.cli.main import main

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
DONE_WHEN = [
    "simulate",
    "--from",
    "1000",
    "--to",
    "4000",
    "--controller",
    "pi",
    "--kp",
    "2.4",
    "--ki",
    "5",
    "--trajectory",
    "trapezoid",
    "--vmax",
    "350",
    "--accel",
    "350",
    "--correction",
    "1.5",
    "--json",
]
KEYS = {
    "overshoot_pct",
    "rise_time_s",
    "settling_time_s",
    "steady_state_error_bits",
    "final_bits",
    "peak_u_bits",
    "saturated_s",
}


def run(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_issue_3_done_when_command(capsys):
    code, out, err = run(capsys, *DONE_WHEN)
    assert code == 0, err
    m = json.loads(out)
    assert KEYS <= set(m)
    assert m["overshoot_pct"] < 2 and m["settling_time_s"] < 13
    assert abs(m["steady_state_error_bits"]) <= 5
    i = DONE_WHEN.index("--trajectory")
    no_traj = DONE_WHEN[:i] + ["--trajectory", "none"] + DONE_WHEN[i + 6 :]
    code, out, _ = run(capsys, *no_traj)
    m2 = json.loads(out)
    assert m2["saturated_s"] > 0 and m2["overshoot_pct"] > m["overshoot_pct"]


def test_table_csv_and_plot(capsys, tmp_path):
    csv, png = tmp_path / "run.csv", tmp_path / "run.png"
    code, out, err = run(
        capsys,
        "simulate",
        "--from-deg",
        "20",
        "--to-deg",
        "30",
        "--trajectory",
        "trapezoid",
        "--plant",
        "flexible",
        "--wind",
        "7",
        "--load-kg",
        "7",
        "--load-at",
        "feedhorn",
        "--csv",
        str(csv),
        "--plot",
        str(png),
    )
    assert code == 0, err
    assert "settling time" in out and "overshoot" in out
    header = csv.read_text().splitlines()[0].split(",")
    assert header[:3] == ["time_s", "desired_bits", "position_bits"]
    assert "feedhorn_deflection_mm" in header
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    "extra",
    [
        ["--ideal"],
        ["--no-deadzone", "--no-friction"],
        ["--gravity", "constant"],
        ["--delay", "--fixed-point"],
        ["--controller", "lead"],
        ["--controller", "pid-lpf"],
        ["--controller", "pi-notch", "--notch", "16,0.05", "--notch-poles", "20"],
        ["--controller", "pid-lpf", "--kp", "2", "--ki", "3", "--kd", "0.25", "--lpf", "82,0.7"],
        ["--controller", "p", "--kp", "1", "--stall-stop", "1"],
        ["--plant", "nonlinear", "--gravity", "linkage"],
        ["--plant", "linearized"],
        # issue 14's blocks
        ["--feedforward", "1", "--anti-windup", "conditional", "--trajectory", "scurve",
         "--shaper", "zvd"],
        ["--anti-windup", "back-calculation", "--kt", "2", "--fixed-point"],
        ["--acc-limit", "100", "--anti-windup", "clamp-sum"],
        ["--trajectory", "scurve", "--jerk", "2000", "--vmax-down", "400", "--fixed-point"],
        ["--shaper", "2hump-ei", "--shaper-freq", "2.5", "--shaper-zeta", "0.02",
         "--plant", "flexible"],
        [
            "--trajectory",
            "trapezoid",
            "--vmax",
            "500",
            "--accel",
            "400",
            "--decel",
            "200",
            "--stop-rule",
            "thesis",
        ],
    ],
    ids=lambda e: " ".join(e),
)
def test_option_combinations_run(capsys, extra):
    code, out, err = run(
        capsys, "simulate", "--from", "2000", "--to", "2300", "--duration", "4", "--json", *extra
    )
    assert code == 0, err
    assert KEYS <= set(json.loads(out))


def test_scenario_file_runs_onto_one_figure(capsys, tmp_path):
    png = tmp_path / "s.png"
    code, out, err = run(
        capsys,
        "simulate",
        "--scenario",
        str(EXAMPLES / "scenario_pi_vs_trajectory.toml"),
        "--plot",
        str(png),
        "--json",
    )
    assert code == 0, err
    data = json.loads(out)
    assert len(data["runs"]) == 3 and data["title"].startswith("SF1200")
    assert data["runs"][0]["saturated_s"] > 0 and data["runs"][1]["saturated_s"] == 0
    assert png.exists()


@pytest.mark.parametrize(
    "args, message",
    [
        (["--to", "9000"], "target_bits must be within"),
        (["--to-deg", "150", "--from-deg", "20"], "elevation_deg must be within 11.6..118"),
        (["--kp", "-2"], "kp must be a finite number >= 0"),
        (["--ki", "nan"], "ki must be"),
        (["--duration", "-1"], "duration_s must be within"),
        (["--controller", "mpc"], "controller must be one of"),
        (["--plant", "rigid"], "plant must be one of"),
        (["--lead", "300,20"], "lead must be 3"),
        # the profile's loop has a trapezoid (issue 13): without one --vmax is refused
        (["--trajectory", "none", "--vmax", "100"], "need --trajectory trapezoid"),
        (["--trajectory", "trapezoid", "--vmax", "0"], "vmax_bits_s must be within"),
        (["--ideal", "--deadzone"], "--ideal"),
        (["--from", "1000", "--from-deg", "20"], "not both"),
        (["--wind", "-61"], "wind_m_s must be within"),
        (["--gravity", "sideways"], "gravity must be"),
        (["--correction", "0"], "correction must be within"),
        (["--scenario", "/nonexistent.toml"], "file not found"),
    ],
)
def test_bad_input_is_one_line_exit_2(capsys, args, message):
    code, out, err = run(capsys, "simulate", *args)
    assert code == 2 and out == ""
    assert message in err and len(err.strip().splitlines()) == 1


def test_bad_scenario_file_names_the_run(capsys, tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text('[[run]]\nlabel = "a"\n[[run]]\nkp = -1\n')
    code, _, err = run(capsys, "simulate", "--scenario", str(f))
    assert code == 2 and "run 2" in err
    f.write_text("[[run]]\nspeed = 3\n")
    code, _, err = run(capsys, "simulate", "--scenario", str(f))
    assert code == 2 and "unknown simulate option(s): speed" in err


@pytest.mark.parametrize(
    "line, message",
    [
        ('from = "abc"', "from must be a number, got 'abc'"),
        ("lead = 5", "lead must be comma-separated numbers or a list of numbers"),
        ('lead = ["a", "b", "c"]', "lead must be comma-separated numbers"),
        ('deadzone = "false"', "deadzone must be true or false"),
        ("kp = true", "kp must be a number, got True"),
        ("plant = 3", "plant must be a string"),
    ],
)
def test_scenario_file_values_of_the_wrong_type_are_refused(capsys, tmp_path, line, message):
    f = tmp_path / "bad.toml"
    f.write_text(f"[[run]]\n{line}\n")
    code, out, err = run(capsys, "simulate", "--scenario", str(f))
    assert code == 2 and out == "" and message in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--controller", "pi", "--notch", "16,0.05"], "notch needs the pi-notch controller"),
        (["--controller", "pid", "--lpf", "82,0.7"], "lpf needs the pid-lpf controller"),
        (["--anti-windup", "sometimes"], "anti-windup must be one of"),
        (["--anti-windup", "clamp-sum"], "clamp-sum needs --acc-limit"),
        (["--anti-windup", "conditional", "--acc-limit", "50"], "does not go with conditional"),
        (["--kt", "2"], "kt applies to anti-windup back-calculation only"),
        (["--feedforward", "11"], "feedforward must be within 0..10"),
        (["--trajectory", "none", "--jerk", "100"], "need --trajectory trapezoid or scurve"),
        (["--trajectory", "trapezoid", "--jerk", "100"], "--jerk and --vmax-down need"),
        (["--shaper", "zz"], "shaper must be one of"),
        (["--shaper", "none", "--shaper-freq", "2"], "need --shaper"),
        (["--shaper", "zv", "--shaper-freq", "0"], "shaper frequency must be within"),
    ],
)
def test_issue_14_options_reject_bad_input_in_one_line(capsys, extra, message):
    code, out, err = run(capsys, "simulate", "--json", *extra)
    assert code == 2 and message in err and "Traceback" not in err, err


def _sim_json(capsys, *args):
    code = main(["simulate", *args, "--json"])
    cap = capsys.readouterr()
    assert code in (0, None), cap.err
    return json.loads(cap.out)


def test_issue_13_runs_last_until_the_answer_is_known(capsys):
    # the 12 -> 117 deg move (7325 BITS) on the profile's loop takes ~17.8 s to settle (its
    # S-curve, capped 20 % below the top speed along the way, plans ~18.3 s with the shaper's
    # 0.30 s): the default run (planned move + 5 s) ends settled; cut at 10 s it says it is
    # not settled and gives no steady-state error, only its final error (3433 BITS short,
    # 55.6 deg by the kinematics)
    d = _sim_json(capsys, "--from-deg", "12", "--to-deg", "117")
    assert d["settled"] and abs(d["final_error_bits"]) <= 1 and d["settling_time_s"] > 14
    assert abs(d["final_error_deg"]) < 0.05  # the profile's 0.1-deg band
    cut = _sim_json(capsys, "--from-deg", "12", "--to-deg", "117", "--duration", "10")
    assert cut["settled"] is False and cut["steady_state_error_bits"] is None
    assert cut["final_error_bits"] > 3000 and 53 < cut["final_error_deg"] < 58
    # the thesis's loop (trapezoid 350/350) is slower still: 21 s to settle
    thesis = _sim_json(capsys, "--from-deg", "12", "--to-deg", "117", "--kp", "2.4", "--ki",
                       "5", "--feedforward", "0", "--anti-windup", "none", "--trajectory",
                       "trapezoid", "--vmax", "350", "--accel", "350", "--shaper",
                       "none")  # fmt: skip
    assert thesis["settled"] and thesis["settling_time_s"] > 15


def test_issue_13_physical_metrics_and_bands(capsys):
    d = _sim_json(capsys, "--from", "1000", "--to", "4000")
    for key in ("overshoot_deg", "final_error_deg", "settling_abs_s", "peak_speed_bits_s",
                "end_stop_s", "feedhorn_residual_mm", "feedhorn_residual_deg"):  # fmt: skip
        assert key in d, key
    assert d["settling_band_deg"] == 0.1 and d["end_stop_s"] == 0
    wide = _sim_json(capsys, "--from", "1000", "--to", "4000", "--band-deg", "1.0")
    assert wide["settling_abs_s"] < d["settling_abs_s"]
    # the flexible plant rings its feedhorn after the move: tip mm and boresight deg
    f = _sim_json(capsys, "--from-deg", "20", "--to-deg", "60", "--plant", "flexible",
                  "--wind", "15")  # fmt: skip
    assert f["settled"] and f["overshoot_pct"] < 5 and abs(f["final_error_bits"]) < 2
    assert 0 < f["feedhorn_residual_deg"] < 0.1 and f["feedhorn_residual_mm"] > 0


def test_issue_13_saturated_s_counts_only_applied_saturation(capsys):
    d = _sim_json(capsys, "--from", "1000", "--to", "4000", "--ideal", "--trajectory", "none")
    assert d["saturated_s"] == 0 and d["peak_u_bits"] > 255


def test_issue_13_untuned_and_overrides(capsys):
    tuned = _sim_json(capsys, "--from", "1000", "--to", "4000")
    untuned = _sim_json(capsys, "--from", "1000", "--to", "4000", "--untuned")
    assert untuned["overshoot_pct"] > 50 > tuned["overshoot_pct"]  # no trajectory, c 1.0
    p = _sim_json(capsys, "--from", "1000", "--to", "4000", "--controller", "p")
    assert p["label"].startswith("P Kp=1")  # another kind: its thesis gains, not 2.4/5


def test_issue_13_a_run_beyond_the_sample_bound_is_refused(tmp_path, capsys):
    # a profile with a 0.1-ms period and --duration 3600 would be 36 million samples (2.4 GB)
    from vsatctl.profile import builtin_profile_text

    text = builtin_profile_text().replace("period_s = 0.01", "period_s = 0.0001", 1)
    assert "period_s = 0.0001" in text
    prof = tmp_path / "fast.toml"
    prof.write_text(text)
    # (the thesis's trapezoid: the profile's S-curve window would be 2500 periods long here)
    code = main(["simulate", "--duration", "3600", "--profile", str(prof), "--trajectory",
                 "trapezoid", "--shaper", "none"])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2 and "36000001 samples; at most 1000000" in err
    assert len(err.strip().splitlines()) == 1


def test_from_bits_and_to_bits_name_the_same_move_as_from_and_to(capsys):
    # issue 19: the unit in the name, as `point --simulate --from-bits`; --from/--to stay
    a = _sim_json(capsys, "--from", "1000", "--to", "1100")
    b = _sim_json(capsys, "--from-bits", "1000", "--to-bits", "1100")
    assert a == b


def test_the_label_names_the_whole_loop(capsys):
    # the controller, the trajectory with its governor and the shaper: the loop that ran
    d = _sim_json(capsys, "--from", "1000", "--to", "1500", "--duration", "3")
    assert d["label"] == ("PI Kp=16 Ki=10 conditional FF=1, S-curve V 500 (540 down) BITS/s, "
                          "A 2000 BITS/s^2, J 8000 BITS/s^3, 20 % below the top speed, "
                          "governor 3 BITS at 800 BITS/s^2 "
                          "+ MZV shaper (2.55 Hz, zeta 0.05)")  # fmt: skip
    d = _sim_json(capsys, "--from", "1000", "--to", "1500", "--duration", "3", "--kp", "2.4",
                  "--ki", "5", "--feedforward", "0", "--anti-windup", "none", "--trajectory",
                  "trapezoid", "--vmax", "350", "--accel", "350", "--shaper", "none")  # fmt: skip
    assert d["label"] == "PI Kp=2.4 Ki=5, trapezoid V 350 BITS/s, A 350 BITS/s^2"
    code, out, err = run(capsys, "simulate", "--from", "1000", "--to", "1500", "--duration", "3")
    assert code == 0 and "governor 3 BITS at 800" in " ".join(out.split())  # the caption, wrapped
