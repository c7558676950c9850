"""CLI: `vsatctl analyze` and `vsatctl filter` (in-process, and one real subprocess)."""

import json
import subprocess
import sys

import pytest

from vsatctl.cli.main import main

PNG = b"\x89PNG\r\n\x1a\n"


def run(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_issue_done_when_pi_5_25_json(capsys):
    code, out, err = run(capsys, "analyze", "pi", "--kp", "5", "--ki", "25", "--json")
    assert code == 0 and err == ""
    d = json.loads(out)
    # JSON contract (issue 4): poles [[re, im]], stable, step {overshoot_pct, rise, settling}
    assert {"poles", "stable", "step"} <= set(d)
    assert {"overshoot_pct", "rise_time_s", "settling_time_s"} <= set(d["step"])
    poles = sorted(d["poles"], key=lambda p: (p[0], p[1]))
    assert poles[0] == pytest.approx([-12.87, 0.0], abs=0.005)  # "-12.87" (2 decimals)
    assert poles[1] == pytest.approx([-3.56, -6.75], abs=0.005)  # "-3.56 ± j6.75"
    assert poles[2] == pytest.approx([-3.56, 6.75], abs=0.005)
    assert d["step"]["overshoot_pct"] == pytest.approx(44.0, abs=0.5)  # "≈ 44 %"
    assert d["stable"] is True and "discrete_poles" not in d


def test_issue_done_when_filter_notch_json(capsys):
    code, out, _ = run(
        capsys, "filter", "notch", "--wn", "16", "--zeta", "0.05", "--poles", "20", "--T", "0.01",
        "--json",
    )  # fmt: skip
    assert code == 0
    d = json.loads(out)
    assert {"b", "a", "continuous"} <= set(d) and set(d["continuous"]) >= {"num", "den"}
    assert d["b"] == pytest.approx([0.7233, -1.4, 0.6944], abs=5e-5)  # SPEC 6, 4 decimals
    assert d["a"] == pytest.approx([1.0, -1.6667, 0.6944], abs=5e-5)
    assert d["continuous"]["den"] == pytest.approx([1, 40, 400])


def test_filter_lowpass_json_and_text(capsys):
    code, out, _ = run(
        capsys, "filter", "lowpass", "--wc", "82", "--zeta", "0.7", "--T", "0.01", "--json"
    )
    d = json.loads(out)
    assert code == 0 and d["continuous"]["den"] == pytest.approx([1, 114.8, 6724])
    assert d["b"][0] == pytest.approx(0.2384, abs=5e-5)  # SPEC 6
    assert d["a"][1:] == pytest.approx([-1.1162, 0.3546], abs=5e-5)
    code, out, _ = run(capsys, "filter", "lowpass", "--wc", "82")
    assert code == 0 and "6724 / (s^2 + 114.8 s + 6724)" in out


def test_filter_plot(capsys, tmp_path):
    p = tmp_path / "notch.png"
    code, out, _ = run(
        capsys, "filter", "notch", "--wn", "16", "--zeta", "0.05", "--poles", "20,30",
        "--plot", str(p), "--json",
    )  # fmt: skip
    assert code == 0 and json.loads(out)["figure"] == str(p)
    assert p.read_bytes()[:8] == PNG


def test_discrete_json_keys_and_methods(capsys):
    code, out, _ = run(
        capsys, "analyze", "pi", "--kp", "1.45", "--ki", "5", "--discrete", "--T", "0.01",
        "--plant-method", "zoh", "--controller-method", "backward_euler", "--json",
    )  # fmt: skip
    d = json.loads(out)
    assert code == 0 and d["discrete_stable"] is True
    assert all(len(p) == 2 and (p[0] ** 2 + p[1] ** 2) < 1 for p in d["discrete_poles"])
    assert d["discrete"]["plant_method"] == "zoh" and d["discrete"]["dt_s"] == 0.01
    # Table 4-3's poles are the e^{sT} of the continuous ones
    z1 = min(d["discrete"]["sampled_poles"], key=lambda p: p[0])
    assert z1[0] == pytest.approx(0.8348, abs=5e-5)


def test_method_options_imply_discrete(capsys):
    code, out, _ = run(capsys, "analyze", "pi", "--controller-method", "tustin", "--json")
    assert code == 0 and "discrete_poles" in json.loads(out)


def test_defaults_lead_flexible_delay_and_text(capsys):
    code, out, _ = run(capsys, "analyze", "lead", "--json")
    d = json.loads(out)
    assert sorted(p[0] for p in d["poles"]) == pytest.approx([-266.19, -33.81], abs=0.005)
    assert d["cancelled_poles"] == [[-20.0, 0.0]]
    code, out, _ = run(capsys, "analyze", "pi-notch", "--plant", "flexible", "--json")
    d = json.loads(out)
    assert code == 0 and len(d["poles"]) == 7 and d["plant"]["feedhorn_zeta"] == 0.05
    code, out, _ = run(capsys, "analyze", "pi", "--delay", "pade2", "--json")
    d = json.loads(out)
    assert code == 0 and d["delay"]["pade_order"] == 2 and len(d["delay"]["poles"]) == 5
    code, out, _ = run(capsys, "analyze", "pi", "--delay", "pade2", "--discrete")
    assert code == 0
    for text in ("BIBO stable", "closed-loop eigenvalues", "phase margin",
                 "effect of a Pade-2 delay", "discrete verdict", "system type 2"):  # fmt: skip
        assert text in out


def test_plant_transfer_function_and_zeros_options(capsys):
    code, out, _ = run(
        capsys, "analyze", "pi", "--kp", "5", "--ki", "25", "--plant", "[30]/[1,20,0]", "--json"
    )
    assert code == 0 and min(p[0] for p in json.loads(out)["poles"]) == pytest.approx(
        -12.874, abs=1e-3
    )
    # Appendix B case 1 from its zeros: Kp 30, Ki 125
    code, out, _ = run(capsys, "analyze", "pid", "--zeros", "5,25", "--kd", "1", "--json")
    spec = json.loads(out)["controller"]["spec"]
    assert code == 0 and (spec["kp"], spec["ki"], spec["kd"]) == (30.0, 125.0, 1.0)
    code, out, _ = run(capsys, "analyze", "pi", "--zeros", "2", "--kp", "2.5", "--json")
    assert json.loads(out)["controller"]["spec"]["ki"] == 5.0
    code, out, _ = run(capsys, "analyze", "pid-lpf", "--lpf", "82,0.7", "--json")
    assert json.loads(out)["controller"]["spec"]["kind"] == "pid-lpf"


def test_plot_dir_writes_the_figures(capsys, tmp_path):
    code, out, _ = run(
        capsys, "analyze", "pid-lpf", "--discrete", "--plot-dir", str(tmp_path), "--json"
    )
    figs = json.loads(out)["figures"]
    assert code == 0 and len(figs) == 6
    for f in figs:
        with open(f, "rb") as fh:
            assert fh.read(8) == PNG


@pytest.mark.parametrize(
    "args, message",
    [
        (["analyze", "pi", "--kp", "-1"], "--kp must be >= 0"),
        (["analyze", "pi", "--notch", "16,0.05"], "--notch needs the pi-notch controller"),
        (["analyze", "pi", "--notch-poles", "20"], "--notch-poles needs the pi-notch"),
        (["analyze", "pid", "--lpf", "82,0.7"], "--lpf needs the pid-lpf controller"),
        (["analyze", "pi", "--settling-band", "0.05"], "--band-pct 5"),
        (["analyze", "pi", "--band-pct", "150"], "--band-pct must be within"),
        (["analyze", "pi", "--export", "scilab"], "--export must be one of"),
        (["analyze", "pi", "--export", "matlab", "--json"], "choose one"),
        (["analyze", "pi", "--ki", "inf"], "finite"),
        (["analyze", "pi", "--plant", "1,2,3/1,2"], "improper"),
        (["analyze", "pi", "--plant", "30/x"], "NUM/DEN"),
        (["analyze", "pi", "--plant", "nonlinear"], "no transfer function"),
        (["analyze", "pi", "--discrete", "--plant-method", "bilinear"], "plant_method"),
        (["analyze", "pi", "--controller-method", "euler"], "controller_method"),
        (["analyze", "pi", "--delay", "pade5"], "--delay"),
        (["analyze", "pd"], "CONTROLLER must be one of"),
        (["analyze", "pi", "--kd", "1"], "--kd does not apply to a pi"),
        (["analyze", "lead", "--kp", "2"], "--kp does not apply"),
        (["analyze", "lead", "--lead", "300,20"], "3 comma-separated"),
        (["analyze"], "give a CONTROLLER"),
        (["analyze", "pi", "--thesis-tables"], "--thesis-tables takes no CONTROLLER"),
        (["analyze", "--thesis-tables", "--kp", "1"], "--thesis-tables takes no"),
        (["analyze", "pid", "--discrete", "--controller-method", "zoh"], "improper controller"),
        (["analyze", "pi", "--T", "0"], "--T must be within"),
        (["analyze", "pi", "--rise-limits", "0.9,0.1"], "rise_limits"),
        (["analyze", "pi", "--feedhorn-zeta", "0.05"], "flexible plant only"),
        (["analyze", "pi-notch", "--notch", "400,0.05"], "Nyquist"),
        (["filter", "notch", "--wn", "-16", "--zeta", "0.05", "--poles", "20"], "wn_rad_s"),
        (["filter", "notch", "--wn", "abc", "--zeta", "0.05", "--poles", "20"], "number"),
        (["filter", "notch", "--wn", "16", "--zeta", "0.05"], "--poles"),
        (["filter", "lowpass", "--wc", "400", "--T", "0.01"], "Nyquist"),
        (["filter", "lowpass"], "--wc is required"),
    ],
)
def test_bad_input_is_one_line_exit_2(capsys, args, message):
    code, out, err = run(capsys, *args)
    assert code == 2 and out == ""
    assert message in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_thesis_tables_text(capsys):
    code, out, err = run(capsys, "analyze", "--thesis-tables")
    assert code == 0 and err == ""
    for title in (
        "Table 4-1",
        "Table 4-2",
        "Table 4-3",
        "Table 5-1",
        "Table 5-2",
        "Table 5-3",
        "Eqs 5.6-5.8",
        "Eqs 5.9, 5.11, 5.12",
        "lead filter",
        "Appendix B",
        "SPEC 8",
    ):
        assert title in out, title  # fmt: skip
    assert "reproduced by the continuous closed loop sampled with zoh" in out
    assert "138 of 182 printed cells reproduced" in out


def test_thesis_tables_json(capsys):
    code, out, _ = run(capsys, "analyze", "--thesis-tables", "--json")
    d = json.loads(out)
    assert code == 0 and len(d["tables"]) == 11
    assert d["summary"]["matched"] == 138
    assert d["table_4_3_discretisation"]["best"].startswith("the continuous closed loop")
    c = d["tables"][0]["cells"][0]
    assert {"printed", "computed", "difference", "match", "tolerance"} <= set(c)


@pytest.mark.slow
def test_thesis_tables_figures(capsys, tmp_path):
    code, out, _ = run(capsys, "analyze", "--thesis-tables", "--plot-dir", str(tmp_path), "--json")
    figs = json.loads(out)["figures"]
    assert code == 0 and len(figs) == 15
    for f in figs:
        with open(f, "rb") as fh:
            assert fh.read(8) == PNG


def test_console_script_runs_as_a_real_process():
    r = subprocess.run(
        [sys.executable, "-m", "vsatctl", "analyze", "pi", "--kp", "5", "--ki", "25", "--json"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0 and r.stderr == ""
    assert json.loads(r.stdout)["stable"] is True
    r = subprocess.run(
        [sys.executable, "-m", "vsatctl", "analyze", "pi", "--kp", "-1"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2 and r.stdout == "" and r.stderr.strip().count("\n") == 0


def test_kp_is_a_float_option_like_simulate(capsys):
    code, out, _ = run(capsys, "analyze", "pi", "--kp", "2.4", "--ki", "5", "--json")
    assert code == 0 and json.loads(out)["controller"]["spec"]["kp"] == 2.4


def test_band_pct_sets_the_settling_band_in_percent(capsys):
    code, out, _ = run(capsys, "analyze", "pi", "--band-pct", "5", "--json")
    d = json.loads(out)["step"]
    assert code == 0 and d["settling_band"] == pytest.approx(0.05)
    _, out2, _ = run(capsys, "analyze", "pi", "--json")
    assert d["settling_time_s"] < json.loads(out2)["step"]["settling_time_s"]  # wider band


def test_export_python_control_rebuilds_the_analysed_loop_exactly(capsys):
    import control as ct
    import numpy as np

    args = ("analyze", "pi", "--kp", "2.4", "--ki", "5", "--discrete")
    code, code_text, _ = run(capsys, *args, "--export", "python-control")
    assert code == 0
    ns: dict = {}
    exec(code_text, ns)  # the exported script, as a user would run it
    _, out, _ = run(capsys, *args, "--json")
    d = json.loads(out)
    poles = sorted(np.roots(ns["T"].den[0][0]), key=lambda z: (z.real, z.imag))
    ref = sorted((complex(*p) for p in d["poles"]), key=lambda z: (z.real, z.imag))
    np.testing.assert_allclose(poles, ref, rtol=1e-9)
    assert ns["Tz"].dt == 0.01 and isinstance(ns["G"], ct.TransferFunction)
    zpoles = np.sort_complex(np.roots(ns["Tz"].den[0][0]))
    zref = np.sort_complex([complex(*p) for p in d["discrete"]["poles"]])
    np.testing.assert_allclose(zpoles, zref, rtol=1e-9)


def test_export_matlab_writes_tf_statements(capsys):
    import re

    code, text, _ = run(capsys, "analyze", "pi", "--kp", "2.4", "--ki", "5", "--export", "matlab")
    assert code == 0
    m = re.search(r"^T = tf\(\[([^\]]*)\], \[([^\]]*)\]\);$", text, re.M)
    assert m is not None, text
    assert [float(x) for x in m.group(1).split()] == [72.0, 150.0]  # Kp 30, Ki 30 (30 = c a)
    assert [float(x) for x in m.group(2).split()] == [1.0, 20.0, 72.0, 150.0]


def test_non_numeric_gain_is_refused_by_the_option_type_as_in_simulate(capsys):
    for cmd in (["analyze", "pi"], ["simulate"]):
        code, out, err = run(capsys, *cmd, "--kp", "abc")
        assert code == 2 and out == "" and "Invalid value for '--kp'" in err
        assert "Traceback" not in err


def test_analyze_draws_nothing_unless_asked():
    # python-control imports matplotlib itself; vsatctl's figures load only with --plot-dir
    code = (
        "import sys\nfrom vsatctl.cli.main import main\n"
        "main(['analyze', 'pi', '--json'])\n"
        "print([m for m in sys.modules if m.startswith('vsatctl.figures')])\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert out.strip().splitlines()[-1] == "[]"
