"""CLI: `vsatctl point` (in-process, and one real subprocess)."""

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from vsatctl.cli.main import main

CONTRACT = {
    "azimuth_deg",
    "elevation_deg",
    "range_km",
    "skew_deg",
    "visible",
    "stroke_m",
    "bits",
    "in_range",
}
BASE_KEYS = {"azimuth_cmd_deg", "elevation_cmd_deg", "skew_cmd_deg"}
DONE_WHEN = ["point", "--site", "42.0308,-93.6319,300", "--sat", "-101"]


def run(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def run_json(capsys, *args):
    code, out, err = run(capsys, *args, "--json")
    assert code == 0 and err == "", err
    assert out.count("\n") == 1  # one JSON object on stdout, nothing else
    return json.loads(out)


def test_done_when_json_matches_the_issue_and_the_kinematics_command(capsys):
    d = run_json(capsys, *DONE_WHEN)
    assert CONTRACT <= set(d) and not BASE_KEYS & set(d)
    # Issue 6 "Done when": azimuth ~ 190.94, elevation ~ 40.91 deg (quoted to 0.01: 0.005).
    assert d["azimuth_deg"] == pytest.approx(190.94, abs=0.005)
    assert d["elevation_deg"] == pytest.approx(40.91, abs=0.005)
    assert d["visible"] is True and d["in_range"] is True and d["reason"] is None
    k = run_json(capsys, "kinematics", "--elevation", repr(d["elevation_deg"]))
    assert d["stroke_m"] == pytest.approx(k["stroke_m"], abs=1e-12)
    assert d["bits"] == pytest.approx(k["bits"], abs=1e-9)


def test_table_output(capsys):
    code, out, err = run(capsys, *DONE_WHEN)
    assert code == 0 and err == ""
    for text in ("190.94", "40.91", "37703.5", "8.16", "2399.2", "azimuth (true)", "in_range"):
        assert text in out


def test_longitude_spellings_and_names_agree(capsys):
    a = run_json(capsys, *DONE_WHEN)
    b = run_json(capsys, "point", "--site", "42.0308,-93.6319,300", "--sat", "101W")
    c = run_json(capsys, "point", "--site", "42.0308,-93.6319,300", "--sat-name", "SES-1")
    assert c["satellite"] == "SES-1" and a["satellite"] is None
    for key in CONTRACT:
        assert a[key] == b[key] == c[key]


def test_southern_hemisphere_site_with_a_negative_latitude(capsys):
    d = run_json(capsys, "point", "--site", "-33.9,18.4", "--sat-name", "astra 2e")
    assert d["satellite"] == "Astra 2E" and d["visible"] is True
    assert 0 < d["azimuth_deg"] < 90  # north-east from Cape Town


def test_base_attitude_adds_the_command_keys(capsys):
    args = [*DONE_WHEN, "--heading", "190", "--pitch", "3", "--roll", "-2"]
    d = run_json(capsys, *args)
    assert BASE_KEYS <= set(d)
    assert d["elevation_cmd_deg"] != pytest.approx(d["elevation_deg"], abs=0.5)
    k = run_json(capsys, "kinematics", "--elevation", repr(d["elevation_cmd_deg"]))
    assert d["bits"] == pytest.approx(k["bits"], abs=1e-9)
    code, out, _ = run(capsys, *args)
    assert code == 0 and "elevation command" in out and "skew command" in out
    # A level base with heading 0 changes nothing.
    lv = run_json(capsys, *DONE_WHEN, "--heading", "0")
    assert lv["azimuth_cmd_deg"] == pytest.approx(lv["azimuth_deg"], abs=1e-9)
    assert lv["skew_cmd_deg"] == pytest.approx(lv["skew_deg"], abs=1e-9)
    # --roll-euler accepts a roll an inclinometer could not read.
    e = run_json(capsys, *DONE_WHEN, "--pitch", "60", "--roll", "40", "--roll-euler")
    assert BASE_KEYS <= set(e)


def test_declination_and_refraction(capsys):
    d = run_json(capsys, *DONE_WHEN, "--declination", "2.5", "--refraction")
    assert d["azimuth_magnetic_deg"] == pytest.approx(d["azimuth_deg"] - 2.5)
    assert d["refraction_deg"] > 0
    code, out, _ = run(capsys, *DONE_WHEN, "--declination", "2.5", "--refraction")
    assert code == 0 and "azimuth (magnetic)" in out and "refraction" in out


def test_not_visible_is_visible_false_and_exit_0(capsys):
    d = run_json(capsys, "point", "--site", "70,0", "--sat", "-101")
    assert d["visible"] is False and d["in_range"] is False
    assert d["stroke_m"] is None and d["bits"] is None
    assert "not visible" in d["reason"]
    code, out, _ = run(capsys, "point", "--site", "70,0", "--sat", "-101")
    assert code == 0 and "not visible: elevation -12.2° is below the horizon" in out


def test_out_of_range_target_gives_null_stroke_and_the_reason(capsys):
    d = run_json(capsys, "point", "--site", "60,0", "--sat", "-50")
    assert d["visible"] is True and d["in_range"] is False
    assert d["stroke_m"] is None and d["bits"] is None
    assert d["reason"] == "elevation 10.2° is below the 11.6° limit of profile SF1200"
    code, out, _ = run(capsys, "point", "--site", "60,0", "--sat", "-50")
    assert code == 0 and "below the 11.6° limit of profile SF1200" in out


def test_sub_satellite_point_skew_is_null_and_undefined(capsys):
    d = run_json(capsys, "point", "--site", "0,-101", "--sat", "-101")
    assert d["skew_deg"] is None and d["azimuth_deg"] is None
    assert d["elevation_deg"] == pytest.approx(90.0) and d["in_range"] is True
    code, out, _ = run(capsys, "point", "--site", "0,-101", "--sat", "-101")
    assert code == 0 and "undefined" in out and "sub-satellite" in out


def test_all_lists_the_catalogue_with_reachability(capsys):
    d = run_json(capsys, "point", "--site", "48.1,11.6,520", "--all")
    assert d["count"] == len(d["satellites"]) >= 15
    assert d["reachable"] == sum(s["in_range"] for s in d["satellites"])
    names = {s["satellite"]: s for s in d["satellites"]}
    assert names["Astra 1KR"]["in_range"] is True and names["Astra 1KR"]["status"] == "ok"
    assert names["SES-1"]["visible"] is False and names["SES-1"]["status"] == "not visible"
    for s in d["satellites"]:
        assert CONTRACT <= set(s)
    code, out, _ = run(capsys, "point", "--site", "48.1,11.6,520", "--all")
    assert code == 0 and "Astra 1KR" in out and "reachable" in out and "not visible" in out
    assert f"{d['reachable']} of {d['count']} reachable by SF1200" in out


def test_all_with_a_user_catalogue_and_a_base_attitude(capsys, tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text('[[satellite]]\nname = "Local Sat"\nlongitude_deg = 10.0\n')
    d = run_json(
        capsys, "point", "--site", "48.1,11.6", "--all", "--catalog", str(f), "--pitch", "2"
    )
    assert "Local Sat" in {s["satellite"] for s in d["satellites"]}
    assert BASE_KEYS <= set(d["satellites"][0])
    code, out, _ = run(capsys, "point", "--site", "48.1,11.6", "--all", "--pitch", "2")
    assert code == 0 and "el cmd" in out and "in the base's frame" in out
    one = run_json(
        capsys, "point", "--site", "48.1,11.6", "--sat-name", "local sat", "--catalog", str(f)
    )
    assert one["satellite"] == "Local Sat"


def test_other_profile_changes_the_reachable_range(capsys, tmp_path):
    code, _, _ = run(capsys, "profile", "export", str(tmp_path / "p.toml"))
    assert code == 0
    p = tmp_path / "p.toml"
    p.write_text(p.read_text().replace("elevation_min_deg = 11.6", "elevation_min_deg = 9.5"))
    d = run_json(capsys, "point", "--site", "60,0", "--sat", "-50", "--profile", str(p))
    assert d["in_range"] is True and d["stroke_m"] > 0


@pytest.mark.parametrize(
    "args, message",
    [
        (["--site", "95,0", "--sat", "0"], "latitude_deg must be within -90..90 deg, got 95"),
        (["--site", "abc", "--sat", "0"], "--site must be LAT,LON[,H_M]"),
        (["--site", "1,2,3,4", "--sat", "0"], "--site must be LAT,LON[,H_M]"),
        (["--site", "42", "--sat", "0"], "--site must be LAT,LON[,H_M]"),
        (["--site", "nan,0", "--sat", "0"], "--site must be finite numbers"),
        (["--site", "40,0,1e7", "--sat", "0"], "height_m must be within -1000..100000 m"),
        (["--site", "40,0", "--sat", "xyz"], "--sat must be a longitude in degrees"),
        (["--site", "40,0", "--sat", "nan"], "--sat must be a finite longitude"),
        (["--site", "40,0", "--sat-name", "Astra 1K"], "did you mean 'Astra 1KR'"),
        (["--site", "40,0"], "give exactly one of --sat LON, --sat-name NAME or --all"),
        (["--site", "40,0", "--sat", "0", "--all"], "give exactly one of"),
        (["--site", "40,0", "--sat", "0", "--pitch", "100"], "pitch_deg must be within -85..85"),
        (
            ["--site", "40,0", "--sat", "0", "--pitch", "60", "--roll", "40"],
            "not an inclinometer reading",
        ),
        (["--site", "40,0", "--sat", "0", "--heading", "nan"], "heading_deg must be a finite"),
        (["--site", "40,0", "--sat", "0", "--declination", "200"], "declination_deg must be"),
        (["--site", "40,0", "--sat", "0", "--catalog", "/nonexistent.toml"], "file not found"),
        (["--site", "40,0", "--sat", "0", "--profile", "/nonexistent.toml"], "file not found"),
    ],
)
def test_bad_point_input_is_one_line_exit_2(capsys, args, message):
    code, out, err = run(capsys, "point", *args)
    assert code == 2 and out == ""
    assert message in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_missing_site_and_non_numeric_options_are_usage_errors(capsys):
    code, _, err = run(capsys, "point", "--sat", "0")
    assert code == 2 and "--site" in err
    code, _, err = run(capsys, "point", "--site", "1,2", "--sat", "0", "--pitch", "up")
    assert code == 2 and "--pitch" in err


def test_point_runs_as_a_real_process():
    r = subprocess.run(
        [sys.executable, "-m", "vsatctl", *DONE_WHEN, "--json"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0 and r.stderr == ""
    d = json.loads(r.stdout)
    assert math.isclose(d["elevation_deg"], 40.91, abs_tol=0.005) and d["in_range"] is True


def test_example_script_runs():
    script = Path(__file__).resolve().parents[1] / "examples" / "06_point_at_satellite.py"
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stderr == ""
    assert "azimuth 190.939 deg, elevation 40.911 deg" in r.stdout
    assert "catalogue satellites reachable" in r.stdout


@pytest.mark.parametrize(
    "site",
    [
        "42.0308N,93.6319W,300",
        "42.0308n, 93.6319w, 300",
        "42.0308,-93.6319,300",
        "42.0308N,-93.6319",
    ],
)
def test_site_accepts_hemisphere_letters_like_sat(capsys, site):
    d = run_json(capsys, "point", "--site", site, "--sat", "101W")
    ref = run_json(capsys, "point", "--site", "42.0308,-93.6319,300", "--sat", "-101")
    tol = 0.01 if site.count(",") == 1 else 1e-12  # no height: 300 m lower, same look angles
    assert d["azimuth_deg"] == pytest.approx(ref["azimuth_deg"], abs=tol)
    assert d["elevation_deg"] == pytest.approx(ref["elevation_deg"], abs=tol)


def test_site_south_and_east_are_negative_and_positive(capsys):
    a = run_json(capsys, "point", "--site", "33.9S,18.4E", "--sat", "19.2E")
    b = run_json(capsys, "point", "--site", "-33.9,18.4", "--sat", "19.2")
    assert a["azimuth_deg"] == b["azimuth_deg"] and a["elevation_deg"] == b["elevation_deg"]


@pytest.mark.parametrize("site", ["42.03X,1", "-42N,93W", "42N", "42N,93W,1,2"])
def test_bad_site_is_one_line(capsys, site):
    code, out, err = run(capsys, "point", "--site", site, "--sat", "101W")
    assert code == 2 and "--site" in err and len(err.strip().splitlines()) == 1


def test_simulate_prints_labelled_values_not_keys(capsys):
    code, out, _ = run(
        capsys, "point", "--site", "42.03N,93.63W", "--sat", "101W", "--simulate",
        "--from-bits", "1000",
    )  # fmt: skip
    assert code == 0
    assert "overshoot_pct" not in out and "settling_time_s" not in out
    assert "settling time (2 % band)" in out and "steady-state error" in out
