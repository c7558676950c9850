"""Fixed-point arithmetic of the original firmware (ATmega64): coefficients scaled x100,
results rounded to integers, halves away from zero.

This is the definition the generated firmware (``vsatctl firmware``) computes bit for bit, so
it is exact: a block in fixed-point mode works on the firmware's integer grid, never in binary
floating point.

* coefficients: integers ``c x scale`` (the value quantised to 1/scale);
* signals that are not whole counts (errors, the trajectory's position, accumulated error,
  filter inputs) are on the grid of q = 1/rate^2 of a count, rate = 1/T the control rate
  (1/10 000 of a count at 100 Hz: one period's step of a speed in whole 1/rate counts/s);
* each output: the exact integer quotient num / (scale q) rounded half away from zero.

The blocks keep their state as floats (BITS, as in floating point) whose values lie on the
grid; :func:`to_grid` recovers the integer exactly (|value| < 2^40 counts).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit
from ..errors import ConfigError

#: |accumulated error| limit in q when a loop has none: the firmware's guard (2^40 q, 1.1e8
#: counts at 100 Hz), which keeps every product of the 64-bit arithmetic below 2^62
ACC_GUARD_Q = 2**40
#: |output| of a recursive block (lead, notch, low-pass) in counts, the firmware's guard: far
#: beyond any command (the PWM saturates at 255), it holds an unstable filter's state where
#: its 64-bit products cannot overflow
OUTPUT_GUARD = 2**24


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


@njit
def fixed_format(scale, dt_s):
    """The fixed-point format the blocks take: ``(scale, rate)``, scale 0 for floating point;
    rate = 1/T rounded to a whole number of Hz (the firmware's control rate)."""
    return (float(scale), round_half_even(1.0 / dt_s))


@njit
def to_grid(value, q):
    """The integer ``value x q`` of a value that lies on the grid 1/q (exact)."""
    return int(round_half_even(value * q))


@njit
def coef_int(c, scale):
    """The firmware integer ``c x scale`` of a quantised coefficient."""
    return int(round_half_even(c * scale))


@njit
def div_round(num, den):
    """``num / den`` (integers, den > 0) rounded to the nearest integer, halves away from zero,
    exactly."""
    mag = -num if num < 0 else num
    quo = mag // den
    if 2 * (mag - quo * den) >= den:
        quo += 1
    return -quo if num < 0 else quo


@njit
def clamp_int(v, limit):
    return limit if v > limit else (-limit if v < -limit else v)


@njit
def acc_limit_q(acc_limit, q):
    """The accumulated-error limit on the grid (the firmware's guard when there is none)."""
    if acc_limit >= ACC_GUARD_Q / q:
        return ACC_GUARD_Q
    return to_grid(acc_limit, q)


#: every intermediate of the 64-bit fixed point stays below this (one bit of margin)
INT64_HEADROOM = 2**62


def worst_intermediate(kp, kit, kd, acc_limit_q, lead_b, lpf_b, notch_b, rate, q,
                       a_coefs=(), e_max_counts=2**16) -> int:  # fmt: skip
    """The largest |sum of products| the fixed-point blocks can form for errors within
    ``e_max_counts`` (integer coefficients x scale, the accumulator at its limit, a derivative
    of twice the error per period, recursive outputs (``a_coefs``) at :data:`OUTPUT_GUARD`):
    below :data:`INT64_HEADROOM` nothing can overflow."""
    e = e_max_counts * q
    worst = (abs(kp) + abs(kit)) * e + abs(kit) * acc_limit_q + abs(kd) * 2 * e * rate
    worst += sum(abs(v) for v in lead_b) * e + sum(abs(v) for v in lpf_b) * 2 * e * rate
    worst += sum(abs(v) for v in notch_b) * e
    return worst + sum(abs(v) for v in a_coefs) * OUTPUT_GUARD * q


def check_columns_headroom(col: dict, dt_s: float, scale: int) -> None:
    """Refuse fixed-point gains whose products could overflow the 64-bit arithmetic (the
    firmware's own check, on the kernel's columns of a controller)."""
    rate = round(1.0 / dt_s)
    q = rate * rate

    def c(name):
        return round(col.get(name, 0.0) * scale)

    lim = col.get("acc_limit", math.inf)
    acc_q = ACC_GUARD_Q if lim >= ACC_GUARD_Q / q else round(lim * q)
    worst = worst_intermediate(
        c("kp"), c("kit"), c("kd"), acc_q, [c(f"lead_b{i}") for i in range(3)],
        [c(f"lpf_b{i}") for i in range(3)], [c(f"notch_b{i}") for i in range(3)], rate, q,
        [c(f"{f}_a{i}") for f in ("lead", "lpf", "notch") for i in (1, 2)],
    )  # fmt: skip
    if worst >= INT64_HEADROOM:
        raise ConfigError(
            "controller gains too large for the firmware's 64-bit fixed point "
            f"(worst intermediate {worst:.3g} >= 2^62); lower the gains or set acc_limit"
        )
