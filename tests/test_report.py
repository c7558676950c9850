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
    for key in (
        "profile",
        "kinematics",
        "identification",
        "models",
        "uncompensated",
        "pi_design",
        "trajectory",
        "disturbances",
        "filters",
        "filter_design",
        "robustness",
        "pointing",
        "verdict",
    ):
        assert key in keys
    assert keys[0] == "verdict"  # the verdict and its summary table come first in the page
    res_html = res.index_html.read_text()
    first = res_html.index("<section ")
    assert res_html.index('<section id="verdict">') == first
    assert res_html.index("Verdict: every candidate", first) < res_html.index('id="profile"')


CANDIDATE_LABELS = {
    "PI, no trajectory",
    "PI + trapezoid (thesis)",
    "PI-notch + trapezoid",
    "PID-LPF + trapezoid",
    "beyond-PI loop",
    "tuned loop (vsatctl tune)",
}


def test_verdict_recommends_nothing_that_fails(report):
    res, _ = report
    sec = json.loads(res.report_json.read_text())["sections"]["verdict"]
    d = sec["data"]
    cmp_ = d["comparison"]
    limit = cmp_["max_failure_rate"]
    assert set(cmp_["candidates"]) == CANDIDATE_LABELS
    assert cmp_["plants"] == ["nonlinear", "flexible"]  # every candidate on both plants
    for label, c in cmp_["candidates"].items():
        rates = [p["failure_rate"] for p in c["plants"].values()]
        assert set(c["plants"]) == {"nonlinear", "flexible"}
        assert c["passes"] == all(r <= limit for r in rates), label
        assert (label in d["passing"]) == c["passes"]
    rec = d["recommended"]
    assert rec is None or cmp_["candidates"][rec]["passes"]
    # the table says the same: a row reads PASSES only when it passes, and the page says
    # plainly when nothing is recommended
    summary = sec["tables"][0]
    for row in summary["rows"]:
        name = row[0]["value"] if isinstance(row[0], dict) else row[0]  # the best row marked
        label = name.removesuffix(" (recommended)")
        assert (row[2] == "PASSES") == cmp_["candidates"][label]["passes"]
        assert name.endswith("(recommended)") == (label == rec) == isinstance(row[0], dict)
    if rec is None:
        assert "No candidate passes" in sec["text"][0] and "none is recommended" in sec["text"][0]
    else:
        assert f"Recommended: {rec}." in sec["text"][0]
    # the beyond-PI loop passes (0 of 10 000 measured, issue 14), so something is recommended;
    # the tuned loop starts from it, so it verifies, and it is recommended only if it passes
    assert cmp_["candidates"]["beyond-PI loop"]["passes"] and rec is not None
    assert d["tune"]["verified"]
    tuned = cmp_["candidates"]["tuned loop (vsatctl tune)"]
    assert rec != "tuned loop (vsatctl tune)" or tuned["passes"]
    # the thesis's loop overshoots by ~0.5-0.8 deg (issue 14): it fails, and the page says so
    assert "PI + trapezoid (thesis)" in d["failing"] and "PI + trapezoid (thesis)" in sec["text"][0]
    # the tuned loop is judged like the others, and the page says what budget it used
    tune = d["tune"]
    assert f"budget of {tune['budget']} candidate evaluations" in " ".join(sec["text"])


def test_verdict_failure_counts_are_per_spec_and_never_summed(report):
    res, _ = report
    sec = json.loads(res.report_json.read_text())["sections"]["verdict"]
    table = sec["tables"][1]
    cols = table["columns"]
    j_any, j_runs = cols.index("any spec"), cols.index("runs")
    per = [j for j, c in enumerate(cols) if ":" in c]
    assert [cols[j].split(":")[0] for j in per] == [
        "final_error", "overshoot", "time_to_transmit", "settling"]  # fmt: skip
    data = sec["data"]["comparison"]["candidates"]
    summed = 0
    for row in table["rows"]:
        counts = [row[j] for j in per]
        assert max(counts) <= row[j_any] <= min(sum(counts), row[j_runs])
        bs = data[row[0]]["plants"][row[1]]["by_spec"]
        assert row[j_any] == bs["any"] and counts == [bs[c] for c in
                                                      ("final_error", "overshoot",
                                                       "time_to_transmit", "settling")]  # fmt: skip
        summed += sum(counts) > row[j_any]
    assert summed  # some run breaks two specs here, so a summed count would differ
    prose = " ".join(s_ for s in json.loads(res.report_json.read_text())["sections"].values()
                     for s_ in s["text"])  # fmt: skip
    assert "failures out of" not in prose


def test_verdict_measures_settling_from_the_start_and_the_plan_end(report):
    res, _ = report
    sec = json.loads(res.report_json.read_text())["sections"]["verdict"]
    cols = sec["tables"][2]["columns"]
    assert "settling from start p95 [s]" in cols and "settling after plan end p95 [s]" in cols
    assert "overshoot p95 [deg]" in cols and "overshoot p95 [dB]" in cols
    for c in sec["data"]["comparison"]["candidates"].values():
        for p in c["plants"].values():
            s = p["summary"]
            a, b = s["settling_abs_s"]["p50"], s["settling_after_plan_s"]["p50"]
            if a is not None and b is not None:
                assert b < a  # measured from a later instant


def test_report_thesis_cells_are_the_analysis_api_cells(report):
    from vsatctl.analysis import thesis_tables

    res, _ = report
    data = json.loads(res.report_json.read_text())["sections"]["pi_design"]["data"]
    api = {t.key: t for t in thesis_tables()}
    for key in ("table_4_1", "table_4_2", "table_4_3"):
        assert [c["match"] for c in data[key]] == [c.match for c in api[key].cells]
        assert data[key][0]["computed"] == pytest.approx(
            json.loads(json.dumps(api[key].cells[0].to_dict()))["computed"]
        )


CHECK_PAGE = """() => {
  const de = document.documentElement;
  const boxes = Array.from(document.querySelectorAll('nav li')).map(l => l.getBoundingClientRect());
  let tocOverlap = 0;
  for (let i = 0; i < boxes.length; i++)
    for (let j = i + 1; j < boxes.length; j++) {
      const a = boxes[i], b = boxes[j];
      if (a.left < b.right - 1 && b.left < a.right - 1
          && a.top < b.bottom - 1 && b.top < a.bottom - 1) tocOverlap++;
    }
  let misaligned = [];
  for (const t of document.querySelectorAll('table')) {
    const ths = t.querySelectorAll('thead th');
    const row = t.querySelector('tbody tr');
    if (!row) continue;
    row.querySelectorAll('td').forEach((td, k) => {
      const a = getComputedStyle(ths[k]).textAlign, b = getComputedStyle(td).textAlign;
      if (a !== b) misaligned.push(t.closest('.tw').previousElementSibling.textContent
                                   + ' / ' + ths[k].textContent);
    });
  }
  return {
    scrollWidth: de.scrollWidth, clientWidth: de.clientWidth,
    images: Array.from(document.images).map(i => i.complete && i.naturalWidth > 0),
    tocOverlap, misaligned,
  };
}"""


def render_page(index_html, width, shot=None):
    """Open the report in Debian's headless Chromium at ``width`` px; the page's measurements
    and the console errors / failed requests."""
    playwright = pytest.importorskip("playwright.sync_api")
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    assert exe, "Debian's chromium is required (.ci/run installs it from .ci/system-packages)"
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=exe, args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": width, "height": 900})
        errors = []
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.on("requestfailed", lambda r: errors.append(f"failed: {r.url}"))
        page.goto(index_html.resolve().as_uri(), wait_until="load")
        m = page.evaluate(CHECK_PAGE)
        if shot is not None:
            page.screenshot(path=str(shot), full_page=True)
        browser.close()
    return m, errors


@pytest.mark.slow
@pytest.mark.parametrize("width", [1400, 400])
def test_report_renders_in_chromium_at_desktop_and_phone_width(report, tmp_path, width):
    res, _ = report
    shot = tmp_path / f"report_{width}.png"
    m, errors = render_page(res.index_html, width, shot)
    assert errors == []
    assert m["scrollWidth"] <= m["clientWidth"], "the page scrolls sideways"
    assert len(m["images"]) == res.n_figures and all(m["images"])
    assert m["tocOverlap"] == 0 and m["misaligned"] == []
    assert shot.stat().st_size > 10_000


def test_every_report_figure_passes_the_layout_checks(report):
    """Labels near their markers, no overlapping text boxes, every label inside its axes, no
    legend over data (vsatctl.figures.layout), for every figure the report wrote."""
    res, _ = report
    layout = json.loads(res.report_json.read_text())["figure_layout"]
    pngs = {p.stem for p in (res.out_dir / "fig").glob("*.png")}
    assert set(layout) == pngs
    assert {k: v for k, v in layout.items() if v} == {}


#: a copy of the built-in profile with another crank and dish (and, to catch more hard-coding,
#: another effective actuator mass, wind area and upward dead zone)
def _modified_profile():
    p = load_profile()
    d = p.to_dict()
    return p.replace(
        linkage={**d["linkage"], "crank_m": 0.12},
        antenna={**d["antenna"], "mass_kg": 48.0},
        actuator={**d["actuator"], "effective_mass_kg": 9500.0},
        disturbance={**d["disturbance"], "wind_area_m2": 1.2},
        friction={**d["friction"], "deadzone_up_bits": 26.0},
    )


@pytest.fixture(scope="module")
def modified_report(tmp_path_factory):
    prof = _modified_profile()
    return prof, build_report(tmp_path_factory.mktemp("modified"), prof, fast=True)


def _prose(res) -> str:
    data = json.loads(res.report_json.read_text())
    return " ".join(" ".join(s["text"]) for s in data["sections"].values())


def _sf1200_prose_numbers():
    """Numbers the built-in profile's report prints in its prose that follow from the fields
    the modified profile changes (computed from the SF1200 itself, not copied)."""
    from vsatctl.plant.wind import wind_force_n
    from vsatctl.report.text import kilo

    sf = load_profile()
    lk = ElevationLinkage(sf)
    s_lo, s_hi = lk.operating_stroke_range_m
    return [
        f"{lk.lock_stroke_m:.4f} m",
        f"stroke {s_lo:.4f}-{s_hi:.4f} m",
        f"{-lk.lock_margin_m * 1000:.1f} mm",
        f"{kilo(sf.actuator.effective_mass_kg)} kg",
        f"{sf.antenna.mass_kg:g} kg antenna",
        f"{wind_force_n(7.0, sf):.1f} N",  # 1/2 rho V^2 c_d A: 57.6 N (one wind model)
        f"{wind_force_n(15.0, sf):.1f} N",
        f"A_F {sf.disturbance.wind_area_m2:g} m^2",
        f"{sf.friction.deadzone_up_bits:+g} / ",
        "(hardware",  # the thesis's measurements on its own antenna
        "264.3",  # the thesis's printed flexible denominator
    ]


def test_builtin_report_prose_holds_the_numbers_the_test_looks_for(report):
    res, _ = report
    text = _prose(res)
    for s in _sf1200_prose_numbers():
        assert s in text, s  # else the next test could not fail


def test_report_of_another_profile_prints_none_of_the_sf1200_numbers(modified_report):
    from vsatctl.plant.wind import wind_force_n

    prof, res = modified_report
    text = _prose(res)
    for s in _sf1200_prose_numbers():
        assert s not in text, s
    # ... and its own values instead
    lk = ElevationLinkage(prof)
    assert f"{lk.lock_stroke_m:.4f} m" in text
    assert "9 500 kg" in text and "48 kg antenna" in text
    assert f"{wind_force_n(7.0, prof):.1f} N at 7 m/s" in text
    layout = json.loads(res.report_json.read_text())["figure_layout"]
    assert {k: v for k, v in layout.items() if v} == {}
