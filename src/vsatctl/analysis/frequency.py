"""Closed-loop frequency analysis of the elevation loop at several elevations (issue 14, item 6).

For every controller kind of :mod:`vsatctl.control.pid` (P, lead, PI, PID, PID-LPF, PI-notch,
notch) and a plant linearised at each elevation, python-control gives the open loop
L = C G (times a Pade approximation of the one-period digital delay), the closed loop
T = L / (1 + L), the sensitivity S = 1 / (1 + L), their peaks Ms, Mt, the -3 dB bandwidth of
T, the gain / phase / delay margins and the Nyquist curve.

The plant at an elevation (``plant="linkage"``, the default): the identified actuator
(mass Jeq, damping Beq = a Jeq, N per bit from c a) carrying the lumped antenna through the
linkage, linearised about rest at the stroke x of that elevation.  In the stroke coordinate
(Lagrange, SPEC 5.3) the kinetic energy is (1/2) M(x) x'^2 with
M(x) = Jeq + Ma Ra^2 theta1'(x)^2, theta1'(x) = 1 / (L1 sin(theta1 - thetaA)); the velocity
term (1/2) M'(x) x'^2 vanishes at rest; the gravity force of the lumped masses,
G(x) = (Mm L1 - Ma Ra) g sin(theta_b) theta1'(x) (eq. 3.18's torque with the virtual-work arm),
linearises to the stiffness K(x) = dG/dx.  So

    G_el(s) = BITS/bit = N_bit BITS_per_m / (M(x) s^2 + Beq s + K(x)).

At xm0 this is the linearised antenna of SPEC 5.2 (K3 < 0 with the profile's inconclusive
Mm, Ra: an unstable real pole, reported).  On the SF1200 the jack's reflected mass (10 945 kg)
dominates, so the load adds 0.5 % of mass at mid-range and about 2 % near 118 deg, where the
transmission angle falls towards 26 deg; the stiffness changes the loop below about
0.1 rad/s.  ``plant="actuator"`` gives the elevation-independent c a / (s (s + a)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._lazy import control
from ..errors import ConfigError, is_number
from ..kinematics import ElevationLinkage
from ..plant.params import G_M_S2, AxisParams
from ..profile import Profile, load_profile
from .characteristics import margins
from .discrete import pade_delay
from .resolve import resolve_controller
from .transfer import _quiet, _sorted_roots

DEFAULT_ELEVATIONS_DEG = (15.0, 45.0, 90.0, 115.0)
PLANTS = ("linkage", "actuator")
_H_M = 1e-5  # step of the numerical derivatives of the kinematics [m]


@dataclass(frozen=True)
class ElevationPlant:
    """The plant linearised at one elevation."""

    elevation_deg: float
    stroke_m: float
    mass_kg: float
    damping_n_s_per_m: float
    stiffness_n_per_m: float
    crank_rate_rad_per_m: float
    tf: Any = field(repr=False)

    def to_dict(self) -> dict:
        d = {k: getattr(self, k) for k in ("elevation_deg", "stroke_m", "mass_kg",
             "damping_n_s_per_m", "stiffness_n_per_m", "crank_rate_rad_per_m")}  # fmt: skip
        d["poles"] = [[float(p.real), float(p.imag)] for p in _sorted_roots(control.poles(self.tf))]
        return d


def elevation_plant(
    elevation_deg: float, profile: Profile | None = None, *, plant: str = "linkage",
    correction: float = 1.0,
) -> ElevationPlant:  # fmt: skip
    """The plant BITS(s)/bits(s) linearised at ``elevation_deg`` (see the module docstring)."""
    prof = profile or load_profile()
    if plant not in PLANTS:
        raise ConfigError(f"plant must be one of {', '.join(PLANTS)}; got {plant!r}")
    if not (is_number(correction) and 0.1 <= correction <= 10):
        raise ConfigError(f"correction must be within 0.1..10, got {correction!r}")
    lk = ElevationLinkage(prof)
    p = AxisParams.from_profile(prof, lk)
    x = float(lk.stroke_m(elevation_deg))
    nbit = p.design_newtons_per_bit * correction
    if plant == "actuator":
        m, b, k, r1 = p.mass_kg, p.damping_n_s_per_m, 0.0, float("nan")
    else:
        lo, hi = p.stroke_min_m, p.stroke_max_m
        xs = np.clip(np.array([x - 2 * _H_M, x - _H_M, x, x + _H_M, x + 2 * _H_M]), lo, hi)
        th = np.radians(lk.crank_deg(xs, limits="mechanical"))
        th0 = math.radians(float(lk.crank_deg(p.lumped_mass_stroke_m, limits="mechanical")))
        r = np.gradient(th, xs)  # theta1'(x)
        r2 = np.gradient(r, xs)  # theta1''(x)
        r1, r11, thb = float(r[2]), float(r2[2]), float(th[2]) - th0
        lever = p.moving_mass_kg * p.crank_m - p.antenna_mass_kg * p.antenna_radius_m
        m = p.mass_kg + p.antenna_mass_kg * p.antenna_radius_m**2 * r1 * r1
        b = p.damping_n_s_per_m
        k = lever * G_M_S2 * (math.cos(thb) * r1 * r1 + math.sin(thb) * r11)
    tf = control.tf([nbit * p.bits_per_m], [m, b, k])
    return ElevationPlant(float(elevation_deg), x, m, b, k, r1, tf)


@dataclass(frozen=True)
class FrequencyPoint:
    """Frequency-domain figures of the loop at one elevation."""

    elevation_deg: float
    bandwidth_hz: float
    ms: float
    mt: float
    gain_margin_db: float
    phase_margin_deg: float
    delay_margin_s: float
    gain_crossover_hz: float
    stable: bool
    plant: ElevationPlant
    omega_rad_s: np.ndarray = field(repr=False)
    open_loop: np.ndarray = field(repr=False)  # L(jw)
    sensitivity: np.ndarray = field(repr=False)  # |S(jw)|
    complementary: np.ndarray = field(repr=False)  # |T(jw)|
    closed_loop_phase_deg: np.ndarray = field(repr=False)

    def to_dict(self) -> dict:
        d = {k: getattr(self, k) for k in ("elevation_deg", "bandwidth_hz", "ms", "mt",
             "gain_margin_db", "phase_margin_deg", "delay_margin_s", "gain_crossover_hz",
             "stable")}  # fmt: skip
        d["plant"] = self.plant.to_dict()
        return d


@dataclass(frozen=True)
class FrequencyAnalysis:
    controller: str
    plant_kind: str
    delay_s: float
    points: tuple[FrequencyPoint, ...]

    def to_dict(self) -> dict:
        return {
            "controller": self.controller,
            "plant": self.plant_kind,
            "delay_s": self.delay_s,
            "elevations": [p.to_dict() for p in self.points],
        }

    def plot(self, path):
        from ..figures.frequency import plot_frequency

        return plot_frequency(self, path)


def _db(x: float) -> float:
    return 20 * math.log10(x) if x > 0 and math.isfinite(x) else (math.inf if x else math.nan)


def analyze_frequency(
    controller: Any = "pi",
    *,
    elevations_deg=DEFAULT_ELEVATIONS_DEG,
    profile: Profile | None = None,
    plant: str = "linkage",
    correction: float = 1.0,
    dt_s: float | None = None,
    delay_pade_order: int | None = 2,
    omega_rad_s=None,
) -> FrequencyAnalysis:
    """Bandwidth, Ms, Mt and margins of the loop at each elevation (vectorised over them).

    ``delay_pade_order``: the one-period digital delay as a Pade approximation (None: none)."""
    prof = profile or load_profile()
    dt = prof.controller.period_s if dt_s is None else dt_s
    ctrl = resolve_controller(controller, dt)
    els = np.atleast_1d(np.asarray(elevations_deg, dtype=float))
    if els.size == 0 or els.size > 100:
        raise ConfigError(f"give 1..100 elevations, got {els.size}")
    w = np.logspace(-3, math.log10(0.999 * math.pi / dt), 2000) if omega_rad_s is None else (
        np.asarray(omega_rad_s, float))  # fmt: skip
    delay = pade_delay(dt, delay_pade_order) if delay_pade_order else None
    pts = []
    for el in els:
        ep = elevation_plant(float(el), prof, plant=plant, correction=correction)
        with _quiet():
            loop = ctrl.tf * ep.tf if delay is None else ctrl.tf * ep.tf * delay
            t = control.feedback(loop, 1)
            s = control.feedback(control.tf([1.0], [1.0]), loop)
            lw = np.asarray(control.frequency_response(loop, w).complex).ravel()
            tw = np.asarray(control.frequency_response(t, w).complex).ravel()
            sw = np.asarray(control.frequency_response(s, w).complex).ravel()
            poles = control.poles(t)
        stable = bool(np.all(np.real(poles) < 0))
        m = margins(loop)
        # -3 dB bandwidth of T relative to its low-frequency gain: the grid brackets the
        # first crossing, a root finder places it (the grid alone resolves only ~0.6 %)
        tmag = np.abs(tw)
        t0 = abs(complex(t(0.0))) if stable else tmag[0]  # |T(0)|: the DC gain itself
        level = (t0 if math.isfinite(t0) and t0 > 0 else tmag[0]) / math.sqrt(2.0)
        below = np.flatnonzero(tmag < level)
        bw = math.nan
        if below.size:
            bw = _crossing_rad_s(t, w, int(below[0]), level) / (2 * math.pi)
        pts.append(
            FrequencyPoint(
                float(el), bw, float(np.abs(sw).max()), float(tmag.max()), m.gain_margin_db,
                m.phase_margin_deg, m.delay_margin_s, m.gain_crossover_rad_s / (2 * math.pi),
                stable, ep, w, lw, np.abs(sw), tmag, np.degrees(np.unwrap(np.angle(tw))),
            )
        )  # fmt: skip
    return FrequencyAnalysis(ctrl.label, plant, dt if delay is not None else 0.0, tuple(pts))


def _crossing_rad_s(sys, w: np.ndarray, i: int, level: float) -> float:
    """The frequency in (w[i-1], w[i]] where |sys(jw)| falls through ``level``."""
    if i == 0:
        return float(w[0])
    from scipy.optimize import brentq

    def f(log_w: float) -> float:
        return abs(complex(sys(1j * 10.0**log_w))) - level

    lo, hi = math.log10(w[i - 1]), math.log10(w[i])
    return float(10.0 ** brentq(f, lo, hi, xtol=1e-12))
