"""The closed loop's characteristics (SPEC 8, thesis ch. 4): eigenvalues with time
constants, zeta and beta, unit-step overshoot, rise and settling times, gain, phase and
delay margins, and the final-value steady-state errors with the system type.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._lazy import control
from ..errors import ConfigError
from ..jsonable import fields_dict
from .transfer import _quiet, _sorted_roots, format_complex, tf_coefficients


@dataclass(frozen=True)
class Eigenvalue:
    """A closed-loop eigenvalue with its time constant 1/|Re|, natural frequency |lambda|,
    damping ratio zeta = cos(beta) and, for a complex pair, beta = atan(|Im| / -Re)
    (thesis Fig. 4.19)."""

    re: float
    im: float
    time_constant_s: float
    wn_rad_s: float
    zeta: float
    beta_deg: float  # NaN for a real eigenvalue

    @classmethod
    def of(cls, z: complex) -> Eigenvalue:
        z = complex(z)
        mag = abs(z)
        tau = math.inf if z.real == 0 else 1.0 / abs(z.real)
        zeta = math.nan if mag == 0 else -z.real / mag
        beta = math.degrees(math.atan2(abs(z.imag), -z.real)) if z.imag != 0 else math.nan
        return cls(z.real, z.imag, tau, mag, zeta, beta)

    @property
    def value(self) -> complex:
        return complex(self.re, self.im)

    @property
    def is_real(self) -> bool:
        return self.im == 0

    def text(self, digits: int = 4) -> str:
        return format_complex(self.value, digits)

    def to_dict(self) -> dict:
        return fields_dict(self)


def eigenvalues(poles) -> tuple[Eigenvalue, ...]:
    return tuple(Eigenvalue.of(p) for p in _sorted_roots(poles))


def conjugate_groups(eigs) -> list[Eigenvalue]:
    """One entry per real eigenvalue or complex pair (the one with Im > 0)."""
    return [e for e in eigs if e.im >= 0]


def _stable(poles, dt) -> bool:
    p = np.asarray(poles, dtype=complex)
    if p.size == 0:
        return True
    if dt in (None, 0):
        return bool(np.all(p.real < -1e-9 * np.maximum(1.0, np.abs(p))))
    return bool(np.all(np.abs(p) < 1.0 - 1e-9))


@dataclass(frozen=True)
class StepCharacteristics:
    """Unit-step characteristics of a closed loop (python-control ``step_info`` on a fine time
    grid).  A value never reached is NaN ('not reached')."""

    overshoot_pct: float
    rise_time_s: float
    settling_time_s: float
    peak: float
    peak_time_s: float
    final_value: float
    undershoot_pct: float
    settling_band: float
    rise_limits: tuple[float, float]
    t_final_s: float

    def to_dict(self) -> dict:
        return fields_dict(self)


def _check_step_args(settling_band, rise_limits) -> tuple[float, tuple[float, float]]:
    try:
        band = float(settling_band)
        lo, hi = (float(v) for v in rise_limits)
    except (TypeError, ValueError):
        raise ConfigError(
            "settling_band must be a number and rise_limits two numbers, e.g. 0.02 and (0.1, 0.9)"
        ) from None
    if not (math.isfinite(band) and 0 < band < 1):
        raise ConfigError(f"settling_band must be within 0..1 (e.g. 0.02 for 2 %), got {band:g}")
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo < hi <= 1):
        raise ConfigError(f"rise_limits must satisfy 0 <= low < high <= 1, got ({lo:g}, {hi:g})")
    return band, (lo, hi)


def step_time_grid(sys, t_final_s: float | None = None, n_points: int = 20_001) -> np.ndarray:
    """A time grid long enough for the slowest mode to die out (10 time constants, 1..1000 s)
    and fine enough for the rise time (n_points samples; the sampling period if discrete)."""
    dt = sys.dt if sys.dt not in (None, 0) else None
    if t_final_s is None:
        p = np.asarray(control.poles(sys), dtype=complex)
        if dt is not None:
            p = np.log(p[np.abs(p) > 0].astype(complex)) / dt
        sig = -p.real[p.real < 0]
        t_final_s = float(np.clip(10.0 / sig.min(), 1.0, 1000.0)) if sig.size else 10.0
    if dt is not None:
        n = min(int(math.ceil(t_final_s / dt)) + 1, 200_001)
        return np.arange(n) * dt
    return np.linspace(0.0, t_final_s, n_points)


def step_characteristics(
    sys,
    *,
    settling_band: float = 0.02,
    rise_limits: tuple[float, float] = (0.1, 0.9),
    t_final_s: float | None = None,
    n_points: int = 4001,
) -> StepCharacteristics:
    """Percent overshoot, rise time (``rise_limits``, default 10-90 %), settling time into
    ``settling_band`` (default 2 %) of the final value, peak, for a stable closed loop
    (continuous or discrete).  An unstable loop gives NaN everywhere.

    python-control's ``step_response`` and ``step_info`` on a grid of ``n_points`` over ten
    slowest time constants; for a continuous system the rise and the last exit from the band
    are then resolved on fine local windows (the settling window restarts from the state
    reached), so the times are exact to about 1e-6 of the horizon."""
    band, limits = _check_step_args(settling_band, rise_limits)
    with _quiet():
        t = step_time_grid(sys, t_final_s, n_points)
        nan = StepCharacteristics(
            math.nan, math.nan, math.nan, math.nan, math.nan, math.nan, math.nan, band, limits,
            float(t[-1]),
        )  # fmt: skip
        if not _stable(control.poles(sys), sys.dt):
            return nan
        final = float(np.real(sys.dcgain()))
        if not math.isfinite(final) or abs(final) < 1e-12:
            return nan
        continuous = sys.dt in (None, 0)
        lti = control.ss(sys) if continuous else sys
        r = control.step_response(lti, t, return_x=True)
        y = np.squeeze(r.outputs)
        try:
            info = control.step_info(
                y, t, final_output=final, SettlingTimeThreshold=band, RiseTimeLimits=limits
            )
            rise = float(info["RiseTime"])
        except IndexError:  # the response never reaches the upper rise limit
            info = control.step_info(
                y, t, final_output=final, SettlingTimeThreshold=band, RiseTimeLimits=(0.0, 0.0)
            )
            rise = math.nan
        settle = float(info["SettlingTime"])
        if continuous:
            dt = t[1] - t[0]
            if math.isfinite(rise):
                sgn = 1.0 if final > 0 else -1.0
                t_hi = t[np.flatnonzero(sgn * (y - limits[1] * final) >= 0)[0]]
                tw = np.linspace(0.0, t_hi + 2 * dt, 4001)
                yw = np.squeeze(control.step_response(lti, tw).outputs)
                rise = float(
                    control.step_info(yw, tw, final_output=final, RiseTimeLimits=limits)["RiseTime"]
                )
            k = int(np.searchsorted(t, settle)) if math.isfinite(settle) else 0
            if 0 < k < len(t):
                # the last exit lies in (t[k-1], t[k]]: restart there from the state reached
                x0 = (
                    np.asarray(r.states)[:, 0, k - 1]
                    if np.ndim(r.states) == 3
                    else (np.asarray(r.states)[:, k - 1])
                )
                tw = np.linspace(0.0, dt, 2001)
                yw = np.squeeze(control.forced_response(lti, tw, np.ones_like(tw), X0=x0).outputs)
                out = np.flatnonzero(np.abs(yw / final - 1) >= band)
                if out.size and out[-1] + 1 < len(tw):
                    settle = float(t[k - 1] + tw[out[-1] + 1])
    return StepCharacteristics(
        overshoot_pct=float(info["Overshoot"]),
        rise_time_s=rise,
        settling_time_s=settle,
        peak=float(info["Peak"]),
        peak_time_s=float(info["PeakTime"]),
        final_value=final,
        undershoot_pct=float(info["Undershoot"]),
        settling_band=band,
        rise_limits=limits,
        t_final_s=float(t[-1]),
    )


@dataclass(frozen=True)
class Margins:
    """Gain and phase margins of the open loop (python-control ``stability_margins``).
    ``inf`` where the phase never crosses -180 deg (JSON: null)."""

    gain_margin: float
    gain_margin_db: float
    phase_margin_deg: float
    phase_crossover_rad_s: float  # where the gain margin is read
    gain_crossover_rad_s: float  # where the phase margin is read
    stability_margin: float  # min |1 + L(jw)|
    delay_margin_s: float  # phase margin / gain crossover: the pure delay the loop tolerates

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def margins(open_loop) -> Margins:
    with _quiet():
        gm, pm, sm, wpc, wgc, _ = control.stability_margins(open_loop)
    gm, pm, sm, wpc, wgc = (float(v) for v in (gm, pm, sm, wpc, wgc))
    gm_db = 20 * math.log10(gm) if gm > 0 and math.isfinite(gm) else (math.inf if gm else math.nan)
    dm = math.nan
    if math.isfinite(pm) and math.isfinite(wgc) and wgc > 0 and pm > 0:
        dm = math.radians(pm) / wgc  # wgc is in rad/s for discrete systems too
    return Margins(gm, gm_db, pm, wpc, wgc, sm, dm)


@dataclass(frozen=True)
class SteadyState:
    """System type and final-value steady-state errors of the unity-feedback loop
    (e_ss = lim s E(s), E = R / (1 + L)); per unit step and per unit-slope ramp (BITS/s).
    Only meaningful when the closed loop is stable (``valid``)."""

    system_type: int
    position_constant: float  # Kp = lim L
    velocity_constant_per_s: float  # Kv = lim s L
    acceleration_constant_per_s2: float  # Ka = lim s^2 L
    step_error: float
    ramp_error_s: float
    valid: bool

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def steady_state(open_loop, closed_loop_stable: bool) -> SteadyState:
    """Count the open-loop integrators (poles at s = 0, or z = 1) and evaluate the error
    constants with the final-value theorem."""
    num, den = tf_coefficients(open_loop)
    dt = open_loop.dt if open_loop.dt not in (None, 0) else None
    root = 0.0 if dt is None else 1.0
    factor = np.array([1.0, -root])

    def deflate(c):
        k = 0
        c = np.array(c, float)
        while c.size > 1 and abs(np.polyval(c, root)) <= 1e-9 * np.max(np.abs(c)):
            c, _ = np.polydiv(c, factor)
            k += 1
        return c, k

    nr, kn = deflate(num)
    dr, kd = deflate(den)
    typ = kd - kn
    k = float(np.polyval(nr, root) / np.polyval(dr, root))
    t = 1.0 if dt is None else float(dt)

    def const(order: int) -> float:
        # L ~ K / s^n (or K / (z - 1)^n): lim s^m L (or lim ((z - 1)/T)^m L)
        if typ > order:
            return math.inf
        return k / t**order if typ == order else 0.0

    kp, kv, ka = const(0), const(1), const(2)
    step_e = 1.0 / (1.0 + kp) if math.isfinite(kp) else 0.0
    ramp_e = math.inf if kv == 0 else (0.0 if math.isinf(kv) else 1.0 / kv)
    if not closed_loop_stable:
        step_e = ramp_e = math.nan
    return SteadyState(int(typ), kp, kv, ka, step_e, ramp_e, bool(closed_loop_stable))
