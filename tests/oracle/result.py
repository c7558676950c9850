"""Simulation results: the time series and the step metrics."""

from __future__ import annotations

import csv
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from vsatctl.errors import ConfigError, is_number
from vsatctl.sim.run.scenario import Scenario

SERIES = (
    "time_s",
    "desired_bits",
    "position_bits",
    "elevation_deg",
    "error_bits",
    "accumulated_error_bits",
    "u_calculated_bits",
    "u_applied_bits",
    "velocity_bits_s",
    "feedhorn_deflection_mm",
)


@dataclass(frozen=True)
class StepMetrics:
    """Step characteristics of one move (NaN = not reached)."""

    overshoot_pct: float
    rise_time_s: float
    settling_time_s: float
    steady_state_error_bits: float
    final_bits: float
    peak_u_bits: float
    peak_u_applied_bits: float
    saturated_s: float
    residual_oscillation_bits: float
    residual_deflection_mm: float
    settling_band_pct: float
    stalled_at_s: float
    settled: bool = True
    final_error_bits: float = math.nan
    final_error_deg: float = math.nan
    overshoot_deg: float = math.nan
    settling_abs_s: float = math.nan
    peak_speed_bits_s: float = math.nan
    end_stop_s: float = 0.0
    feedhorn_residual_mm: float = math.nan
    feedhorn_residual_deg: float = math.nan
    inhibit_s: float = math.nan
    settling_band_deg: float = math.nan

    def to_dict(self) -> dict:
        return asdict(self)


def step_metrics(
    t,
    y,
    start,
    target,
    u_calc,
    u_applied,
    deflection_mm,
    *,
    u_max: float,
    dt_s: float,
    band_pct: float = 2.0,
    rise_limits=(0.1, 0.9),
    stalled_at_s: float = math.nan,
    residual_window_s: float = 2.0,
    velocity_bits_s=None,
    stroke_m=None,
    stroke_limits=(0.0, math.inf),
    saturation: bool = True,
    band_deg: float = 0.1,
    deg_per_bit: float = math.nan,
    fh_deg_per_mm: float = math.nan,
    fh_mm_per_mm: float = math.nan,
    plan_end_s: float = 0.0,
    crank_deg=None,
    inhibit_abs_bits: float = math.inf,
) -> StepMetrics:
    """Overshoot, 10-90 % rise, settling within ``band_pct`` of the move, steady-state error,
    peak inputs, time in saturation, and the residual oscillation: the peak-to-peak position
    (and the largest feedhorn deflection) over the last ``residual_window_s`` of the run.

    ``band_pct`` and ``rise_limits`` are arguments, not constants (DESIGN: step metrics)."""
    if not (is_number(band_pct) and 0 < band_pct <= 50):
        raise ConfigError(f"band_pct must be within 0..50 % (exclusive of 0), got {band_pct!r}")
    lo_hi = tuple(rise_limits)
    if not (len(lo_hi) == 2 and all(is_number(v) for v in lo_hi) and 0 <= lo_hi[0] < lo_hi[1] <= 1):
        raise ConfigError(f"rise_limits must be LO < HI within 0..1, got {rise_limits!r}")
    t, y = np.asarray(t), np.asarray(y)
    move = target - start
    final = float(y[-1])
    nan = math.nan
    if move != 0:
        sgn = 1.0 if move > 0 else -1.0
        rel = (y - start) * sgn / abs(move)  # 0 at start, 1 at target
        over = max(0.0, float(np.max(rel)) - 1.0) * 100.0
        peak = start + max(1.0, float(np.max(rel))) * move
        over_deg = abs(crank_deg(peak) - crank_deg(target))
        lo, hi = rise_limits
        i_lo, i_hi = np.argmax(rel >= lo), np.argmax(rel >= hi)
        rise = float(t[i_hi] - t[i_lo]) if rel[i_hi] >= hi and rel[i_lo] >= lo else nan
        band = max(band_pct / 100.0 * abs(move), 0.5)
    else:
        over, rise, band, over_deg = nan, nan, 0.5, nan
    outside = np.abs(y - target) > band
    if outside[-1]:
        settle = nan
    elif not outside.any():
        settle = 0.0
    else:
        last = int(np.flatnonzero(outside)[-1])
        settle = float(t[last + 1])
    band_abs = band_deg / deg_per_bit
    out_abs = np.abs(y - target) > band_abs
    if out_abs[-1]:
        settle_abs = nan
    elif not out_abs.any():
        settle_abs = 0.0
    else:
        settle_abs = float((int(np.flatnonzero(out_abs)[-1]) + 1) * dt_s)
    settled = not outside[-1]
    xs = np.asarray(stroke_m)
    at_stop = (xs <= stroke_limits[0]) | (xs >= stroke_limits[1])
    window = (t >= plan_end_s) & (t <= plan_end_s + residual_window_s)
    fh = float(np.max(np.abs(np.asarray(deflection_mm)[window]))) if window.any() else 0.0
    # residual oscillation: peak-to-peak over the final window (hunting, limit cycles, ringing)
    i0 = int(np.searchsorted(t, t[-1] - residual_window_s))
    resid = float(np.ptp(y[i0:]))
    resid_def = float(np.max(np.abs(np.asarray(deflection_mm)[i0:])))
    u_calc = np.asarray(u_calc)
    return StepMetrics(
        overshoot_pct=over,
        rise_time_s=rise,
        settling_time_s=settle,
        steady_state_error_bits=float(target - final) if settled else nan,
        final_bits=final,
        peak_u_bits=float(np.max(np.abs(u_calc))),
        peak_u_applied_bits=float(np.max(np.abs(u_applied))),
        saturated_s=float(np.count_nonzero(np.abs(u_calc) > u_max) * dt_s) if saturation else 0.0,
        residual_oscillation_bits=resid,
        residual_deflection_mm=resid_def,
        settling_band_pct=band_pct,
        stalled_at_s=stalled_at_s,
        settled=bool(settled),
        final_error_bits=float(target - final),
        final_error_deg=float(crank_deg(target) - crank_deg(final)),
        overshoot_deg=over_deg,
        settling_abs_s=settle_abs,
        peak_speed_bits_s=float(max(0.0, np.max(np.abs(velocity_bits_s)))),
        end_stop_s=float(np.count_nonzero(at_stop) * dt_s),
        feedhorn_residual_mm=fh * fh_mm_per_mm,
        feedhorn_residual_deg=fh * fh_deg_per_mm,
        # issue 15: periods with |y - target| beyond the transmit-inhibit threshold
        inhibit_s=float(np.count_nonzero(np.abs(y - target) > inhibit_abs_bits) * dt_s),
        settling_band_deg=band_deg,
    )


@dataclass(frozen=True)
class SimResult:
    """Time series (one sample per controller period) and metrics of one simulated move."""

    scenario: Scenario
    time_s: np.ndarray
    desired_bits: np.ndarray
    position_bits: np.ndarray
    elevation_deg: np.ndarray
    error_bits: np.ndarray
    accumulated_error_bits: np.ndarray
    u_calculated_bits: np.ndarray
    u_applied_bits: np.ndarray
    velocity_bits_s: np.ndarray
    feedhorn_deflection_mm: np.ndarray
    metrics: StepMetrics
    profile_name: str = ""

    def recovery_time_s(self, band_bits: float = 1.0) -> float:
        """Time from which |error| stays within ``band_bits`` to the end of the run (0 if it
        never leaves the band, NaN if it is still outside at the end): how long a disturbance
        takes to be rejected."""
        outside = np.flatnonzero(np.abs(self.error_bits) > band_bits)
        if not outside.size:
            return 0.0
        last = int(outside[-1])
        return float(self.time_s[last + 1]) if last + 1 < self.time_s.size else math.nan

    def series(self) -> dict[str, np.ndarray]:
        return {k: getattr(self, k) for k in SERIES}

    def summary(self) -> dict:
        """The metrics plus the move, for tables and ``--json``."""
        s = self.scenario
        return {
            "label": s.label or s.controller.label(),
            "plant": s.plant,
            "start_bits": s.start_bits,
            "target_bits": s.target_bits,
            **self.metrics.to_dict(),
        }

    def write_csv(self, path: str | Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        cols = self.series()
        with path.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(SERIES)
            for row in zip(*(cols[c] for c in SERIES), strict=True):
                w.writerow([f"{v:.6g}" for v in row])
        return path
