"""Data for the design figures: root locus, pole-zero maps, Bode, step-response comparisons.

Each function returns a frozen dataclass (``to_dict()``); :mod:`vsatctl.figures.analysis`
draws them.  python-control computes (``root_locus_map``, ``pole_zero_map``,
``frequency_response``, ``step_response``); the breakaway points and asymptotes, which it
does not report, are added here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._lazy import control
from .characteristics import (
    Margins,
    StepCharacteristics,
    margins,
    step_characteristics,
    step_time_grid,
)
from .lti import LoopAnalysis, analyze_loop
from .transfer import _pairs, _quiet, _sorted_roots, format_complex, tf_coefficients


@dataclass(frozen=True)
class RootLocus:
    """Loci of the roots of 1 + k L(s) = 0 for k >= 0; the chosen design is k = 1 (the
    controller's own gains), whose closed-loop poles are ``marked_poles``."""

    label: str
    gains: np.ndarray
    loci: np.ndarray  # complex, (len(gains), n_branches)
    open_loop_poles: np.ndarray
    open_loop_zeros: np.ndarray
    marked_poles: np.ndarray
    breakaway_points: tuple[complex, ...]
    asymptote_centroid: float  # NaN when there are no asymptotes
    asymptote_angles_deg: tuple[float, ...]
    dt_s: float | None = None
    cancelled: tuple[complex, ...] = ()  # exact pole-zero cancellations of C(s) G(s)

    def to_dict(self) -> dict:
        return {
            "label": self.label,
            "cancelled": _pairs(self.cancelled),
            "gains": self.gains.tolist(),
            "loci": [_pairs(row) for row in self.loci],
            "open_loop_poles": _pairs(self.open_loop_poles),
            "open_loop_zeros": _pairs(self.open_loop_zeros),
            "marked_poles": _pairs(self.marked_poles),
            "breakaway_points": _pairs(self.breakaway_points),
            "asymptote_centroid": self.asymptote_centroid,
            "asymptote_angles_deg": list(self.asymptote_angles_deg),
            "dt_s": self.dt_s,
        }


def breakaway_points(open_loop) -> tuple[complex, ...]:
    """Real-axis break-away/break-in points: roots of N' D - N D' = 0 with a positive gain
    k = -D/N (e.g. -10 for the uncompensated 30/(s(s+20)), thesis 4.1)."""
    num, den = tf_coefficients(open_loop)
    cand = np.roots(np.polysub(np.polymul(np.polyder(num), den), np.polymul(num, np.polyder(den))))
    out = []
    for r in cand:
        if abs(r.imag) > 1e-6 * max(1.0, abs(r)):
            continue
        x = r.real
        n = np.polyval(num, x)
        if abs(n) < 1e-12:
            continue
        k = -np.polyval(den, x) / n
        if k > 0:
            out.append(complex(x, 0.0))
    return tuple(sorted(out, key=lambda z: z.real))


def root_locus(open_loop, *, label: str = "", gains=None, cancelled=()) -> RootLocus:
    """Root locus of the loop ``open_loop`` (python-control ``root_locus_map``).

    The default gains span k = 1e-4 ... 1e4 geometrically, so that the chosen design k = 1
    sits mid-locus; pass ``gains`` to override."""
    with _quiet():
        if gains is None:
            gains = [[0.0], np.geomspace(1e-4, 1e4, 600)]
            # the roots move fastest near break-away points: refine the gains around them
            num, den = tf_coefficients(open_loop)
            for b in breakaway_points(open_loop) if open_loop.dt in (None, 0) else ():
                kb = -np.polyval(den, b.real) / np.polyval(num, b.real)
                gains.append(kb * (1.0 + np.linspace(-0.3, 0.3, 121) ** 3))
            gains = np.unique(np.concatenate(gains))
        gains = np.asarray(gains, dtype=float)
        data = control.root_locus_map(open_loop, gains)
        cl = control.feedback(open_loop, 1)
        marked = _sorted_roots(control.poles(cl))
    poles = _sorted_roots(control.poles(open_loop))
    zeros = _sorted_roots(control.zeros(open_loop))
    n_asym = len(poles) - len(zeros)
    centroid = math.nan
    angles: tuple[float, ...] = ()
    if n_asym > 0:
        centroid = float((poles.sum() - zeros.sum()).real / n_asym)
        angles = tuple(180.0 * (2 * q + 1) / n_asym for q in range(n_asym))
    dt = open_loop.dt if open_loop.dt not in (None, 0) else None
    return RootLocus(
        label=label,
        gains=np.asarray(data.gains, dtype=float),
        loci=np.asarray(data.loci, dtype=complex),
        open_loop_poles=poles,
        open_loop_zeros=zeros,
        marked_poles=marked,
        breakaway_points=breakaway_points(open_loop) if dt is None else (),
        asymptote_centroid=centroid,
        asymptote_angles_deg=angles,
        dt_s=dt,
        cancelled=tuple(complex(c) for c in cancelled),
    )


def loop_root_locus(analysis: LoopAnalysis, *, discrete: bool = False) -> RootLocus:
    """Root locus of an analysed loop (its continuous loop, or its sampled loop)."""
    if discrete:
        if analysis.discrete is None:
            raise ValueError("the analysis has no discrete loop")
        d = analysis.discrete
        label = (
            f"{analysis.controller.label} on {analysis.plant.label}, T={d.dt_s:g} s "
            f"({d.spec.plant_method} plant, {d.spec.controller_method} controller)"
        )
        return root_locus(d.open_loop, label=label)
    return root_locus(
        analysis.open_loop,
        label=f"{analysis.controller.label} on {analysis.plant.label}",
        cancelled=analysis.cancelled_poles,
    )


@dataclass(frozen=True)
class PoleZeroMap:
    """Poles and zeros of one system (python-control ``pole_zero_map``), s- or z-plane."""

    label: str
    poles: np.ndarray
    zeros: np.ndarray
    dt_s: float | None = None

    @property
    def plane(self) -> str:
        return "s" if self.dt_s is None else "z"

    def to_dict(self) -> dict:
        return {
            "label": self.label,
            "plane": self.plane,
            "poles": _pairs(self.poles),
            "zeros": _pairs(self.zeros),
            "dt_s": self.dt_s,
        }


def pole_zero_map(sys, label: str = "") -> PoleZeroMap:
    with _quiet():
        d = control.pole_zero_map(sys)
    dt = sys.dt if sys.dt not in (None, 0) else None
    return PoleZeroMap(label, _sorted_roots(d.poles), _sorted_roots(d.zeros), dt)


@dataclass(frozen=True)
class BodeData:
    """Open-loop frequency response with its margins."""

    label: str
    omega_rad_s: np.ndarray
    magnitude: np.ndarray
    phase_deg: np.ndarray
    margins: Margins
    dt_s: float | None = None

    @property
    def magnitude_db(self) -> np.ndarray:
        return 20 * np.log10(np.maximum(self.magnitude, 1e-300))

    def to_dict(self) -> dict:
        return {
            "label": self.label,
            "omega_rad_s": self.omega_rad_s.tolist(),
            "magnitude": self.magnitude.tolist(),
            "magnitude_db": self.magnitude_db.tolist(),
            "phase_deg": self.phase_deg.tolist(),
            "margins": self.margins.to_dict(),
            "dt_s": self.dt_s,
        }


def _default_omega(sys, n: int = 2000) -> np.ndarray:
    with _quiet():
        roots = np.concatenate([control.poles(sys), control.zeros(sys)])
    mags = np.abs(roots[np.abs(roots) > 1e-9]) if roots.size else np.array([1.0])
    dt = sys.dt if sys.dt not in (None, 0) else None
    if dt is not None:
        mags = np.abs(np.log(roots[np.abs(roots) > 1e-9].astype(complex))) / dt
        mags = mags[mags > 1e-9] if mags.size else np.array([1.0])
    lo = 10 ** (math.floor(math.log10(max(mags.min(), 1e-6))) - 1) if mags.size else 0.1
    hi = 10 ** (math.ceil(math.log10(max(mags.max(), 1e-6))) + 1) if mags.size else 100.0
    if dt is not None:
        hi = min(hi, math.pi / dt)
    return np.geomspace(lo, hi, n)


def bode_data(sys, *, label: str = "", omega=None) -> BodeData:
    """Magnitude and unwrapped phase of ``sys`` (python-control ``frequency_response``)."""
    w = _default_omega(sys) if omega is None else np.asarray(omega, dtype=float)
    with _quiet():
        r = control.frequency_response(sys, w)
    mag = np.asarray(r.magnitude, dtype=float).ravel()
    ph = np.degrees(np.unwrap(np.asarray(r.phase, dtype=float).ravel()))
    dt = sys.dt if sys.dt not in (None, 0) else None
    return BodeData(label, np.asarray(r.omega, dtype=float).ravel(), mag, ph, margins(sys), dt)


@dataclass(frozen=True)
class StepComparison:
    """Closed-loop unit-step responses of several designs on one time grid."""

    title: str
    time_s: np.ndarray
    labels: tuple[str, ...]
    responses: tuple[np.ndarray, ...]
    characteristics: tuple[StepCharacteristics, ...]

    def to_dict(self) -> dict:
        return {
            "title": self.title,
            "time_s": self.time_s.tolist(),
            "responses": [
                {"label": lb, "output": y.tolist(), "step": c.to_dict()}
                for lb, y, c in zip(self.labels, self.responses, self.characteristics, strict=True)
            ],
        }


def step_comparison(
    loops: list[Any],
    *,
    title: str = "Step response",
    labels: list[str] | None = None,
    t_final_s: float | None = None,
    n_points: int = 4001,
    **analyze_kw,
) -> StepComparison:
    """Step responses of several closed loops: each item is a :class:`LoopAnalysis`, a
    closed-loop transfer function, or a ``(plant, controller)`` pair for :func:`analyze_loop`."""
    systems, names = [], []
    for i, item in enumerate(loops):
        if isinstance(item, LoopAnalysis):
            systems.append(item.closed_loop)
            names.append(item.controller.label)
        elif isinstance(item, tuple) and len(item) == 2:
            a = analyze_loop(item[0], item[1], **analyze_kw)
            systems.append(a.closed_loop)
            names.append(a.controller.label)
        else:
            systems.append(item)
            names.append(f"loop {i + 1}")
    if labels is not None:
        names = list(labels)
    if t_final_s is None:
        t_final_s = max(float(step_time_grid(s, None, 2)[-1]) for s in systems)
        t_final_s = min(t_final_s, 60.0)
    t = np.linspace(0.0, t_final_s, n_points)
    ys, chars = [], []
    with _quiet():
        for s in systems:
            ys.append(np.squeeze(control.step_response(s, t).outputs))
            chars.append(step_characteristics(s))
    return StepComparison(title, t, tuple(names), tuple(ys), tuple(chars))


def pole_label(z: complex, digits: int = 3) -> str:
    """'-3.56 ± j6.75' (the thesis's way of writing a pair)."""
    return format_complex(complex(z), digits)
