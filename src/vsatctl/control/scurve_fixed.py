"""The S-curve generator in the firmware's integer arithmetic (issue 14, item 3): the
fixed-point form of :func:`.scurve.scurve_step`, which calls :func:`step_fixed` for it.

Fixed point (firmware x100): pure integer arithmetic, the definition the generated firmware
computes bit for bit (``vsatctl firmware``).  Positions in 1e-4 BIT (an int32 holds 8191
BITS), speeds in 0.01 BIT/s, A T and Vmax rounded *down* to whole units (so the limits still
hold); with R = 1/T the control rate, a speed v moves 100 v / R position units a period
(rounded half away from zero: exact at rates dividing 100 Hz).  Every test "distance >= T x
speeds" is taken as ``100 x speeds <= R x distance`` on integers.  The largest whole speed v with
``periods v T + D(v) <= dist`` is found in closed form (no search): D(v) is piecewise linear
in v between the multiples of A T, its break points k A T satisfy
``k (k + 2 periods - 1) <= 2 L / (A T)`` (L = floor(R dist / 100)), whose largest k is an
integer square root corrected by +-1, and the segment past it is one division.  The window sum
S of the last N inner positions is an exact integer.  A remainder at rest that rule (a) cannot
start on with whole speeds (under (N + 1) speed units of travel: a retarget by 1e-4 BIT, or
the rounded steps of a rate that does not divide 100 Hz) is crept in at the least speed
that moves (0.01 BIT/s at rates up to 200 Hz). the reference is S / (100 N) rounded to
0.01 BIT (the firmware's x100 value); the velocity and acceleration of the average are the
exact rationals (S_k - S_k-1) R / N and (S_k - 2 S_k-1 + S_k-2) R^2 / N in position units,
rounded to the feed-forward's grid 1/R^2 BIT/s (/s^2) -- what ``feedforward_step`` takes,
so the firmware hands it the same integers.  The output stays within
:data:`FIXED_POINT_BOUND_BITS` of the float form (tests/test_scurve.py draws moves) and arrives
on the target exactly.

The state layout (``STATE_HEAD``, the units) and rule (b) (:func:`allowed`) are the
generator's own, shared with the floating-point form in :mod:`.scurve`.
"""

from __future__ import annotations

import math

from .._jit import njit

STATE_HEAD = 16
P_UNITS = 10000.0  # fixed point: positions in 1e-4 BIT (an int32 holds 8191 BITS)
V_UNITS = 100.0  # fixed point: speeds in 0.01 BIT/s (the firmware's x100)
MAX_WINDOW = 2000  # periods (20 s at T = 0.01 s): bounds the state, so J >= A / (2000 T)
#: bound on |P_fixed - P_float| over a move with V and A whole in 0.01 units: the output's
#: rounding to 0.01 BIT plus whole-speed steps in short moves (measured worst 0.0064 BIT over
#: every move of 1..200 BITS and up to 3000 BITS both ways at 350/350/3500; tests draw more)
FIXED_POINT_BOUND_BITS = 0.01



@njit(cache=True)
def allowed(sign: float, last_sign: float, zero_count: float, n: float) -> bool:
    """Rule (b): the inner acceleration may take ``sign`` (the same as the last non-zero one,
    or after N periods of none)."""
    return sign == last_sign or last_sign == 0.0 or zero_count >= n


@njit(cache=True)
def fixed_limits(vmax: float, vmax_down: float, amax: float, dt_s: float):
    """(Vmax up, Vmax down, A T) in whole 0.01 BIT/s (rounded down, so the limits hold) and the
    control rate R [Hz] of the fixed-point generator."""
    at = max(1, int(math.floor(amax * dt_s * V_UNITS + 1e-9)))
    vu = int(math.floor(vmax * V_UNITS + 1e-9))
    vd = int(math.floor(vmax_down * V_UNITS + 1e-9))
    rate = int(math.floor(1.0 / dt_s + 0.5))
    return vu, vd, at, rate


@njit(cache=True)
def _div_round(num, den):
    """num / den (den > 0) rounded half away from zero, exactly (integers)."""
    mag = -num if num < 0 else num
    q = (2 * mag + den) // (2 * den)
    return -q if num < 0 else q


@njit(cache=True)
def _muldiv_round(x, num, den):
    """x num / den rounded half away from zero, exactly, without forming x num (num, den > 0)."""
    mag = -x if x < 0 else x
    qq = mag // den
    rr = mag - qq * den
    res = qq * num + (2 * rr * num + den) // (2 * den)
    return -res if x < 0 else res


@njit(cache=True)
def stop_units(v, at):
    """E(v) = m v - A T m (m + 1)/2, m = ceil(v / A T) - 1: the speeds summed over the
    shortest stop from whole speed v (D(v) = T E(v))."""
    if v <= at:
        return 0
    m = (v - 1) // at
    return m * v - at * (m * (m + 1) // 2)


@njit(cache=True)
def isqrt(x):
    """floor(sqrt(x)) of an integer x >= 0, exactly."""
    r = int(math.sqrt(float(x)))
    while r * r > x:
        r -= 1
    while (r + 1) * (r + 1) <= x:
        r += 1
    return r


@njit(cache=True)
def largest_speed(lo, hi, periods, lim, at):
    """The largest whole v in [lo, hi] with periods v + E(v) <= lim (lo if none), in closed
    form: the largest break point k A T with A T k (2 periods + k - 1) / 2 <= lim (an integer
    square root, then a +-1 correction), then the linear segment above it."""
    if periods * hi + stop_units(hi, at) <= lim:
        return hi
    w = (2 * lim) // at  # k (k + 2 periods - 1) <= w
    b = 2 * periods - 1
    k = (isqrt(b * b + 4 * w) - b) // 2
    while (k + 1) * (k + 1 + b) <= w:
        k += 1
    while k > 0 and k * (k + b) > w:
        k -= 1
    v = (lim + at * (k * (k + 1) // 2)) // (periods + k)
    return v if v > lo else lo


@njit(cache=True)
def step_fixed(state, vmax: float, vmax_down: float, amax: float, dt_s: float) -> float:
    """:func:`scurve_step` in fixed point: every quantity a whole number (kept in the float
    state exactly, |x| < 2^53), the firmware's arithmetic."""
    vu, vd, at, rate = fixed_limits(vmax, vmax_down, amax, dt_s)
    n = int(state[11])
    p = int(state[0])
    v = int(state[1])
    tgt = int(state[6])
    rem = tgt - p
    acc_sign = 0
    if rem == 0 and v == 0:
        new_v = 0
        state[10] += 1.0
    else:
        if rem > 0:
            d = 1
        elif rem < 0:
            d = -1
        else:
            d = -1 if v > 0 else 1
        s = v * d
        dist = rem * d
        lim = (rate * dist) // 100  # 100 x speeds <= R dist  <=>  speeds <= lim
        vm = vu if d > 0 else vd
        last, since = state[2], state[3]
        if s < 0:  # moving away from the target: brake (acceleration toward it)
            if allowed(float(d), last, since, float(n)):
                hi = min(s + at, vm)
                new_s = largest_speed(0, hi, n + 1, lim, at) if hi > 0 else hi
            else:
                new_s = s
        elif s + stop_units(s, at) > lim:  # coasting on would overrun: brake
            if allowed(float(-d), last, since, float(n)):
                new_s = largest_speed(max(s - at, 0), s, 1, lim, at)
            else:
                new_s = s
        else:
            hi = min(s + at, vm)
            new_s = s
            if s > vm and allowed(float(-d), last, since, float(n)):
                new_s = max(vm, s - at)  # the speed cap came down (the governor): brake to it
            elif hi > s and allowed(float(d), last, since, float(n)):
                new_s = max(s, largest_speed(s, hi, n + 1, lim, at))
                if new_s == 0:  # at rest, closer than rule (a) resolves in whole speeds:
                    new_s = max(1, (rate + 199) // 200)  # creep (the least speed that moves)
        step = _div_round(100 * new_s, rate)
        if new_s >= 0 and step >= dist:
            dv = d * dist * rate - 100 * v  # the sign of (dist / T) d - v
            p = tgt
            new_v = 0
        else:
            dv = d * new_s - v
            p = p + d * step
            new_v = d * new_s
        acc_sign = 1 if dv > 0 else (-1 if dv < 0 else 0)
    if new_v == 0 and v != 0:
        acc_sign = -1 if v > 0 else 1
    if acc_sign != 0:
        state[2] = float(acc_sign)
        state[3] = 0.0
    else:
        state[3] += 1.0
    if p != int(state[0]) or new_v != 0:
        state[10] = 0.0
    state[0] = float(p)
    state[1] = float(new_v)
    # the window sum of the last N inner positions (exact)
    head = int(state[5])
    old = int(state[STATE_HEAD + head])
    state[STATE_HEAD + head] = float(p)
    total = int(state[4]) + p - old
    head += 1
    state[5] = 0.0 if head >= n else float(head)
    state[4] = float(total)
    if state[10] >= n:
        out_x100 = _div_round(tgt, 100)  # on the target: the target itself
    else:
        out_x100 = _div_round(total, 100 * n)  # the x100 reference (0.01 BIT)
    # velocity and acceleration of the exact average on the feed-forward's grid 1/R^2:
    # dS R / N units/s = dS R^3 / (1e4 N) grid steps; ddS R^4 / (1e4 N)
    ds = total - int(state[13])
    dds = ds - int(state[12])
    r2 = rate * rate
    v_g = _muldiv_round(ds, rate * r2, int(P_UNITS) * n)
    a_g = _muldiv_round(dds, r2 * r2, int(P_UNITS) * n)
    state[13] = float(total)
    state[12] = float(ds)
    state[8] = v_g / r2
    state[9] = a_g / r2
    out = out_x100 / 100.0
    state[7] = out
    return out
