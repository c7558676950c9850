"""The public results print in one line a servo engineer can read: what was run, the move
[BITS], the settling, the overshoot and the peak output, each with its unit (issue 28 item
6); a dataclass's default repr of every series ran to thousands of characters."""

from __future__ import annotations

import re

import pytest

import vsatctl
from vsatctl.sim.run.batch import BatchResult

MAX_REPR = 360  # a Monte-Carlo sweep names its whole loop (~180 characters with its speed cap)


def _short(text: str) -> str:
    assert len(text) <= MAX_REPR, f"{len(text)} characters: {text}"
    assert text.startswith("<") and text.endswith(">") and "\n" not in text
    assert "array(" not in text and "np.float64" not in text
    return text


def _thesis(start, target, **kw):
    loop = vsatctl.resolve_loop(vsatctl.load_profile(), "thesis")
    return vsatctl.Scenario.from_loop(loop, start_bits=start, target_bits=target, **kw)


@pytest.fixture(scope="module")
def tuned():
    return vsatctl.simulate(_thesis(1000, 4000, duration_s=12))


def test_sim_result_repr(tuned):
    text = _short(repr(tuned))
    assert text.startswith("<SimResult PI Kp=2.4 Ki=5, trapezoid V 350 BITS/s")
    assert "actuator 1000->4000 BITS, 12 s" in text
    m = tuned.metrics
    assert f"settled {m.settling_time_s:.2f} s (+-2 %)" in text
    assert f"{m.settling_abs_s:.2f} s (+-0.1 deg)" in text
    assert f"OS {m.overshoot_pct:.2f} %" in text
    assert f"peak u {m.peak_u_bits:.0f} bits" in text
    assert re.search(r"final error [+-]\d+ BITS \([+-]\d\.\d{3} deg\)", text)


def test_sim_result_repr_unsettled():
    res = vsatctl.simulate(_thesis(1000, 4000, duration_s=1, label="short"))
    text = _short(repr(res))
    assert text.startswith("<SimResult short | actuator 1000->4000 BITS, 1 s: not settled")


def test_batch_result_repr(tuned):
    sc = [_thesis(1000, 4000, duration_s=12), _thesis(4000, 3000)]
    res = vsatctl.simulate_batch(sc, workers=1)
    assert isinstance(res, BatchResult)
    text = _short(repr(res))
    assert text.startswith("<BatchResult 2 scenarios, T 0.01 s")
    assert "2 settled (+-2 %)" in text and "metrics only" in text


def test_montecarlo_result_repr():
    res = vsatctl.run_montecarlo(4, workers=1)
    text = _short(repr(res))
    assert text.startswith("<MonteCarloResult 4 runs (seed 0) PI Kp=16")
    assert re.search(r"\d+ failed \(\d+\.\d %\)", text)
    assert "p95 OS" in text and "deg" in text and "settling (+-0.05 deg)" in text


def test_loop_analysis_repr():
    text = _short(repr(vsatctl.analyze_loop("actuator", "pi")))
    assert text.startswith("<LoopAnalysis actuator + PI Kp=2.4 Ki=5: stable, 3 poles, type 2")
    assert re.search(r"PM \d+\.\d deg", text) and re.search(r"settling \S+ s \(\+-2 %\)", text)


def test_kinematics_sweep_repr():
    sw = vsatctl.sweep(vsatctl.ElevationLinkage(), step_deg=5)
    text = _short(repr(sw))
    assert text.startswith(f"<KinematicsSweep {sw.elevation_deg.size} rows: elevation")
    assert " deg, stroke " in text and " m, transmission " in text


def test_thesis_table_repr():
    table = vsatctl.thesis_tables()[0]
    text = _short(repr(table))
    assert text.startswith(f"<ThesisTable {table.key}: ")
    assert f"{table.n_match}/{table.n_cells} cells match" in text
