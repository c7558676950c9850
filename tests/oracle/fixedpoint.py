"""Fixed-point arithmetic of the original firmware (ATmega64): values scaled x100, results
rounded to integers.  A block in fixed-point mode quantises its coefficients to 1/scale and
rounds each output (and stored filter state) to an integer."""

from __future__ import annotations

import math


def quantize_coefficient(value: float, scale: int) -> float:
    """Round a coefficient to the firmware's resolution 1/scale (x100 -> 0.01)."""
    return round(value * scale) / scale


def round_half_away(value: float) -> float:
    """Round to the nearest integer, halves away from zero (as C's lround does)."""
    return math.copysign(math.floor(abs(value) + 0.5), value)
