"""The time-optimal bound of a move on the simulator's own plant (issue 24, item 4).

The plant is the kernel's, row for row: the scenario's model (actuator, linearised, nonlinear
or flexible), gravity through the linkage, the friction band and the screw's lock, loads, the
end stops, under the drive's limit (saturation, current limit).  The controller is replaced by
the input that no controller can beat.

Why one switch.  On the rigid axis x'' = (F_bit u - friction(x, v) + G(x) - 1/2 M'(x) v^2) /
M(x) with |u| <= u_max, friction opposing the motion: in the phase plane v dv/dx =
x''(x, v, u) is increasing in u, so (comparison theorem) full drive from rest gives the
largest speed any admissible input reaches at each position on the way, and full reverse
drive, integrated backwards from the target at rest, the largest speed from which the axis
can still stop there.  The move time is the integral of dx / v, least along the lower
envelope of those two curves: full drive, one switch where they cross, full reverse until
rest (bang-bang, Pontryagin).  The search is therefore one-dimensional: the switch time,
found by bisection on where the braked axis comes to rest, at the plant step's resolution
(the plant is integrated in steps of h = T / n_sub; the forces that depend on the pose are
frozen per controller period, as in the kernel).

To a band: the reading must enter +-band and stay there; the earliest is the trajectory
that brakes to rest at the far edge, counted from when it crosses the near edge (the reading
rounds: the edges are widened by half a BIT).  The loop's delay, sampling and settling logic
only add to either figure, so ``time_ratio = settling / bound >= 1``.
"""

from __future__ import annotations

import math

from ..._jit import njit
from .drive import current_limited
from .schema import P, S
from .step import _external_force, _lock, plant_decay, plant_substeps

__all__ = ["bang_bang_row"]


@njit
def _drive(f, u, v):
    """The drive [bits] the chain applies for the command ``u`` at stroke speed ``v`` [m/s]:
    saturated, then through the current limiter (the back-EMF shifts it by KM v / Kamp)."""
    if f[P.SATURATION] != 0:
        u_max = f[P.U_MAX_BITS]
        u = u_max if u > u_max else (-u_max if u < -u_max else u)
    if f[P.CURRENT_LIMIT] != 0:
        u = current_limited(u, f[P.EMF_BITS_S_PER_M] * v, f[P.I_LIM_BITS])
    return u


@njit
def _run(f, s0, fext, n_switch, near_bits, max_periods):
    """Full drive towards the target for ``n_switch`` plant steps, then full reverse until
    the axis stops or turns.  Returns (time at rest [s], position at rest [BITS], time the
    axis first crossed ``near_bits`` [s], NaN: never)."""
    s = s0.copy()
    target, start = f[P.TARGET_BITS], f[P.START_BITS]
    sgn = 1.0 if target >= start else -1.0
    u_lim = f[P.U_MAX_BITS] if f[P.SATURATION] != 0 else 1e9
    n_sub = int(f[P.N_SUB])
    tc, h, bpm = f[P.PERIOD_S], f[P.PLANT_DT_S], f[P.BITS_PER_M]
    entered = math.nan
    n = 0
    braking = n_switch <= 0
    for k in range(max_periods):
        t = k * tc
        external = f[P.F_STATIC_N]
        if f[P.X_DEP] != 0:
            external += _external_force(f, s, s[S.X], t)
        n_f = int(f[P.FEXT_LEN])
        if n_f > 0 and k < n_f:
            external += fext[int(f[P.FEXT_OFF]) + k]
        _lock(f, s, external)
        decay = plant_decay(f, s)
        v0 = s[S.V]  # the drive chain's limits are the period's (as in the kernel)
        for _ in range(n_sub):
            if not braking and n >= n_switch:
                braking = True
            u = _drive(f, -sgn * u_lim if braking else sgn * u_lim, v0)
            plant_substeps(f, s, f[P.F_BIT_N] * u + external, decay, 1)
            n += 1
            y = s[S.X] * bpm
            if entered != entered and (y - near_bits) * sgn >= 0.0:
                entered = n * h
            if braking and s[S.V] * sgn <= 0.0:
                return n * h, y, entered
    return math.nan, s[S.X] * bpm, entered


@njit
def bang_bang_row(f, s0, fext, far_bits, near_bits, max_periods):
    """The one-switch move of row ``f`` (from its initial state ``s0``) that comes to rest at
    ``far_bits``: returns (time at rest [s], time it crossed ``near_bits`` [s], switch time
    [s]); NaN where full drive cannot reach ``far_bits`` within ``max_periods``."""
    start = f[P.START_BITS]
    sgn = 1.0 if f[P.TARGET_BITS] >= start else -1.0
    h = f[P.PLANT_DT_S]
    if (far_bits - start) * sgn <= 0.0:
        return 0.0, 0.0, 0.0
    lo, hi = 0, 1
    t_hi, y_hi, e_hi = _run(f, s0, fext, hi, near_bits, max_periods)
    while (y_hi - far_bits) * sgn < 0.0:  # double the switch until the stop passes far
        lo = hi
        hi *= 2
        if hi * h > max_periods * f[P.PERIOD_S]:
            return math.nan, math.nan, math.nan
        t_hi, y_hi, e_hi = _run(f, s0, fext, hi, near_bits, max_periods)
    t_lo = _run(f, s0, fext, lo, near_bits, max_periods)[0]
    while hi - lo > 1:  # the stop is monotone in the switch: bisect to one plant step
        mid = (lo + hi) // 2
        t_m, y_m, e_m = _run(f, s0, fext, mid, near_bits, max_periods)
        if (y_m - far_bits) * sgn < 0.0:
            lo, t_lo = mid, t_m
        else:
            hi, e_hi = mid, e_m
    # between the two switches one plant step apart the optimum lies: the time at rest grows
    # with the switch (the earlier one, stopping short of far, is below the optimum), the
    # time the near edge is crossed falls with it (the later one, stopping past far, is)
    return t_lo, e_hi, lo * h
