"""Fixed-point arithmetic of the original firmware (ATmega64): values scaled x100, results
rounded to integers.  A block in fixed-point mode quantises its coefficients to 1/scale and
rounds each output (and stored filter state) to an integer."""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit


def quantize_coefficient(value: float, scale: int) -> float:
    """Round a coefficient to the firmware's resolution 1/scale (x100 -> 0.01)."""
    return round(value * scale) / scale


@njit
def round_half_away(value: float) -> float:
    """Round to the nearest integer, halves away from zero (as C's lround does)."""
    return math.copysign(np.floor(abs(value) + 0.5), value)


@njit
def round_half_even(value: float) -> float:
    """``float(round(value))`` as Python computes it (halves to even, +0.0 for a zero), without
    the integer overflow of a compiled ``round`` beyond 2^63."""
    f = np.floor(value)
    d = value - f
    if d > 0.5 or (d == 0.5 and np.floor(f * 0.5) != f * 0.5):
        f += 1.0
    return f if f != 0.0 else 0.0
