"""Simulation results: the time series and the step metrics."""

from __future__ import annotations

import csv
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ...beam import BeamModel
from ...errors import ConfigError, is_number
from ..kernel.schema import RESULT_SERIES, SIGNAL_NAMES, SIGNAL_UNITS
from .scenario import Scenario

#: the time series of a SimResult (and its CSV columns), from the signal schema
SERIES = RESULT_SERIES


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
    # issue 13: physical units, honest ends
    settled: bool = True
    final_error_bits: float = math.nan
    final_error_deg: float = math.nan
    overshoot_deg: float = math.nan
    settling_abs_s: float = math.nan
    peak_speed_bits_s: float = math.nan
    end_stop_s: float = 0.0
    feedhorn_residual_mm: float = math.nan
    feedhorn_residual_deg: float = math.nan
    # issue 15: time with transmission inhibited (|error| > the profile's transmit_inhibit_deg)
    inhibit_s: float = math.nan
    settling_band_deg: float = math.nan
    # issue 24: where the beam points (rigid + feedhorn, plant.body.beam_bits)
    boresight_overshoot_deg: float = math.nan
    boresight_residual_deg: float = math.nan
    boresight_settling_s: float = math.nan
    boresight_final_error_deg: float = math.nan
    # issue 24: the armature current and the winding's heating
    peak_current_a: float = math.nan
    rms_current_a: float = math.nan
    winding_temp_rise_c: float = math.nan

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_kernel(cls, m: dict, band_pct: float, band_deg: float) -> StepMetrics:
        """From the kernel's metric columns (schema.METRICS, floats) and the run's bands."""
        m = dict(m)
        m["settled"] = bool(m["settled"])
        return cls(settling_band_pct=band_pct, settling_band_deg=band_deg, **m)


#: the absolute settling band [deg] where the profile does not set one
DEFAULT_BAND_DEG = 0.1


def check_metric_options(
    band_pct, rise_limits=(0.1, 0.9), residual_window_s=2.0, band_deg=DEFAULT_BAND_DEG
) -> None:
    """The step-metric settings: the settling band [% of the move], the rise-time fractions
    and the window of the residual oscillation [s] (DESIGN: step metrics)."""
    if not (is_number(band_pct) and 0 < band_pct <= 50):
        raise ConfigError(f"band_pct must be within 0..50 % (exclusive of 0), got {band_pct!r}")
    try:
        lo_hi = tuple(rise_limits)
    except TypeError:
        lo_hi = ()
    if not (len(lo_hi) == 2 and all(is_number(v) for v in lo_hi) and 0 <= lo_hi[0] < lo_hi[1] <= 1):
        raise ConfigError(f"rise_limits must be LO < HI within 0..1, got {rise_limits!r}")
    w = residual_window_s
    if not (is_number(w) and 0 <= w <= 3600):
        raise ConfigError(f"residual_window_s must be within 0..3600 s, got {w!r}")
    if not (is_number(band_deg) and 0 < band_deg <= 10):
        raise ConfigError(f"band_deg must be within 0..10 deg (exclusive of 0), got {band_deg!r}")


def boresight_error_deg(linkage, target_bits: float, beam_bits) -> np.ndarray:
    """The boresight error [deg] of the beam at ``beam_bits`` (:func:`plant.body.beam_bits`)
    for the target ``target_bits`` [BITS]: elevation(target) - elevation(beam), both by the
    forward kinematics (strokes clipped to the mechanical range); positive: the beam below
    the target."""
    lk = linkage
    lo, hi = lk.mechanical_stroke_range_m
    bpm = lk.units.bits_per_m
    strokes = np.clip(np.append(np.asarray(beam_bits, float), target_bits) / bpm, lo, hi)
    el = np.asarray(lk.elevation_deg(strokes, limits="mechanical"), float)
    return el[-1] - el[:-1]


def _ok(x) -> bool:
    return isinstance(x, int | float) and math.isfinite(x)


def _g(x: float) -> str:
    return f"{x:g}"


@dataclass(frozen=True)
class SimResult:
    """Time series (one sample per controller period) and step metrics of one simulated move.

    Made by :meth:`Simulator.run`; every series is an array of the same length.

    Parameters
    ----------
    scenario : Scenario
        The move simulated.
    time_s : ndarray
        Time of each period [s].
    desired_bits : ndarray
        Set point from the trajectory (or the target) [BITS].
    position_bits : ndarray
        Potentiometer reading the controller used [BITS].
    elevation_deg : ndarray
        Elevation (forward kinematics of the stroke) [deg].
    error_bits : ndarray
        desired - position [BITS].
    accumulated_error_bits : ndarray
        Integrator state after the period [BITS].
    u_calculated_bits : ndarray
        Controller output [bits] (before saturation).
    u_applied_bits : ndarray
        PWM input applied to the drive [bits] (+-255 when saturated).
    velocity_bits_s : ndarray
        Stroke velocity at the start of the period [BITS/s].
    feedhorn_deflection_mm : ndarray
        Feedhorn deflection at the end of the period [mm].
    metrics : StepMetrics
        The step metrics (NaN: not reached): overshoot [% and deg], rise and settling times
        [s], final errors [BITS and deg], peak outputs [bits] and more.
    profile_name : str, optional
        The profile's name.
    stroke_m : ndarray, optional
        Stroke at the start of the period [m].
    time_optimal_s : float, optional
        The time-optimal bound of the move, rest to rest [s] (:mod:`vsatctl.sim.run.bound`,
        on the scenario's own plant; NaN: not computed).
    time_optimal_band_s : float, optional
        The bound into the absolute band and staying there [s] (``time_ratio``'s
        denominator).
    beam_bits : ndarray, optional
        Where the beam points at the end of the period [BITS]: stroke + feedhorn deflection,
        as the reading of a rigid dish pointing there (:func:`vsatctl.plant.body.beam_bits`).
    boresight_error_deg : ndarray, optional
        The boresight error [deg]: the target's elevation minus the beam's (rigid error +
        feedhorn deflection; positive: the beam below the target).
    current_a : ndarray, optional
        The armature current [A]: (Kamp u - KM v) / Rm under the current limit.
    beam : BeamModel, optional
        The dish's beam (the profile's ``[specs]``): the pointing losses in dB of
        :meth:`summary`.
    """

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
    stroke_m: np.ndarray | None = None
    #: the time-optimal bounds of the move (sim.run.bound; NaN: not computed)
    time_optimal_s: float = math.nan
    time_optimal_band_s: float = math.nan
    beam_bits: np.ndarray | None = None
    boresight_error_deg: np.ndarray | None = None
    current_a: np.ndarray | None = None
    beam: BeamModel | None = None

    def __repr__(self) -> str:
        sc, m = self.scenario, self.metrics
        label = sc.label or sc.loop_label()
        band = f"+-{_g(m.settling_band_pct)} %"
        if m.settled and _ok(m.settling_time_s):
            settle = f"settled {m.settling_time_s:.2f} s ({band})"
            if _ok(m.settling_abs_s):
                settle += f", {m.settling_abs_s:.2f} s (+-{_g(m.settling_band_deg)} deg)"
        else:
            settle = f"not settled ({band})"
        os_ = f"OS {m.overshoot_pct:.2f} %" if _ok(m.overshoot_pct) else "OS n/a"
        if _ok(m.overshoot_deg):
            os_ += f" ({m.overshoot_deg:.3f} deg)"
        err = f"{m.final_error_bits:+.0f} BITS" if _ok(m.final_error_bits) else "n/a"
        if _ok(m.final_error_deg):
            err += f" ({m.final_error_deg:+.3f} deg)"
        return (
            f"<SimResult {label} | {sc.plant} {_g(sc.start_bits)}->{_g(sc.target_bits)} BITS, "
            f"{sc.duration_s:g} s: {settle}, {os_}, final error {err}, "
            f"peak u {m.peak_u_bits:.0f} bits>"
        )

    @classmethod
    def from_signals(
        cls, scenario: Scenario, sig: np.ndarray, metrics: StepMetrics, linkage
    ) -> SimResult:
        """A result from the kernel's signals; the elevation is the forward kinematics of the
        stroke (clipped to the mechanical range).

        Parameters
        ----------
        scenario : Scenario
            The move.
        sig : ndarray
            The signals, rows of ``vsatctl.sim.kernel.schema.SIGNALS`` x samples.
        metrics : StepMetrics
            The step metrics of the run.
        linkage : ElevationLinkage
            The profile's linkage.

        Returns
        -------
        SimResult
        """
        s = {name: sig[j] for j, name in enumerate(SIGNAL_NAMES)}
        lk = linkage
        el = lk.elevation_deg(
            np.clip(s["stroke_m"], *lk.mechanical_stroke_range_m), limits="mechanical"
        )
        derived = ("elevation_deg", "boresight_error_deg")
        cols = {k: np.array(s[k]) for k in RESULT_SERIES if k not in derived}
        return cls(
            scenario=scenario,
            elevation_deg=np.asarray(el, float),
            boresight_error_deg=boresight_error_deg(lk, scenario.target_bits, s["beam_bits"]),
            beam=BeamModel.from_profile(lk.profile),
            metrics=metrics,
            profile_name=lk.profile.name,
            **cols,
        )

    def recovery_time_s(self, band_bits: float = 1.0) -> float:
        """How long a disturbance takes to be rejected: the time from which |error| stays within
        ``band_bits`` to the end of the run.

        Parameters
        ----------
        band_bits : float, optional
            The band [BITS] (default 1).

        Returns
        -------
        float
            [s]; 0 if the error never leaves the band, NaN if it is still outside at the end.
        """
        outside = np.flatnonzero(np.abs(self.error_bits) > band_bits)
        if not outside.size:
            return 0.0
        last = int(outside[-1])
        return float(self.time_s[last + 1]) if last + 1 < self.time_s.size else math.nan

    def series(self) -> dict[str, np.ndarray]:
        """The time series by name (``SERIES`` order; ``stroke_m`` only when present).

        Returns
        -------
        dict of str to ndarray
        """
        return {k: getattr(self, k) for k in SERIES if getattr(self, k) is not None}

    def to_dict(self) -> dict:
        """JSON-ready: the scenario, the metrics (NaN: null), the unit of every series and every
        series as a list.

        Returns
        -------
        dict
        """
        m = {k: (None if isinstance(v, float) and v != v else v)
             for k, v in self.metrics.to_dict().items()}  # fmt: skip
        return {
            "scenario": self.scenario.to_dict(),
            "profile": self.profile_name,
            "metrics": m,
            "units": {k: SIGNAL_UNITS[k] for k in self.series()},
            "series": {k: v.tolist() for k, v in self.series().items()},
        }

    def summary(self) -> dict:
        """The metrics plus the move, for tables and ``--json``: label, plant, start and target
        [BITS], every :class:`StepMetrics` field, the boresight figures' losses
        ``boresight_overshoot_db`` and ``boresight_residual_db`` [dB], ``time_optimal_s`` [s],
        ``time_optimal_band_s`` [s] and ``time_ratio`` (``settling_abs_s`` over the bound to the
        band; NaN: not settled, or no bound).

        Returns
        -------
        dict
        """
        s = self.scenario
        return {
            "label": s.label or s.loop_label(),
            "plant": s.plant,
            "start_bits": s.start_bits,
            "target_bits": s.target_bits,
            **self.metrics.to_dict(),
            **self._losses(),
            **self._time_optimal(),
        }

    def _losses(self) -> dict:
        """The boresight figures' pointing losses [dB] (Tx, the narrowest beam; NaN: no beam
        model, or the figure not reached)."""
        m = self.metrics
        figures = {
            "boresight_overshoot_db": m.boresight_overshoot_deg,
            "boresight_residual_db": m.boresight_residual_deg,
        }
        if self.beam is None:
            return dict.fromkeys(figures, math.nan)
        return {k: float(self.beam.loss_db(v)) for k, v in figures.items()}

    def _time_optimal(self) -> dict:
        """``time_optimal_s`` (rest to rest), ``time_optimal_band_s`` (into the absolute band,
        ``--band-deg``) and ``time_ratio``: the settling time to that band
        (``settling_abs_s``) over the bound to it (NaN: not settled, or no bound; a move
        that starts in the band has a bound of 0 and no ratio)."""
        bound = self.time_optimal_band_s
        settle = self.metrics.settling_abs_s
        ratio = settle / bound if bound > 0 and settle == settle else math.nan
        return {
            "time_optimal_s": self.time_optimal_s,
            "time_optimal_band_s": bound,
            "time_ratio": ratio,
        }

    def write_csv(self, path: str | Path) -> Path:
        """Write the time series as CSV (one column per series, 6 significant digits); the
        parent directories are created.

        Parameters
        ----------
        path : str or Path
            The file.

        Returns
        -------
        Path
            The file written.
        """
        from ...fileio import atomic_output

        path = Path(path)
        cols = self.series()
        with atomic_output(path, newline="") as fh:
            w = csv.writer(fh)
            w.writerow(list(cols))
            for row in zip(*cols.values(), strict=True):
                w.writerow([f"{v:.6g}" for v in row])
        return path
