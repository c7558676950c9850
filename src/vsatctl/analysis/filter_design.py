"""Filter design (notch, 2nd-order low-pass) and controller-gain helpers (thesis 4.2, 5.1, 5.2,
Appendix B).

The coefficients come from :mod:`vsatctl.control.filters` (the firmware's backward-Euler
difference equations, SPEC 6) and the gain formulas from :mod:`vsatctl.control.pid`; this
module packages them as frozen, serialisable design records.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._docfill import DocFragments
from .._lazy import control
from ..control import ControllerSpec
from ..control.filters import LowPassFilter, NotchFilter
from ..control.pid import (
    pi_gains_from_zero,
    pi_zero_from_gains,
    pid_gains_from_zeros,
    pid_zeros_from_gains,
)
from ..errors import ConfigError, require_positive
from ..jsonable import fields_dict
from .transfer import _pairs, _quiet, format_number, format_poly, tf_coefficients

#: Shortest period a discrete design admits [s] (as the analysis's discrete loops).
MIN_PERIOD_S = 1e-5
#: Smallest w T: a corner further below the sampling rate than this vanishes in the
#: backward-Euler coefficients (they sum to 0 within double precision: no DC gain).
MIN_W_T = 1e-5


def _check_period(dt_s) -> float:
    t = require_positive("T", dt_s, unit="s")
    if not MIN_PERIOD_S <= t <= 1:
        raise ConfigError(f"T must be within {MIN_PERIOD_S:g}..1 s, got {t:g}")
    return t


def _check_resolvable(name: str, w: float, dt_s: float) -> None:
    if w * dt_s < MIN_W_T:
        raise ConfigError(
            f"{name} must be at least {MIN_W_T:g}/T = {MIN_W_T / dt_s:.3g} rad/s at T = "
            f"{dt_s:g} s (a slower corner vanishes in the difference equation), got {w:g}"
        )


def _check_nyquist(name: str, w: float, dt_s: float) -> None:
    ny = math.pi / dt_s
    if w >= ny:
        raise ConfigError(
            f"{name} must be below the Nyquist frequency pi/T = {ny:.4g} rad/s at T = {dt_s:g} s,"
            f" got {w:g}"
        )


@dataclass(frozen=True)
class FilterDesign:
    """A designed filter: its continuous G(s), the firmware's difference equation
    y(k) = b0 r(k) + b1 r(k-1) + b2 r(k-2) - a1 y(k-1) - a2 y(k-2) (``a[0] = 1``)."""

    kind: str  # notch | lowpass
    params: dict
    dt_s: float
    b: tuple[float, ...]
    a: tuple[float, ...]
    continuous_num: tuple[float, ...]
    continuous_den: tuple[float, ...]

    def continuous_tf(self):
        return control.tf(list(self.continuous_num), list(self.continuous_den))

    def discrete_tf(self):
        return control.tf(list(self.b), list(self.a), self.dt_s)

    @property
    def dc_gain(self) -> float:
        den = sum(self.a)
        return float(sum(self.b) / den) if den != 0 else float("inf")

    def difference_equation(self, digits: int = 4) -> str:
        """'y = 0.7233 r - 1.4 r1 + 0.6944 r2 + 1.667 y1 - 0.6944 y2'."""
        terms = [(c, f"r{i}" if i else "r") for i, c in enumerate(self.b)]
        terms += [(-c, f"y{i}") for i, c in enumerate(self.a) if i > 0]
        out = ""
        for c, v in terms:
            if c == 0:
                continue
            mag = format_number(abs(c), digits)
            if not out:
                out = f"{'-' if c < 0 else ''}{mag} {v}"
            else:
                out += f" {'-' if c < 0 else '+'} {mag} {v}"
        return "y = " + out

    def continuous_text(self, digits: int = 4) -> str:
        n = format_poly(self.continuous_num, "s", digits)
        d = format_poly(self.continuous_den, "s", digits)
        n = n if len(np.flatnonzero(self.continuous_num)) <= 1 else f"({n})"
        return f"{n} / ({d})"

    def to_dict(self) -> dict:
        cz = self.discrete_tf()
        with _quiet():
            zeros, poles = control.zeros(cz), control.poles(cz)
        return {
            "kind": self.kind,
            "params": dict(self.params),
            "dt_s": self.dt_s,
            "b": list(self.b),
            "a": list(self.a),
            "continuous": {"num": list(self.continuous_num), "den": list(self.continuous_den)},
            "continuous_text": self.continuous_text(),
            "difference_equation": self.difference_equation(),
            "dc_gain": self.dc_gain,
            "discrete_zeros": _pairs(zeros),
            "discrete_poles": _pairs(poles),
        }


def _design(kind: str, params: dict, flt, dt_s: float) -> FilterDesign:
    num, den = tf_coefficients(flt.continuous_tf())
    return FilterDesign(
        kind,
        params,
        float(dt_s),
        tuple(float(v) for v in flt.b),
        tuple(float(v) for v in flt.a),
        tuple(num.tolist()),
        tuple(den.tolist()),
    )


def _tail(what: str, w: str) -> str:
    """What both designers document alike: ``dt_s``, the result and the errors (``what``, the
    frequency ``w`` that the difference equation must resolve)."""
    return f"""
    dt_s : float, optional
        Controller period T [s] (1e-5..1; default 0.01).

    Returns
    -------
    FilterDesign
        The continuous G(s) and the firmware's difference equation coefficients ``b``, ``a``.

    Raises
    ------
    ConfigError
        A value out of its range, or {what} too slow to survive in the difference
        equation ({w} T < 1e-5)."""


#: The end of :func:`design_notch`'s and :func:`design_lowpass`'s docstrings.
_DOC = DocFragments(
    notch_tail=_tail("a frequency", "w"),
    lowpass_tail=_tail("a cut-off", "wc"),
)


@_DOC
def design_notch(
    wn_rad_s: float, zeta: float, n1: float, n2: float | None = None, dt_s: float = 0.01
) -> FilterDesign:
    """Notch G(s) = (s^2 + 2 zeta wn s + wn^2)/((s + n1)(s + n2)), backward Euler (eq. 5.3-5.5).

    SPEC 6 / thesis eq. 5.9: ``design_notch(16, 0.05, 20, 20, 0.01)`` gives
    b = [0.7233, -1.4, 0.6944], a = [1, -1.6667, 0.6944].

    Parameters
    ----------
    wn_rad_s : float
        Natural frequency of the notch zeros [rad/s] (> 0, below the Nyquist frequency pi/T).
    zeta : float
        Damping of the zeros, 0 <= zeta < 1 (0: a perfect notch).
    n1 : float
        First real pole [rad/s] (> 0, at most 1e6).
    n2 : float, optional
        Second real pole [rad/s] (default: ``n1``).
    {notch_tail}
    """
    t = _check_period(dt_s)
    wn = require_positive("wn_rad_s", wn_rad_s, unit="rad/s")
    z = require_positive("zeta", zeta, allow_zero=True)
    if z >= 1:
        raise ConfigError(f"zeta of a notch must be within 0..1, got {z:g}")
    p1 = require_positive("n1", n1, unit="rad/s")
    p2 = p1 if n2 is None else require_positive("n2", n2, unit="rad/s")
    _check_nyquist("wn_rad_s", wn, t)
    for name, w in (("wn_rad_s", wn), ("n1", p1), ("n2", p2)):
        _check_resolvable(name, w, t)
    flt = NotchFilter(wn, z, p1, p2, t)
    return _design("notch", {"wn_rad_s": wn, "zeta": z, "n1": p1, "n2": p2}, flt, t)


@_DOC
def design_lowpass(wc_rad_s: float, zeta: float = 0.7, dt_s: float = 0.01) -> FilterDesign:
    """Low-pass G(s) = wc^2/(s^2 + 2 zeta wc s + wc^2), backward Euler (eq. 5.10-5.13).

    SPEC 6 / eq. 5.11-5.12: ``design_lowpass(82, 0.7, 0.01)`` gives 6724/(s^2 + 114.8 s + 6724)
    and y = 0.2384 r + 1.1162 y1 - 0.3546 y2.

    Parameters
    ----------
    wc_rad_s : float
        Cut-off (natural) frequency [rad/s] (> 0, below the Nyquist frequency pi/T).
    zeta : float, optional
        Damping ratio (0..100, exclusive of 0; default 0.7).
    {lowpass_tail}
    """
    t = _check_period(dt_s)
    wc = require_positive("wc_rad_s", wc_rad_s, unit="rad/s")
    z = require_positive("zeta", zeta)
    if z > 100:
        raise ConfigError(f"zeta of a low-pass must be within 0..100, got {z:g}")
    _check_nyquist("wc_rad_s", wc, t)
    _check_resolvable("wc_rad_s", wc, t)
    flt = LowPassFilter(wc, z, t)
    return _design("lowpass", {"wc_rad_s": wc, "zeta": z}, flt, t)


@dataclass(frozen=True)
class FilterResponse:
    """Frequency response of a filter, continuous and as the firmware's difference equation."""

    design: FilterDesign
    omega_rad_s: np.ndarray
    continuous_magnitude: np.ndarray
    continuous_phase_deg: np.ndarray
    discrete_magnitude: np.ndarray
    discrete_phase_deg: np.ndarray

    def to_dict(self) -> dict:
        return fields_dict(self)


def filter_response(design: FilterDesign, omega=None, n: int = 1500) -> FilterResponse:
    """|G(jw)| and phase of the continuous filter and of its discrete form G(e^{jwT}), up to
    the Nyquist frequency (python-control ``frequency_response``)."""
    ny = math.pi / design.dt_s
    w = np.geomspace(ny / 1e4, ny * 0.999, n) if omega is None else np.asarray(omega, float)
    with _quiet():
        rc = control.frequency_response(design.continuous_tf(), w)
        rd = control.frequency_response(design.discrete_tf(), w)
    return FilterResponse(
        design,
        w,
        np.asarray(rc.magnitude).ravel(),
        np.degrees(np.unwrap(np.asarray(rc.phase).ravel())),
        np.asarray(rd.magnitude).ravel(),
        np.degrees(np.unwrap(np.asarray(rd.phase).ravel())),
    )


# --- gains -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PIGains:
    """PI Kp (s + a1)/s = Kp + Ki/s, a1 = Ki/Kp: the controller zero is at s = -a1."""

    kp: float
    ki: float
    zero_a1: float

    def spec(self, **kw: Any) -> ControllerSpec:
        return ControllerSpec("pi", kp=self.kp, ki=self.ki, **kw)

    def to_dict(self) -> dict:
        return {"kp": self.kp, "ki": self.ki, "zero_a1": self.zero_a1, "zero_s": -self.zero_a1}


def _zero_mag(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v < 0:
        raise ConfigError(
            f"{name} must be the zero's distance from the origin (>= 0; {name} = 5 puts the "
            f"zero at s = -5), got {value!r}"
        )
    return v


def pi_from_zero(a1: float, kp: float) -> PIGains:
    """PI gains from the zero a1 (at s = -a1) and Kp: Ki = Kp a1 (thesis eq. 4.3).

    Parameters
    ----------
    a1 : float
        The zero's distance from the origin [rad/s] (>= 0; 5 puts the zero at s = -5).
    kp : float
        Proportional gain [bits/BITS] (> 0).

    Returns
    -------
    PIGains
        ``kp``, ``ki`` [bits/(BITS s)] and ``zero_a1``; ``.spec()`` makes the
        :class:`ControllerSpec`.

    Raises
    ------
    ConfigError
        A negative or non-numeric zero, or ``kp`` not > 0.
    """
    a1 = _zero_mag("a1", a1)
    kp = require_positive("kp", kp)
    k, i = pi_gains_from_zero(a1, kp)
    return PIGains(k, i, a1)


def pi_from_gains(kp: float, ki: float) -> PIGains:
    """The PI zero of given gains: a1 = Ki / Kp (Kp 2.4, Ki 5 -> zero at -2.08)."""
    kp = require_positive("kp", kp)
    ki = require_positive("ki", ki, allow_zero=True)
    return PIGains(kp, ki, pi_zero_from_gains(kp, ki))


@dataclass(frozen=True)
class PIDGains:
    """PID Kd (s + ac1)(s + ac2)/s: Kp = Kd (ac1 + ac2), Ki = Kd ac1 ac2 (Appendix B)."""

    kp: float
    ki: float
    kd: float
    zeros: tuple[complex, complex]  # s-plane locations

    def spec(self, **kw: Any) -> ControllerSpec:
        return ControllerSpec("pid", kp=self.kp, ki=self.ki, kd=self.kd, **kw)

    def to_dict(self) -> dict:
        return {"kp": self.kp, "ki": self.ki, "kd": self.kd, "zeros": _pairs(self.zeros)}


def pid_from_zeros(ac1: float, ac2: float, kd: float = 1.0) -> PIDGains:
    """PID Kd (s + ac1)(s + ac2)/s from its two real zeros: Kp = Kd (ac1 + ac2),
    Ki = Kd ac1 ac2 (Appendix B: zeros at -5 and -25 with Kd 1 -> Kp 30, Ki 125).

    Parameters
    ----------
    ac1, ac2 : float
        The zeros' distances from the origin [rad/s] (>= 0; 5 puts a zero at s = -5).
    kd : float, optional
        Derivative gain [bits s/BITS] (> 0; default 1).

    Returns
    -------
    PIDGains
        ``kp``, ``ki``, ``kd`` and the ``zeros`` (s-plane locations); ``.spec()`` makes the
        :class:`ControllerSpec`.

    Raises
    ------
    ConfigError
        A negative or non-numeric zero, or ``kd`` not > 0.
    """
    ac1, ac2 = _zero_mag("ac1", ac1), _zero_mag("ac2", ac2)
    kd = require_positive("kd", kd)
    kp, ki, kd = pid_gains_from_zeros(ac1, ac2, kd)
    return PIDGains(float(kp), float(ki), float(kd), (complex(-ac1), complex(-ac2)))


def pid_from_gains(kp: float, ki: float, kd: float) -> PIDGains:
    """The two zeros of Kd s^2 + Kp s + Ki for given gains."""
    kp = require_positive("kp", kp, allow_zero=True)
    ki = require_positive("ki", ki, allow_zero=True)
    kd = require_positive("kd", kd)
    z = sorted(pid_zeros_from_gains(kp, ki, kd), key=lambda c: (c.real, c.imag))
    return PIDGains(kp, ki, kd, (z[0], z[1]))
