"""The kernel's exact early exit: a row at rest whose every period repeats the last one (a
fixed point) has the rest of its run filled at once (:func:`vsatctl.sim.kernel.step.run_rows`,
:func:`~vsatctl.sim.kernel.metrics.metric_fill`).  Exact: every state column that decides the
future is compared bit for bit, and anything that still depends on time (a gust, noise, a
pending onset or force series, a moving reference, a stall stop to come) refuses it."""

from __future__ import annotations

import math

from ..._jit import njit
from .schema import N_DYNAMIC, P, S

__all__ = ["at_fixed_point", "shaper_settled"]


@njit(inline="always")
def shaper_settled(f, s):
    """The shaped reference is constant from here on (the raw one has been for longer than
    the shaper's history): always true without a shaper."""
    return f[P.SH_ON] == 0 or s[S.REF_AFTER] >= f[P.SH_LEN] + 1.0


@njit(inline="always")
def _same(a, b):
    if a != a:
        return b != b
    return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)


@njit(inline="always")
def at_fixed_point(f, s, prev, k, meas):
    """Whether period ``k`` left the row exactly where it found it and nothing ahead depends
    on time: then every later period repeats it (the rest of the run is filled exactly)."""
    for i in range(1, N_DYNAMIC):
        if not _same(s[i], prev[i]):
            return False
    t = k * f[P.PERIOD_S]
    if f[P.NOISE_BITS] != 0:
        return False  # a noisy reading never repeats
    if f[P.WIND_ON] != 0 and f[P.GUST_M_S] != 0:
        return False
    if t < f[P.ONSET_S] and (f[P.LOAD_KG] != 0 or f[P.WIND_ON] != 0):
        return False
    if k < f[P.FEXT_LEN]:
        return False
    if (f[P.TRAJECTORY] == 3 and s[S.TRAJ_DONE] == 0) or not shaper_settled(f, s):
        return False  # the S-curve or the shaper is still moving the reference
    stall_s = f[P.STALL_STOP_S]
    stalled = s[S.STALLED_AT_S] == s[S.STALLED_AT_S]
    if stall_s == stall_s and not stalled and abs(f[P.TARGET_BITS] - meas) >= 1.0:
        return False  # the stall stop would still fire
    return True
