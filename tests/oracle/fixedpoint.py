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


# --- the exact integer grid of the firmware (oracle of control.fixedpoint, in Python ints) --
ACC_GUARD_Q = 2**40  # the firmware's accumulator guard when a loop has no limit
OUTPUT_GUARD = 2**24  # |output| of a recursive block, counts


class Grid:
    """The fixed-point grid at period ``dt_s``: rate = round(1/T) Hz, q = rate^2 steps per
    count, coefficients as integers x ``scale``, outputs num / (scale q) rounded half away."""

    def __init__(self, scale: int, dt_s: float):
        self.scale = int(scale)
        self.rate = round(1.0 / dt_s)
        self.q = self.rate * self.rate
        self.den = self.scale * self.q

    def on(self, value: float) -> int:
        """``value`` on the grid (whole q), rounded as binary64 ``value * q``."""
        return round(value * self.q)

    def coef(self, c: float) -> int:
        return round(c * self.scale)

    def out(self, num: int) -> int:
        """num / (scale q), rounded to the nearest integer, halves away from zero."""
        mag = (2 * abs(num) + self.den) // (2 * self.den)
        return mag if num >= 0 else -mag

    def out_guarded(self, num: int) -> int:
        """:meth:`out` held within the recursive blocks' guard."""
        return max(-OUTPUT_GUARD, min(OUTPUT_GUARD, self.out(num)))

    def acc_limit(self, limit: float | None) -> int:
        if limit is None or limit >= ACC_GUARD_Q / self.q:
            return ACC_GUARD_Q
        return self.on(limit)
