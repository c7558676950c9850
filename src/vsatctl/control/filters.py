"""Notch and second-order low-pass filters, discretised by backward Euler s = (z - 1)/(T z)
as the firmware does (SPEC 6, thesis 5.1.2 and 5.2.2)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._jit import njit
from .._lazy import control
from ..errors import ConfigError, require_positive
from .fixedpoint import (
    OUTPUT_GUARD,
    clamp_int,
    coef_int,
    div_round,
    fixed_format,
    quantize_coefficient,
    to_grid,
)


def notch_coefficients(wn_rad_s: float, zeta: float, n1: float, n2: float, dt_s: float):
    """Difference-equation coefficients of G(s) = (s^2 + 2 zeta wn s + wn^2)/((s + n1)(s + n2)).

    Returns ``(b, a)`` with ``a[0] = 1``:
    y(k) = b0 r(k) + b1 r(k-1) + b2 r(k-2) - a1 y(k-1) - a2 y(k-2).
    SPEC 6: wn 16, zeta 0.05, n1 = n2 = 20, T 0.01 -> b = [0.7233, -1.4, 0.6944],
    a = [1, -1.6667, 0.6944].
    """
    wn = require_positive("wn_rad_s", wn_rad_s, unit="rad/s")
    z = require_positive("zeta", zeta, allow_zero=True)
    n1 = require_positive("n1", n1, unit="rad/s")
    n2 = require_positive("n2", n2, unit="rad/s")
    t = require_positive("dt_s", dt_s, unit="s")
    for name, n in (("n1", n1), ("n2", n2)):
        if n > 1e6:
            raise ConfigError(f"notch pole {name} must be within 0..1e6 rad/s, got {n:g}")
    den = 1.0 + (n1 + n2) * t + n1 * n2 * t * t
    b = np.array([1.0 + 2 * z * wn * t + wn * wn * t * t, -2.0 * (1.0 + z * wn * t), 1.0]) / den
    a = np.array([1.0, -(2.0 + (n1 + n2) * t) / den, 1.0 / den])
    return b, a


def lowpass_coefficients(wc_rad_s: float, zeta: float, dt_s: float):
    """Coefficients of G(s) = wc^2/(s^2 + 2 zeta wc s + wc^2), backward Euler.

    SPEC 6: wc 82, zeta 0.7, T 0.01 -> y = 0.2384 r + 1.1162 y1 - 0.3546 y2.
    """
    wc = require_positive("wc_rad_s", wc_rad_s, unit="rad/s")
    z = require_positive("zeta", zeta)
    t = require_positive("dt_s", dt_s, unit="s")
    den = 1.0 + 2 * z * wc * t + wc * wc * t * t
    b = np.array([wc * wc * t * t / den, 0.0, 0.0])
    a = np.array([1.0, -2.0 * (1.0 + z * wc * t) / den, 1.0 / den])
    return b, a


@njit
def biquad_step(b0, b1, b2, a1, a2, fx, r, r1, r2, y1, y2):
    """One sample of y = b0 r + b1 r1 + b2 r2 - a1 y1 - a2 y2; returns ``(y, r1, r2, y1,
    y2)``, the history after this sample.  ``fx``: the fixed-point format
    (:func:`.fixedpoint.fixed_format`): the input on the grid 1/q, the output the exact
    quotient rounded half away from zero."""
    if fx[0] == 0.0:
        y = b0 * r + b1 * r1 + b2 * r2 - a1 * y1 - a2 * y2
        return y, r, r1, y, y1
    sc = fx[0]
    q = int(fx[1] * fx[1])
    rq = to_grid(r, q)
    num = (
        coef_int(b0, sc) * rq
        + coef_int(b1, sc) * to_grid(r1, q)
        + coef_int(b2, sc) * to_grid(r2, q)
    )
    num -= (coef_int(a1, sc) * int(y1) + coef_int(a2, sc) * int(y2)) * q
    y = float(clamp_int(div_round(num, int(sc) * q), OUTPUT_GUARD))
    return y, rq / q, r1, y, y1


@dataclass
class _Biquad:
    """Direct-form biquad y = b0 r + b1 r1 + b2 r2 - a1 y1 - a2 y2 with optional fixed point."""

    b: np.ndarray
    a: np.ndarray
    dt_s: float
    fixed_point: bool = False
    scale: int = 100

    def __post_init__(self):
        if self.fixed_point:
            self.b = np.array([quantize_coefficient(v, self.scale) for v in self.b])
            self.a = np.array([1.0] + [quantize_coefficient(v, self.scale) for v in self.a[1:]])
        self._c = tuple(float(v) for v in (*self.b, *self.a[1:]))
        self.reset()

    def reset(self, value: float = 0.0) -> None:
        """Clear the history (or set it to a steady ``value`` of the input and output)."""
        self.r1 = self.r2 = float(value)
        self.y1 = self.y2 = float(value) * self.dc_gain() if value else 0.0

    @property
    def difference_equation(self) -> tuple[float, float, float, float, float]:
        """(b0, b1, b2, a1, a2) as the filter computes with them (quantised in fixed point)."""
        return self._c

    def dc_gain(self) -> float:
        return float(np.sum(self.b) / np.sum(self.a))

    def step(self, r: float) -> float:
        fx = fixed_format(self.scale if self.fixed_point else 0, self.dt_s)
        y, self.r1, self.r2, self.y1, self.y2 = biquad_step(
            *self._c, fx, float(r), self.r1, self.r2, self.y1, self.y2
        )
        return y

    def discrete_tf(self) -> control.TransferFunction:
        return control.tf(self.b, self.a, self.dt_s)


class NotchFilter(_Biquad):
    """Notch on the control input (SPEC 6): G(s) = (s^2 + 2 zeta wn s + wn^2)/((s+n1)(s+n2))."""

    def __init__(
        self,
        wn_rad_s: float,
        zeta: float,
        n1: float = 20.0,
        n2: float | None = None,
        dt_s: float = 0.01,
        *,
        fixed_point: bool = False,
        scale: int = 100,
    ):
        n2 = n1 if n2 is None else n2
        self.wn_rad_s, self.zeta, self.n1, self.n2 = float(wn_rad_s), float(zeta), n1, n2
        b, a = notch_coefficients(wn_rad_s, zeta, n1, n2, dt_s)
        super().__init__(b, a, dt_s, fixed_point, scale)

    def continuous_tf(self) -> control.TransferFunction:
        wn, z = self.wn_rad_s, self.zeta
        return control.tf([1.0, 2 * z * wn, wn * wn], np.polymul([1.0, self.n1], [1.0, self.n2]))

    def __repr__(self) -> str:
        return (
            f"<NotchFilter wn={self.wn_rad_s:g} rad/s zeta={self.zeta:g} "
            f"poles={self.n1:g},{self.n2:g} T={self.dt_s:g} s>"
        )


class LowPassFilter(_Biquad):
    """Second-order low-pass (SPEC 6): G(s) = wc^2/(s^2 + 2 zeta wc s + wc^2)."""

    def __init__(
        self,
        wc_rad_s: float,
        zeta: float = 0.7,
        dt_s: float = 0.01,
        *,
        fixed_point: bool = False,
        scale: int = 100,
    ):
        self.wc_rad_s, self.zeta = float(wc_rad_s), float(zeta)
        b, a = lowpass_coefficients(wc_rad_s, zeta, dt_s)
        super().__init__(b, a, dt_s, fixed_point, scale)

    def continuous_tf(self) -> control.TransferFunction:
        wc = self.wc_rad_s
        return control.tf([wc * wc], [1.0, 2 * self.zeta * wc, wc * wc])

    def __repr__(self) -> str:
        return f"<LowPassFilter wc={self.wc_rad_s:g} rad/s zeta={self.zeta:g} T={self.dt_s:g} s>"
