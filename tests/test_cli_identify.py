"""CLI: `vsatctl identify openloop|mode|deadzone|spectrum` (issue 5, deliverable 6), in
process via vsatctl.cli.main.main, one real subprocess, and the example script."""

import json
import runpy
import subprocess
import sys
from pathlib import Path

import pytest

from vsatctl import load_profile
from vsatctl.cli.main import main
from vsatctl.ident import synthetic, write_log

PNG = b"\x89PNG\r\n\x1a\n"


def run(capsys, *args):
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("logs")
    files = {}
    for pwm, y0 in ((150, 2597.0), (200, 3152.0)):
        files[f"ol{pwm}"] = write_log(
            d / f"ol{pwm}.csv",
            synthetic.openloop_step_log(pwm_bits=pwm, y0_bits=y0, noise_bits=0.5, seed=pwm),
        )
    log = synthetic.openloop_step_log(pre_s=0.0, noise_bits=0.5)
    bare = d / "bare.csv"
    bare.write_text(
        "t,pos\n"
        + "".join(f"{t:.3f},{y:g}\n" for t, y in zip(log.time_s, log["position_bits"], strict=True))
    )
    files["bare"] = bare
    files["fv"] = write_log(d / "fv.csv", synthetic.free_vibration_log(noise=0.05, offset=0.2))
    files["up"] = write_log(d / "up.csv", synthetic.p_control_step_log(step_bits=100))
    files["down"] = write_log(d / "down.csv", synthetic.p_control_step_log(step_bits=-100))
    files["tones"] = write_log(d / "tones.csv", synthetic.multitone_log(noise=3.0))
    return files


def test_openloop_json_contract_keys_and_values(capsys, logs):
    code, out, err = run(capsys, "identify", "openloop", logs["ol150"], logs["ol200"], "--json")
    assert code == 0 and err == ""
    d = json.loads(out)
    assert {"c", "a", "jeq_kg", "beq_ns_per_m", "mse_bits2"} <= set(d)
    # synthetic truth c 1.5, a 20 (noise 0.5 BITS, two runs): tolerance 1 % and 5 %
    assert d["c"] == pytest.approx(1.5, rel=0.01) and d["a"] == pytest.approx(20, rel=0.05)
    assert len(d["runs"]) == 2 and d["method"] == "lsq" and d["profile_written"] is None


def test_openloop_thesis_method_with_pwm_plot_and_write_profile(capsys, logs, tmp_path):
    out_toml, fig = tmp_path / "id.toml", tmp_path / "ol.png"
    code, out, _ = run(
        capsys,
        "identify",
        "openloop",
        logs["ol150"],
        logs["ol200"],
        "--pwm",
        "150,200",
        "--method",
        "thesis",
        "--plot",
        fig,
        "--write-profile",
        out_toml,
        "--json",
    )
    assert code == 0
    d = json.loads(out)
    assert d["method"] == "thesis" and d["profile_written"] == str(out_toml)
    assert fig.read_bytes()[:8] == PNG
    p = load_profile(out_toml)  # the written profile loads
    assert p.actuator.model_gain_c == pytest.approx(d["c"], rel=1e-5)
    assert p.actuator.model_pole_a_per_s == pytest.approx(d["a"], rel=1e-5)
    assert p.actuator.effective_mass_kg == pytest.approx(d["jeq_kg"], rel=1e-5)
    assert p.actuator.effective_damping_n_s_per_m == pytest.approx(d["beq_ns_per_m"], rel=1e-5)
    # the terminal table, and a second write needs --force
    code, out, err = run(
        capsys,
        "identify",
        "openloop",
        logs["ol150"],
        "--method",
        "thesis",
        "--write-profile",
        out_toml,
    )
    assert code == 2 and "--force" in err
    code, out, _ = run(
        capsys, "identify", "openloop", logs["ol150"], logs["ol200"], "--method", "thesis"
    )
    assert code == 0 and "O.Lm" in out and "Jeq" in out and "95 % confidence" in out


def test_openloop_column_mapping_and_a_profile_option(capsys, logs, tmp_path):
    code, out, _ = run(
        capsys,
        "identify",
        "openloop",
        logs["bare"],
        "--pwm",
        "150",
        "--time-col",
        "t",
        "--position-col",
        "pos",
        "--profile",
        tmp_path / "missing.toml",
    )
    assert code == 2 and "file not found" in out + _
    code, out, _ = run(
        capsys,
        "identify",
        "openloop",
        logs["bare"],
        "--pwm",
        "150",
        "--time-col",
        "t",
        "--position-col",
        "pos",
        "--json",
    )
    assert code == 0 and json.loads(out)["c"] == pytest.approx(1.5, rel=0.01)


def test_mode_json_plot_and_write_profile(capsys, logs, tmp_path):
    out_toml, fig = tmp_path / "m.toml", tmp_path / "m.png"
    code, out, err = run(
        capsys,
        "identify",
        "mode",
        logs["fv"],
        "--column",
        "accel",
        "--plot",
        fig,
        "--write-profile",
        out_toml,
        "--json",
    )
    assert code == 0 and err == ""
    d = json.loads(out)
    assert {"wd_rad_s", "wn_rad_s", "zeta"} <= set(d)
    # truth 16 rad/s, 0.0133 (noise 5 %): tolerance 0.5 % and 8 %
    assert d["wd_rad_s"] == pytest.approx(16, rel=0.005) and d["zeta"] == pytest.approx(
        0.0133, rel=0.08
    )
    assert fig.read_bytes()[:8] == PNG
    p = load_profile(out_toml)
    assert p.antenna.feedhorn_wd_rad_s == pytest.approx(d["wd_rad_s"], rel=1e-5)
    assert p.antenna.feedhorn_zeta == pytest.approx(d["zeta"], rel=1e-5)
    code, out, _ = run(capsys, "identify", "mode", logs["fv"], "--method", "thesis")
    assert code == 0 and "log decrement" in out and "FFT peak" in out


def test_deadzone_json_plot_and_write_profile(capsys, logs, tmp_path):
    out_toml, fig = tmp_path / "d.toml", tmp_path / "d.png"
    code, out, _ = run(
        capsys,
        "identify",
        "deadzone",
        logs["up"],
        logs["down"],
        "--plot",
        fig,
        "--write-profile",
        out_toml,
        "--json",
    )
    assert code == 0
    d = json.loads(out)
    assert (d["up_bits"], d["down_bits"]) == (30.0, -15.0)  # SPEC 2, exact for Kp 1
    assert fig.read_bytes()[:8] == PNG
    p = load_profile(out_toml)
    assert (p.friction.deadzone_up_bits, p.friction.deadzone_down_bits) == (30.0, -15.0)
    code, out, _ = run(capsys, "identify", "deadzone", logs["up"])
    assert code == 0 and "up 30 bits" in out and "not reached" in out  # no down log: NaN
    code, out, _ = run(capsys, "identify", "deadzone", logs["up"], "--json")
    assert json.loads(out)["down_bits"] is None


def test_spectrum_json_and_plot(capsys, logs, tmp_path):
    fig = tmp_path / "s.svg"
    code, out, _ = run(
        capsys, "identify", "spectrum", logs["tones"], "--column", "signal", "--plot", fig, "--json"
    )
    assert code == 0
    d = json.loads(out)
    assert [round(f) for f in d["peaks_hz"]] == [0, 2, 13, 24]  # 0.5, 1.5, 13, 24 Hz tones
    assert d["suggested_cutoff_hz"] == pytest.approx(13, abs=0.05)
    assert fig.read_text().lstrip().startswith("<?xml")
    code, out, _ = run(
        capsys, "identify", "spectrum", logs["tones"], "--column", "signal", "--differentiate"
    )
    assert code == 0 and "suggested" in out and "high" in out


@pytest.mark.parametrize(
    "args, message",
    [
        (["openloop", "nope.csv"], "nope.csv: file not found"),
        (["openloop", "{ol150}", "--method", "magic"], "--method must be one of lsq, thesis"),
        (
            ["openloop", "{ol150}", "--pwm", "150,200,250"],
            "--pwm needs one amplitude for every file or one per file (1 file(s)), got 3",
        ),
        (["openloop", "{ol150}", "--pwm", "200"], "--pwm 200 but column 'u_bits' steps to 150"),
        (["openloop", "{ol150}", "--pwm", "0"], "--pwm must not be 0"),
        (["openloop", "{bare}"], "no column 'time_s'"),
        (["openloop", "{bare}", "--time-col", "t"], "no column 'position_bits'"),
        (["openloop", "{bare}", "--time-col", "t", "--position-col", "pos"], "give --pwm"),
        (["mode", "{fv}", "--column", "accel_z"], "no column 'accel_z'"),
        (["mode", "{fv}", "--method", "x"], "fit, thesis"),
        (["deadzone", "{ol150}"], "has not stalled"),
        (["deadzone", "{up}", "--hold", "0"], "--hold must be > 0"),
        (["spectrum", "{tones}", "--column", "nope"], "no column 'nope'"),
        (
            ["spectrum", "{tones}", "--column", "signal", "--n-peaks", "0"],
            "n_peaks must be an integer within 1..100",
        ),
    ],
)
def test_bad_input_is_one_line_on_stderr_and_exit_2(capsys, logs, args, message):
    args = [a.format(**{k: str(v) for k, v in logs.items()}) for a in args]
    code, out, err = run(capsys, "identify", *args)
    assert code == 2 and out == ""
    assert message in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_bad_data_rows_name_the_file_line_and_column(capsys, tmp_path, logs):
    bad = tmp_path / "bad.csv"
    lines = Path(logs["ol150"]).read_text().splitlines()
    lines[5] = lines[5].split(",")[0] + ",nan,150"
    bad.write_text("\n".join(lines) + "\n")
    code, out, err = run(capsys, "identify", "openloop", bad, "--json")
    assert code == 2 and out == ""
    assert f"{bad}: line 6, column 'position_bits'" in err


def test_missing_column_option_is_a_usage_error(capsys, logs):
    code, _, err = run(capsys, "identify", "spectrum", logs["tones"])
    assert code == 2 and "--column" in err


def test_identify_runs_as_a_real_process(logs):
    r = subprocess.run(
        [sys.executable, "-m", "vsatctl", "identify", "deadzone", str(logs["up"]), "--json"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0 and json.loads(r.stdout)["up_bits"] == 30.0


def test_the_identification_example_runs(tmp_path, capsys):
    example = Path(__file__).parents[1] / "examples" / "02_identify_openloop.py"
    ns = runpy.run_path(str(example))
    ns["main"](str(tmp_path))
    out = capsys.readouterr().out
    assert "lsq" in out and "thesis" in out
    p = load_profile(tmp_path / "identified.toml")
    assert p.actuator.model_gain_c == pytest.approx(1.5, rel=0.01)
    assert (tmp_path / "openloop_fit.png").read_bytes()[:8] == PNG


def test_deadzone_from_the_closed_loop_simulators_csv_logs(capsys, tmp_path):
    # Logs written by vsatctl.simulate (SF1200 defaults: dead zone +30 / -15, friction,
    # integer PWM and BITS) under P control, Kp 1, 100-BITS steps up and down (thesis
    # Fig. 3.12).  The simulator's own CSV columns map with --u-col.  Reference SPEC 2:
    # 30 / -15 bits; tolerance 1 bit (the PWM resolution at Kp 1).
    from vsatctl import ControllerSpec, Scenario, simulate

    files = []
    for start, target in ((2000, 2100), (2100, 2000)):
        sc = Scenario(
            start_bits=start,
            target_bits=target,
            controller=ControllerSpec(kind="p", kp=1.0),
            duration_s=5.0,
        )
        files.append(simulate(sc).write_csv(tmp_path / f"sim_{start}_{target}.csv"))
    code, out, err = run(
        capsys, "identify", "deadzone", *files, "--u-col", "u_calculated_bits", "--json"
    )
    assert code == 0, err
    d = json.loads(out)
    assert d["up_bits"] == pytest.approx(30, abs=1) and d["down_bits"] == pytest.approx(-15, abs=1)
