"""Issue 12, deliverable 2: one declarative signal schema behind the kernel, SimResult, the CSV,
the daemon's state and the typed batch and Monte-Carlo results."""

import csv
import json

import numpy as np

from vsatctl.server.positioner import PositionerState
from vsatctl.sim import Scenario, Simulator
from vsatctl.sim.kernel.schema import (
    LOG_NAMES,
    METRIC_NAMES,
    PARAMS,
    SIG,
    SIGNALS,
    STATE,
    P,
    S,
)
from vsatctl.sim.montecarlo.sweep import FailureSummary, MetricSummary, run_montecarlo
from vsatctl.sim.run.result import SERIES, StepMetrics


def test_the_indices_are_generated_from_the_tables():
    for enum, table in ((P, PARAMS), (S, STATE), (SIG, SIGNALS)):
        assert [m.value for m in enum] == list(range(len(table)))
        assert [m.name.lower() for m in enum] == [c.name for c in table]
    names = [c.name for c in PARAMS]
    assert len(set(names)) == len(names)
    assert METRIC_NAMES == tuple(
        f for f in StepMetrics.__dataclass_fields__
        if f not in ("settling_band_pct", "settling_band_deg")
    )


def test_simresult_series_csv_and_to_dict_follow_the_schema(tmp_path):
    sim = Simulator()
    r = sim.run(Scenario(1000, 1100, duration_s=0.5))
    assert "stroke_m" in SERIES and r.stroke_m.size == r.time_s.size
    assert r.stroke_m[0] == 1000 / sim.linkage.units.bits_per_m  # starts at rest at the start
    el = sim.linkage.elevation_deg(r.stroke_m, limits="mechanical")
    np.testing.assert_array_equal(el, r.elevation_deg)  # the elevation is the stroke's
    path = r.write_csv(tmp_path / "r.csv")
    with path.open() as fh:
        header = next(csv.reader(fh))
    assert header == list(SERIES)
    d = r.to_dict()
    json.dumps(d, allow_nan=False)
    assert set(d["series"]) == set(SERIES) and d["units"]["stroke_m"] == "m"


def test_the_daemon_state_has_every_loop_signal_under_its_log_name():
    fields = set(PositionerState.__dataclass_fields__)
    assert {LOG_NAMES[c.name] for c in SIGNALS} <= fields
    assert "u_bits" in fields and "u_applied_bits" not in fields  # SPEC 1: u_bits in logs


def test_monte_carlo_summary_and_failures_are_typed_and_serialise():
    r = run_montecarlo(64, seed=3)
    s = r.summary["overshoot_pct"]
    assert isinstance(s, MetricSummary) and s["p50"] == s.p50
    assert isinstance(r.failures, FailureSummary) and r.failures["count"] == r.failures.count
    d = r.to_dict()
    assert d["summary"]["overshoot_pct"] == s.to_dict() and d["failures"]["rate"] == r.failures.rate
