"""The closed loop's own blocks of the step (not the plant's, not the controller's): the
potentiometer reading, the firmware's stall stop and the drive chain (stall stop, integer
PWM, saturation, one period of delay, current limit).  Compiled with numba; the batch kernel
(:mod:`.kernel`) calls them in the firmware's order."""

from __future__ import annotations

import math

import numpy as np

from ..._jit import njit
from ...control.fixedpoint import round_half_even

__all__ = ["current_limited", "drive_chain", "gaussian", "read_sensor", "stall_update"]


_GOLDEN = 0x9E3779B97F4A7C15
_M1, _M2 = 0xBF58476D1CE4E5B9, 0x94D049BB133111EB


@njit(inline="always")
def _mix(z):
    """splitmix64's finaliser (a bijection of 64-bit words that spreads every bit)."""
    z = (z ^ (z >> np.uint64(30))) * np.uint64(_M1)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(_M2)
    return z ^ (z >> np.uint64(31))


@njit
def gaussian(seed, k):
    """A standard normal number that is a pure function of ``seed`` and ``k`` (counter-based:
    splitmix64 of the pair, two uniforms, Box-Muller), so a run, a chunk or a resumed loop
    reads the same noise in the same period whatever the order rows run in."""
    z = _mix(np.uint64(seed) * np.uint64(_GOLDEN) + np.uint64(k))
    u1 = (float(z >> np.uint64(11)) + 1.0) * 2.0**-53  # (0, 1]
    u2 = float(_mix(z ^ np.uint64(_GOLDEN)) >> np.uint64(11)) * 2.0**-53
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


@njit
def read_sensor(x, bits_per_m, integer_bits, adc_max, sigma=0.0, seed=0.0, k=0):
    """The potentiometer reading [BITS] of stroke ``x``: its noise (``sigma`` counts,
    :func:`gaussian` of ``seed`` and the period ``k``; 0: none) added, then rounded and
    clipped to the ADC."""
    meas = x * bits_per_m
    if sigma != 0.0:
        meas += sigma * gaussian(int(seed), k)
    if integer_bits:
        meas = min(max(round_half_even(meas), 0.0), adc_max)
    return meas


@njit
def stall_update(meas, t, last_meas, last_change, stalled_at, stall_s, target):
    """The firmware's stall stop: no change of the reading for ``stall_s`` while at least a
    count off target zeroes the output from then on.  Returns (last_meas, last_change,
    stalled_at); NaN ``last_meas`` counts as a change, NaN ``stall_s`` is off."""
    if meas != last_meas:
        return meas, t, stalled_at
    if (
        stall_s == stall_s
        and stalled_at != stalled_at
        and t - last_change >= stall_s - 1e-9  # to 1 ns: the firmware counts whole periods
        and abs(target - meas) >= 1.0
    ):
        stalled_at = t
    return last_meas, last_change, stalled_at


@njit
def drive_chain(u_calc, stalled, integer_pwm, saturation, u_max, delay, u_prev, curlim, i_lim,
                emf_v):  # fmt: skip
    """Controller output to drive input: stall stop, integer PWM, saturation, one period of
    delay, current limit.  The limit acts on the armature current (Kamp u - KM v) / Rm:
    ``i_lim`` is its PWM at stall, ``emf_v`` the PWM the back-EMF cancels at this speed
    (KM v / Kamp).  Like a PWM drive's limiter it only lowers the duty: the drive is pulled
    towards zero until the current it drives is within the limit (emf_v + i_lim above,
    emf_v - i_lim below), never past zero (a back-driven motor's own current at zero volts is
    not the drive's to limit).  Returns (u_applied, u_current_limited, u_out for the delay)."""
    u_out = 0.0 if stalled else u_calc
    if integer_pwm:
        u_out = round_half_even(u_out)
    if saturation:
        u_out = u_max if u_out > u_max else (-u_max if u_out < -u_max else u_out)
    u_apply = u_prev if delay else u_out
    u_i = u_apply
    if curlim:
        u_i = current_limited(u_apply, emf_v, i_lim)
    return u_apply, u_i, u_out


@njit(inline="always")
def current_limited(u, emf_v, i_lim):
    """The drive [bits] a duty-lowering current limiter lets through for the command ``u``
    (:func:`drive_chain`)."""
    if u > 0.0:
        return max(0.0, min(u, emf_v + i_lim))
    if u < 0.0:
        return min(0.0, max(u, emf_v - i_lim))
    return u
