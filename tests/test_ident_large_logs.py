"""The large-log paths of identification (issue 18): the streaming reader against a csv-module
oracle, and each shortcut for long records (bin means, averaged segments, cut decays) against
the plain computation on the same data."""

from __future__ import annotations

import csv
import io

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vsatctl import load_profile
from vsatctl.errors import DataError
from vsatctl.ident import io as lio
from vsatctl.ident import modal, plausibility, spectrum, step, step_lsq, synthetic
from vsatctl.ident.io import read_log, write_log


def _oracle(text: str, columns):
    """The reference reading: Python's csv module, comments and blank lines skipped."""
    rows = []
    for ln, fields in enumerate(csv.reader(io.StringIO(text)), start=1):
        if not fields or all(f.strip() == "" for f in fields) or fields[0].startswith("#"):
            continue
        rows.append((ln, fields))
    header = rows[0][1]
    data = rows[1:]
    cols = {c: np.array([float(f[header.index(c)]) for _, f in data]) for c in columns}
    return cols, [ln for ln, _ in data]


line_kind = st.sampled_from(["row", "row", "row", "row", "comment", "blank"])


@settings(max_examples=40, deadline=None)
@given(
    kinds=st.lists(line_kind, min_size=12, max_size=60),
    values=st.lists(
        st.floats(-1e9, 1e9, allow_nan=False, allow_infinity=False), min_size=60, max_size=60
    ),
    trailing_newline=st.booleans(),
)
def test_the_streaming_reader_equals_the_csv_oracle(
    tmp_path_factory, kinds, values, trailing_newline
):
    lines, t = ["# a log", "time_s,x,note"], 0.0
    k = 0
    for kind in kinds:
        if kind == "row":
            t += 0.01
            lines.append(f"{t:.2f},{values[k % len(values)]!r},n{k}")
            k += 1
        elif kind == "comment":
            lines.append("# note, with, commas")
        else:
            lines.append("")
    if k < 10:
        return
    text = "\n".join(lines) + ("\n" if trailing_newline else "")
    p = tmp_path_factory.mktemp("h") / "h.csv"
    p.write_text(text)
    log = read_log(p, ["x"])
    ref, ref_lines = _oracle(text, ["time_s", "x"])
    np.testing.assert_array_equal(log.time_s, ref["time_s"])
    np.testing.assert_array_equal(log["x"], ref["x"])
    assert [log.line(i) for i in range(len(log))] == ref_lines


def test_progress_reports_the_bytes_read(tmp_path):
    p = write_log(tmp_path / "s.csv", synthetic.openloop_step_log(noise_bits=0.5))
    seen = []
    read_log(p, ["position_bits"], progress=lambda done, total: seen.append((done, total)))
    assert seen and seen[-1][0] == seen[-1][1] == p.stat().st_size


def test_time_scale_converts_a_millisecond_column(tmp_path):
    p = tmp_path / "ms.csv"
    p.write_text("t_ms,x\n" + "\n".join(f"{i * 10},{i}" for i in range(20)) + "\n")
    log = read_log(p, ["x"], time_col="t_ms", time_scale=1e-3)
    assert log.dt_s == pytest.approx(0.01)


def test_binned_fit_equals_the_full_fit(monkeypatch):
    """The bin means keep the fit (bias y'' w^2 / 24, SPEC-sized step: far below 1e-3)."""
    log = synthetic.openloop_step_log(dt_s=1e-4, duration_s=6.0, noise_bits=0.5, seed=5)
    s = step.step_from_log(log)
    prof = load_profile()
    binned = step.fit_lsq([s], prof)  # 60 000 samples -> 20 000 bin means
    monkeypatch.setattr(step_lsq, "FIT_MAX_SAMPLES", 10**7)
    full = step.fit_lsq([s], prof)
    assert binned.c == pytest.approx(full.c, rel=2e-4)
    assert binned.a == pytest.approx(full.a, rel=2e-3)
    # the interval is that of every sample, not of the bins
    w_b = binned.a_ci95[1] - binned.a_ci95[0]
    w_f = full.a_ci95[1] - full.a_ci95[0]
    assert w_b == pytest.approx(w_f, rel=0.2)
    assert binned.mse_bits2 == pytest.approx(full.mse_bits2, rel=1e-3)
    assert binned.n_samples == full.n_samples


def test_bin_means_keep_pre_step_and_response_apart():
    log = synthetic.openloop_step_log(dt_s=1e-3, noise_bits=0.0, quantize=False)
    s = step.step_from_log(log)
    tau, y, n = step_lsq._bin_step(s, 100)
    assert tau.size <= 2 * 100 + 2 and n.sum() == s.tau_s.size
    assert np.all(np.diff(tau) > 0)
    assert not np.any((tau < 0) & (y != s.y0_bits))  # pre-step bins hold y(0) only


def test_averaged_segments_keep_a_sinusoid_amplitude(monkeypatch):
    fs, n = 200.0, 40_000
    t = np.arange(n) / fs
    x = 0.7 * np.sin(2 * np.pi * 13.0 * t) + np.random.default_rng(1).normal(0, 0.05, n)
    single = spectrum.analyse_spectrum(t, x, n_peaks=1)
    monkeypatch.setattr(spectrum, "SEGMENT_SAMPLES", 4096)
    seg = spectrum.analyse_spectrum(t, x, n_peaks=1)
    assert seg.resolution_hz == pytest.approx(fs / 4096)
    assert seg.peaks_hz[0] == pytest.approx(13.0, abs=seg.resolution_hz / 4)
    assert seg.peak_amplitudes[0] == pytest.approx(0.7, rel=0.02)
    assert single.peak_amplitudes[0] == pytest.approx(0.7, rel=0.02)


def test_a_long_decay_is_cut_at_the_noise_and_gives_the_same_mode(monkeypatch):
    log = synthetic.free_vibration_log(wd_rad_s=16.0, zeta=0.0133, duration_s=300.0, dt_s=2e-3)
    full = modal.identify_mode(log.time_s, log["accel"])
    monkeypatch.setattr(modal, "MODE_MAX_SAMPLES", 20_000)
    cut = modal.identify_mode(log.time_s, log["accel"])
    lo, hi = full.fit.wd_ci95
    assert lo - 1e-3 <= cut.wd_rad_s <= hi + 1e-3
    assert cut.zeta == pytest.approx(full.zeta, rel=0.05)
    assert cut.wd_rad_s == pytest.approx(16.0, rel=1e-3)


def test_a_millisecond_step_is_implausible_and_the_scale_is_suggested():
    prof = load_profile()
    log = synthetic.openloop_step_log(noise_bits=0.5, seed=2)
    ms = lio.LogData("ms.csv", log.time_s * 1000, dict(log.columns))
    res = step.identify_openloop([step.step_from_log(ms)], prof)
    assert plausibility.plausibility_problems(res, prof)
    assert plausibility.suggested_time_scale(res, prof) == pytest.approx(1e-3)
    with pytest.raises(DataError, match=r"try --time-scale 0.001"):
        plausibility.check_plausible(res, prof, "ms.csv")
    good = step.identify_openloop([step.step_from_log(log)], prof)
    assert plausibility.plausibility_problems(good, prof) == []
    plausibility.check_plausible(good, prof)


def test_a_bad_cell_deep_in_a_long_log_is_named_by_its_line(tmp_path):
    """The fast reader stops in the block with the bad cell; the line-by-line pass starts
    there (not at the top), and comments before it keep the line numbers exact."""
    n = 300_000
    body = "\n".join(f"{i * 1e-3:.3f},{i % 7}" for i in range(n))
    text = "# a long log\ntime_s,x\n# a note\n" + body + "\n299.9995,oops\n"
    p = tmp_path / "long.csv"
    p.write_text(text)
    with pytest.raises(DataError, match=rf"line {n + 4}, column 'x': 'oops' is not a number"):
        read_log(p, ["x"])
