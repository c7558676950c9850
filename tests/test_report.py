"""The design report: built on the built-in profile, opened in a real headless Chromium."""

import json
import shutil

import pytest

from vsatctl import ElevationLinkage, load_profile
from vsatctl.report import build_report
from vsatctl.report.context import CANDIDATES, CORRECTED, TRAJECTORY
from vsatctl.sim import Scenario, Simulator

CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    steps = []
    res = build_report(out, progress=lambda label, i, n: steps.append((label, i, n)), fast=True)
    return res, steps


def test_report_writes_index_json_and_figures(report):
    res, steps = report
    assert res.index_html.exists() and res.report_json.exists()
    assert res.n_figures >= 15
    assert steps[0][1] == 0 and steps[-1][0] == "writing"  # progress reached the end
    html = res.index_html.read_text()
    assert "http://" not in html and "https://" not in html  # no network resources
    for f in (res.out_dir / "fig").glob("*.png"):
        assert f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_report_json_agrees_with_the_api(report):
    res, _ = report
    data = json.loads(res.report_json.read_text())
    lk = ElevationLinkage(load_profile())
    kin = data["sections"]["kinematics"]["data"]
    assert kin["lock_stroke_m"] == lk.lock_stroke_m
    assert kin["operating_range_deg"] == list(lk.operating_range_deg)
    large = data["sections"]["trajectory"]["data"]["large"]
    direct = (
        Simulator()
        .run(Scenario(1000, 4000, CANDIDATES["PI"], TRAJECTORY, effects=CORRECTED))
        .metrics
    )
    assert large["overshoot_pct"] == direct.overshoot_pct
    assert large["settling_time_s"] == direct.settling_time_s
    assert large["steady_state_error_bits"] == direct.steady_state_error_bits


def test_report_has_every_section_and_a_verdict(report):
    res, _ = report
    data = json.loads(res.report_json.read_text())
    keys = list(data["sections"])
    for key in ("profile", "kinematics", "identification", "models", "uncompensated",
                "pi_design", "trajectory", "disturbances", "filters", "filter_design",
                "robustness", "pointing", "verdict"):
        assert key in keys
    verdict = data["sections"]["verdict"]["data"]
    assert verdict["recommended"] in {"PI (no trajectory)", "PI + trapezoid",
                                      "PI-notch + trapezoid", "PID-LPF + trapezoid"}
    assert len(verdict["rows"]) == 4


def test_report_thesis_cells_are_the_analysis_api_cells(report):
    from vsatctl.analysis import thesis_tables

    res, _ = report
    data = json.loads(res.report_json.read_text())["sections"]["pi_design"]["data"]
    api = {t.key: t for t in thesis_tables()}
    for key in ("table_4_1", "table_4_2", "table_4_3"):
        assert [c["match"] for c in data[key]] == [c.match for c in api[key].cells]
        assert data[key][0]["computed"] == pytest.approx(
            json.loads(json.dumps(api[key].cells[0].to_dict()))["computed"])


@pytest.mark.slow
def test_report_opens_in_headless_chromium_without_errors(report, tmp_path):
    playwright = pytest.importorskip("playwright.sync_api")
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    assert exe, "Debian's chromium is required (.ci/run installs it from .ci/system-packages)"
    res, _ = report
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=exe, args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": 1200, "height": 900})
        errors = []
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: errors.append(str(e)))
        failed = []
        page.on("requestfailed", lambda r: failed.append(r.url))
        page.goto(res.index_html.resolve().as_uri(), wait_until="load")
        widths = page.evaluate("Array.from(document.images).map(i => i.naturalWidth)")
        shot = tmp_path / "report.png"
        page.screenshot(path=str(shot), full_page=True)
        browser.close()
    assert errors == [] and failed == []
    assert len(widths) == res.n_figures and all(w > 0 for w in widths)
    assert shot.stat().st_size > 10_000
