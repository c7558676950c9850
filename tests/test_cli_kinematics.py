"""`vsatctl kinematics table`: piped output keeps every number whole; `--csv -` writes stdout."""

import csv
import io
import os
import subprocess
import sys

from vsatctl.cli.common import fmt
from vsatctl.kinematics import ElevationLinkage, sweep

COLS = (
    "elevation_deg",
    "stroke_m",
    "bits",
    "crank_deg",
    "coupler_deg",
    "transmission_deg",
    "crank_rate_deg_s",
    "endpoint_speed_m_s",
    "in_range",
)


def _run(*args, columns="80"):
    env = {**os.environ, "COLUMNS": columns}
    return subprocess.run(
        [sys.executable, "-m", "vsatctl", "kinematics", "table", *args],
        capture_output=True,
        text=True,
        check=True,
        env=env,
    ).stdout


def test_piped_table_shows_every_value_whole():
    out = _run()  # stdout is a pipe, as in `vsatctl kinematics table | cat`
    assert "…" not in out
    body = [ln for ln in out.splitlines() if ln.startswith("│")]
    rows = sweep(ElevationLinkage()).rows()
    assert len(body) == len(rows)
    for line, row in zip(body, rows, strict=True):
        cells = [c.strip() for c in line.strip("│").split("│")]
        assert cells == [fmt(row[c], 5) for c in COLS]


def test_csv_dash_writes_the_table_on_stdout():
    out = _run("--csv", "-", "--step-deg", "5")
    rows = list(csv.DictReader(io.StringIO(out)))
    ref = sweep(ElevationLinkage(), step_deg=5).rows()
    assert len(rows) == len(ref) and float(rows[3]["stroke_m"]) == ref[3]["stroke_m"]
