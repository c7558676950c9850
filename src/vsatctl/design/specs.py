"""Pointing specs in physical units and a vectorised evaluator of moves against them.

A move's pointing error is the elevation of the dish minus the elevation of the target,
e(t) = el(x(t)) - el(x_target) [deg] (through the forward kinematics, so a BIT near 118 deg,
where the linkage's transmission angle is small, counts for about twice as much as one near
20 deg), and its loss in dB follows from the beam model (:mod:`.beam`).  From the series of
many moves at once (rows = moves, NaN after a row's last sample, as ``simulate_batch`` returns
them) :func:`evaluate_series` computes

* ``final_error_deg`` (signed, at the last sample) and ``final_error_db``;
* ``overshoot_deg``: the largest excursion beyond the target in the direction of the move
  (>= 0; for a move of zero length, the largest |e|), and ``overshoot_db``;
* ``time_to_transmit_s``: the first time after which |e| stays below ``transmit_error_deg``
  to the end of the run (0: never above; NaN: still above at the end, "not reached");
* ``inhibit_s``: the total time with |e| above ``transmit_inhibit_deg`` (transmission must be
  inhibited then);
* ``settling_abs_s``: the first time after which |e| stays within +/- ``settling_band_deg``
  (NaN: not reached), and ``settling_after_plan_s``, the same from the end of the planned move;
* ``peak_u_bits`` (largest |calculated input|) and ``windup`` (it exceeds ``windup_u_bits``:
  reported, never a failure);
* ``overshoot_pct`` (the percent rule, available as an optional spec).

and the pass/fail of each spec per move, plus "any spec" (one move fails once, however many
specs it breaks: failure counts are per spec and "any", never summed).
:func:`evaluate_metrics` does what can be done from a batch's step metrics alone (final error
and overshoot); the time-based specs need the series.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace

import numpy as np

from ..beam import BeamModel
from ..errors import ConfigError, is_number
from ..kinematics import ElevationLinkage
from ..profile import Profile, Specs, load_profile

#: the specs always judged, in the order of the failure columns
CORE_SPECS = ("final_error", "overshoot", "time_to_transmit", "settling")
#: optional specs (off unless their limit is given)
OPTIONAL_SPECS = ("overshoot_pct",)
#: specs that need the time series (not judged by :func:`evaluate_metrics`)
SERIES_SPECS = ("time_to_transmit", "settling")

METRIC_UNITS = {
    "final_error_deg": "deg",
    "final_error_db": "dB",
    "overshoot_deg": "deg",
    "overshoot_db": "dB",
    "overshoot_pct": "%",
    "time_to_transmit_s": "s",
    "inhibit_s": "s",
    "settling_abs_s": "s",
    "settling_after_plan_s": "s",
    "peak_u_bits": "bits",
}


#: the ``[specs]`` defaults (those of the built-in profile), the one place they are written
_SPECS = Specs()


@dataclass(frozen=True)
class PhysicalSpecs:
    """The specs a move must meet (defaults: the profile's ``[specs]``, typical of VSAT
    practice).  Limits are in degrees of elevation pointing error; ``max_*`` limits are
    optional (None = off)."""

    final_error_max_deg: float = _SPECS.final_error_max_deg
    overshoot_max_deg: float = _SPECS.overshoot_max_deg
    transmit_error_deg: float = _SPECS.transmit_error_deg
    transmit_inhibit_deg: float = _SPECS.transmit_inhibit_deg
    settling_band_deg: float = _SPECS.settling_band_deg
    windup_u_bits: float = _SPECS.windup_u_bits
    max_time_to_transmit_s: float | None = None
    max_settling_s: float | None = None
    max_overshoot_pct: float | None = None
    beam: BeamModel = field(default_factory=lambda: BeamModel.from_profile())

    def __post_init__(self):
        for f in fields(self):
            if f.name == "beam":
                continue
            v = getattr(self, f.name)
            if v is None and f.name.startswith("max_"):
                continue
            if not (is_number(v) and v > 0):
                raise ConfigError(f"specs: {f.name} must be a number > 0, got {v!r}")
        if not isinstance(self.beam, BeamModel):
            raise ConfigError(f"specs: beam must be a BeamModel, got {type(self.beam).__name__}")

    @classmethod
    def from_profile(cls, profile: Profile | None = None, **overrides) -> PhysicalSpecs:
        """The profile's ``[specs]`` with some fields replaced (unknown names are errors)."""
        p = profile or load_profile()
        s = p.specs
        valid = {f.name for f in fields(cls)}
        unknown = set(overrides) - valid
        if unknown:
            raise ConfigError(
                f"specs: unknown field(s) {', '.join(sorted(unknown))}; valid: "
                f"{', '.join(sorted(valid))}"
            )
        # the limits the profile's [specs] sets (its other keys are the beam model's)
        kw = {f.name: getattr(s, f.name) for f in fields(cls) if f.name in type(s).model_fields}
        kw["beam"] = BeamModel.from_profile(p)
        kw.update(overrides)
        return cls(**kw)

    def replace(self, **changes) -> PhysicalSpecs:
        return replace(self, **changes)

    @property
    def names(self) -> tuple[str, ...]:
        """The specs judged: the core ones and the optional ones that are set."""
        opt = tuple(n for n in OPTIONAL_SPECS if getattr(self, f"max_{n}") is not None)
        return CORE_SPECS + opt

    def describe(self) -> dict[str, str]:
        """When each spec fails, in words (for tables)."""
        b = self.beam
        d = {
            "final_error": f"|final error| > {self.final_error_max_deg:g} deg "
            f"({b.loss_db(self.final_error_max_deg):.2f} dB)",
            "overshoot": f"overshoot > {self.overshoot_max_deg:g} deg "
            f"({b.loss_db(self.overshoot_max_deg):.2f} dB)",
            "time_to_transmit": f"|error| not below {self.transmit_error_deg:g} deg to the end"
            + (
                f" or after {self.max_time_to_transmit_s:g} s"
                if self.max_time_to_transmit_s
                else ""
            ),
            "settling": f"not settled to +/-{self.settling_band_deg:g} deg"
            + (f" or after {self.max_settling_s:g} s" if self.max_settling_s else ""),
        }
        if self.max_overshoot_pct is not None:
            d["overshoot_pct"] = f"overshoot > {self.max_overshoot_pct:g} % of the move"
        return d

    def to_dict(self) -> dict:
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "beam"}
        out["beam"] = self.beam.to_dict()
        return out


@dataclass(frozen=True)
class SpecEvaluation:
    """Per-move metrics (arrays over the moves) and failures (moves x specs, in ``names``
    order).  ``failed`` is "any spec"."""

    metrics: dict[str, np.ndarray]
    fails: np.ndarray
    names: tuple[str, ...]
    windup: np.ndarray

    def __len__(self) -> int:
        return int(self.fails.shape[0])

    @property
    def failed(self) -> np.ndarray:
        return self.fails.any(axis=1)

    def by_spec(self) -> dict[str, int]:
        """Failures per spec and ``any`` (a move that breaks two specs counts once in ``any``)."""
        out = {n: int(np.count_nonzero(self.fails[:, j])) for j, n in enumerate(self.names)}
        out["any"] = int(np.count_nonzero(self.failed))
        return out

    def to_dict(self) -> dict:
        n = len(self)
        return {
            "n": n,
            "failures": {
                "by_spec": self.by_spec(),
                "rate": (self.by_spec()["any"] / n) if n else 0.0,
            },
            "windup": int(np.count_nonzero(self.windup)),
            "metrics": {k: v.tolist() for k, v in self.metrics.items()},
        }


# --- kinematics of the error -----------------------------------------------------------------
def _elevation_deg(linkage: ElevationLinkage, bits: np.ndarray) -> np.ndarray:
    """Elevation of positions in BITS (NaN kept), within the mechanical stroke."""
    bits = np.asarray(bits, dtype=float)
    valid = np.isfinite(bits)
    stroke = linkage.units.bits_to_stroke_m(np.where(valid, bits, 0.0))
    lo, hi = linkage.mechanical_stroke_range_m
    tol = 0.5 / linkage.units.bits_per_m  # half a BIT of rounding at the ends of the stroke
    outside = valid & ((stroke < lo - tol) | (stroke > hi + tol))
    if np.any(outside):
        bad = float(bits[outside].ravel()[0])
        raise ConfigError(
            f"position_bits must lie within the mechanical stroke "
            f"{lo * linkage.units.bits_per_m:.1f}..{hi * linkage.units.bits_per_m:.1f} BITS, "
            f"got {bad:g}"
        )
    el = np.asarray(linkage.elevation_deg(np.clip(stroke, lo, hi), limits="mechanical"))
    return np.where(valid, el, np.nan)


def _rows(name: str, value, n: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ConfigError(f"{name} must be a number or one value per move ({n}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f"{name} must be finite numbers")
    return arr


def _settle_time(outside: np.ndarray, last: np.ndarray, dt_s: float) -> np.ndarray:
    """First time after which ``outside`` stays False to each row's ``last`` sample: 0 if never
    outside, NaN if outside at the last sample."""
    m = outside.shape[1]
    idx = np.where(outside, np.arange(m)[None, :], -1).max(axis=1)
    t = (idx + 1) * dt_s
    t = np.where(idx < 0, 0.0, t)
    return np.where(idx >= last, np.nan, t)


def evaluate_series(
    position_bits,
    start_bits,
    target_bits,
    *,
    dt_s: float,
    specs: PhysicalSpecs | None = None,
    linkage: ElevationLinkage | None = None,
    u_calculated_bits=None,
    plan_end_s=None,
) -> SpecEvaluation:
    """Judge moves from their position series.

    Parameters
    ----------
    position_bits : (moves x samples) or (samples,) position [BITS] sampled every ``dt_s``
        from the command (t = 0); NaN after a row's last sample.  Pass the true position
        (``stroke_m * BITS_PER_M``) to judge the dish, the potentiometer reading to judge what
        the controller saw.
    start_bits, target_bits : per move (or one value for all) [BITS].
    dt_s : sample period [s].
    specs : the specs (default: the built-in profile's ``[specs]``).
    linkage : the kinematics (default: the built-in profile's).
    u_calculated_bits : same shape as ``position_bits``; gives ``peak_u_bits`` and ``windup``.
    plan_end_s : end of the planned move per move [s] (gives ``settling_after_plan_s``).

    Returns
    -------
    SpecEvaluation
    """
    specs = specs or PhysicalSpecs.from_profile()
    linkage = linkage or ElevationLinkage()
    if not (is_number(dt_s) and dt_s > 0):
        raise ConfigError(f"dt_s must be a number > 0, got {dt_s!r}")
    pos = np.asarray(position_bits, dtype=float)
    if pos.ndim == 1:
        pos = pos[None, :]
    if pos.ndim != 2 or pos.shape[1] == 0:
        raise ConfigError(f"position_bits must be (moves x samples), got shape {pos.shape}")
    n, m = pos.shape
    if np.any(np.isinf(pos)):
        raise ConfigError("position_bits must be finite (NaN only after a run's end)")
    valid = ~np.isnan(pos)
    count = valid.sum(axis=1)
    if np.any(count == 0):
        raise ConfigError("every move needs at least one sample of position_bits")
    if np.any(valid[:, 1:] & ~valid[:, :-1]):
        raise ConfigError("position_bits: NaN may only follow a run's last sample")
    start = _rows("start_bits", start_bits, n)
    target = _rows("target_bits", target_bits, n)
    last = count - 1
    el_target = _elevation_deg(linkage, target)
    err = _elevation_deg(linkage, pos) - el_target[:, None]
    abs_err = np.abs(err)
    sgn = np.sign(target - start)
    beyond = np.where(sgn[:, None] == 0, abs_err, sgn[:, None] * err)
    overshoot = np.maximum(0.0, np.nanmax(np.where(valid, beyond, -np.inf), axis=1))
    final = err[np.arange(n), last]
    move = np.abs(target - start)
    with np.errstate(invalid="ignore", divide="ignore"):
        peak_bits = np.nanmax(np.where(valid, sgn[:, None] * (pos - target[:, None]), -np.inf), 1)
        os_pct = np.where(move > 0, np.maximum(0.0, peak_bits) / move * 100.0, np.nan)
    t_tx = _settle_time(valid & (abs_err >= specs.transmit_error_deg), last, dt_s)
    settle = _settle_time(valid & (abs_err > specs.settling_band_deg), last, dt_s)
    inhibit = np.count_nonzero(valid & (abs_err > specs.transmit_inhibit_deg), axis=1) * dt_s
    metrics = {
        "final_error_deg": final,
        "final_error_db": specs.beam.loss_db(final),
        "overshoot_deg": overshoot,
        "overshoot_db": specs.beam.loss_db(overshoot),
        "overshoot_pct": os_pct,
        "time_to_transmit_s": t_tx,
        "inhibit_s": inhibit.astype(float),
        "settling_abs_s": settle,
    }
    if plan_end_s is not None:
        metrics["settling_after_plan_s"] = settle - _rows("plan_end_s", plan_end_s, n)
    windup = np.zeros(n, dtype=bool)
    if u_calculated_bits is not None:
        u = np.asarray(u_calculated_bits, dtype=float)
        if u.ndim == 1:
            u = u[None, :]
        if u.shape != pos.shape:
            raise ConfigError(
                f"u_calculated_bits must have the shape of position_bits {pos.shape}, got {u.shape}"
            )
        peak_u = np.nanmax(np.where(valid, np.abs(u), -np.inf), axis=1)
        metrics["peak_u_bits"] = peak_u
        windup = peak_u > specs.windup_u_bits
    return _judge(metrics, specs, windup, series=True)


def evaluate_metrics(
    metrics: Mapping[str, np.ndarray],
    start_bits,
    target_bits,
    *,
    specs: PhysicalSpecs | None = None,
    linkage: ElevationLinkage | None = None,
) -> SpecEvaluation:
    """Judge moves from a batch's step metrics alone (``overshoot_pct``, ``final_bits`` and
    optionally ``peak_u_bits``, as ``simulate_batch`` and the Monte-Carlo kernel give them):
    final error and overshoot in deg and dB, and the optional percent spec.  The time-based
    specs need the series (:func:`evaluate_series`) and are not judged here."""
    specs = specs or PhysicalSpecs.from_profile()
    linkage = linkage or ElevationLinkage()
    for key in ("overshoot_pct", "final_bits"):
        if key not in metrics:
            raise ConfigError(f"metrics must hold {key!r} (a batch's step metrics)")
    final_bits = np.atleast_1d(np.asarray(metrics["final_bits"], dtype=float))
    n = final_bits.size
    start = _rows("start_bits", start_bits, n)
    target = _rows("target_bits", target_bits, n)
    os_pct = np.atleast_1d(np.asarray(metrics["overshoot_pct"], dtype=float))
    move = target - start
    sgn = np.sign(move)
    os_bits = np.nan_to_num(os_pct, nan=0.0) / 100.0 * np.abs(move)
    el_t = _elevation_deg(linkage, target)
    lo, hi = (s * linkage.units.bits_per_m for s in linkage.mechanical_stroke_range_m)
    peak = np.clip(target + sgn * os_bits, lo, hi)
    overshoot = np.abs(_elevation_deg(linkage, peak) - el_t)
    final = _elevation_deg(linkage, final_bits) - el_t
    out = {
        "final_error_deg": final,
        "final_error_db": specs.beam.loss_db(final),
        "overshoot_deg": overshoot,
        "overshoot_db": specs.beam.loss_db(overshoot),
        "overshoot_pct": os_pct,
    }
    windup = np.zeros(n, dtype=bool)
    if "peak_u_bits" in metrics:
        pu = np.atleast_1d(np.asarray(metrics["peak_u_bits"], dtype=float))
        out["peak_u_bits"] = pu
        windup = pu > specs.windup_u_bits
    return _judge(out, specs, windup, series=False)


def _judge(metrics: dict, specs: PhysicalSpecs, windup: np.ndarray, *, series: bool):
    names = tuple(n for n in specs.names if series or n not in SERIES_SPECS)
    n = metrics["final_error_deg"].size
    fails = np.zeros((n, len(names)), dtype=bool)
    for j, name in enumerate(names):
        if name == "final_error":
            v = np.abs(metrics["final_error_deg"])
            fails[:, j] = ~(v <= specs.final_error_max_deg)
        elif name == "overshoot":
            fails[:, j] = ~(metrics["overshoot_deg"] <= specs.overshoot_max_deg)
        elif name == "time_to_transmit":
            limit = specs.max_time_to_transmit_s or math.inf
            fails[:, j] = ~(metrics["time_to_transmit_s"] <= limit)  # NaN: not reached
        elif name == "settling":
            limit = specs.max_settling_s or math.inf
            fails[:, j] = ~(metrics["settling_abs_s"] <= limit)
        elif name == "overshoot_pct":  # a move of zero length has no percent overshoot
            fails[:, j] = np.nan_to_num(metrics["overshoot_pct"], nan=0.0) > (
                specs.max_overshoot_pct
            )
    return SpecEvaluation(metrics=metrics, fails=fails, names=names, windup=windup)


__all__ = [
    "CORE_SPECS",
    "METRIC_UNITS",
    "OPTIONAL_SPECS",
    "PhysicalSpecs",
    "SpecEvaluation",
    "evaluate_metrics",
    "evaluate_series",
]
