"""The step metrics of the closed loop (:func:`vsatctl.sim.run.result.step_metrics`), folded in
on line one period at a time by the batch kernel (:mod:`.kernel`): the accumulators live in
the row's state (schema.STATE ``m_*``), :func:`metric_finish` turns them into the columns of
schema.METRICS when the row's run is complete."""

from __future__ import annotations

import math

from ..._jit import njit
from ...plant.body import crank_angle, pose
from .schema import SIG, M, P, S

__all__ = ["metric_fill", "metric_finish", "metric_reset", "metric_update"]


@njit
def metric_reset(s):
    s[S.M_REL_MAX] = -math.inf
    s[S.M_I_LO] = s[S.M_I_HI] = s[S.M_LAST_OUT] = -1.0
    s[S.M_REL0] = s[S.M_OUT_LAST] = s[S.M_DEF_MAX] = 0.0
    s[S.M_Y_MIN] = math.inf
    s[S.M_Y_MAX] = -math.inf
    s[S.M_PEAK_U] = s[S.M_PEAK_UA] = s[S.M_N_SAT] = s[S.M_Y] = 0.0
    s[S.M_LAST_OUT_ABS] = -1.0
    s[S.M_OUT_LAST_ABS] = s[S.M_PEAK_V] = s[S.M_N_STOP] = s[S.M_FH_MAX] = 0.0
    s[S.M_N_INHIBIT] = 0.0
    s[S.M_B_MAX] = s[S.M_B_OUT_LAST] = 0.0
    s[S.M_B_LAST_OUT] = -1.0
    s[S.M_B_HI] = -math.inf
    s[S.M_B_LO] = math.inf
    s[S.M_I_PEAK] = s[S.M_I2_SUM] = s[S.M_N] = s[S.M_TEMP_C] = s[S.M_TEMP_MAX_C] = 0.0


@njit(inline="always")
def _crank_deg(f, bits):
    """theta1 [deg] at the reading ``bits`` (elevation = theta1 + a constant)."""
    ct, st, _, _ = pose(
        bits / f[P.BITS_PER_M], f[P.CHASSIS_M], f[P.CRANK_M], f[P.L0_M], f[P.COS_T0],
        f[P.SIN_T0], f[P.C1_M], f[P.C2_M],
    )  # fmt: skip
    th1 = crank_angle(ct, st)
    return th1 * (180.0 / math.pi)


@njit(inline="always")
def _band(f, move):
    if move != 0:
        return max(f[P.BAND_PCT] / 100.0 * abs(move), 0.5)
    return 0.5


@njit(inline="always")
def _progress(f, s, k, y):
    """The move's progress at period ``k`` (reading ``y``): the first period's, the largest,
    and the periods the rise thresholds are first reached; returns the move [BITS]."""
    start = f[P.START_BITS]
    move = f[P.TARGET_BITS] - start
    if move != 0:
        sgn = 1.0 if move > 0 else -1.0
        rel = (y - start) * sgn / abs(move)
        if k == 0:
            s[S.M_REL0] = rel
        if rel > s[S.M_REL_MAX]:
            s[S.M_REL_MAX] = rel
        if s[S.M_I_LO] < 0 and rel >= f[P.RISE_LO]:
            s[S.M_I_LO] = k
        if s[S.M_I_HI] < 0 and rel >= f[P.RISE_HI]:
            s[S.M_I_HI] = k
    return move


@njit(inline="always")
def metric_update(f, s, k, sig):
    """Fold period ``k``'s signals into the row's metric accumulators (:func:`metric_fill`
    of that one period)."""
    metric_fill(f, s, k, k + 1, sig)


@njit(inline="always")
def metric_fill(f, s, k0, k1, sig):
    """Fold the periods ``k0 .. k1 - 1`` into the metric accumulators, their signals
    ``sig``'s in every one of them (only the time k T advances: one period, or a row at an
    exact fixed point), in O(1): the maxima and minima repeat (one update is all of them),
    the counters add the number of periods (whole numbers: exact), the "last period out of
    the band" is the last one, and the time windows (k T is monotone in k) hold some of the
    periods or none."""
    if k1 <= k0:
        return
    target = f[P.TARGET_BITS]
    y = sig[SIG.POSITION_BITS]
    move = _progress(f, s, k0, y)  # the first of the periods decides (the rest repeat it)
    out_now = abs(y - target) > _band(f, move)
    if out_now:
        s[S.M_LAST_OUT] = k1 - 1
    s[S.M_OUT_LAST] = 1.0 if out_now else 0.0
    tc = f[P.PERIOD_S]
    t_first, t_last = k0 * tc, (k1 - 1) * tc
    if t_last >= (f[P.N_STEPS] - 1) * tc - f[P.RESIDUAL_WINDOW_S]:
        s[S.M_Y_MIN] = min(s[S.M_Y_MIN], y)
        s[S.M_Y_MAX] = max(s[S.M_Y_MAX], y)
        s[S.M_DEF_MAX] = max(s[S.M_DEF_MAX], abs(sig[SIG.FEEDHORN_DEFLECTION_MM]))
    out_abs = abs(y - target) > f[P.BAND_ABS_BITS]
    if out_abs:
        s[S.M_LAST_OUT_ABS] = k1 - 1
    s[S.M_OUT_LAST_ABS] = 1.0 if out_abs else 0.0
    n = float(k1 - k0)
    if abs(y - target) > f[P.INHIBIT_ABS_BITS]:
        s[S.M_N_INHIBIT] += n
    s[S.M_PEAK_V] = max(s[S.M_PEAK_V], abs(sig[SIG.VELOCITY_BITS_S]))
    xs = sig[SIG.STROKE_M]
    if xs <= f[P.X_LO_M] or xs >= f[P.X_HI_M]:
        s[S.M_N_STOP] += n
    pe = f[P.PLAN_END_S]
    pe_end = pe + f[P.RESIDUAL_WINDOW_S]
    if pe <= t_last and t_first <= pe_end:
        kk = k0  # the first period at or after the plan's end: in the window or none is
        if t_first < pe:
            kk = min(max(int(pe / tc) - 2, k0), k1 - 1)
            while kk > k0 and (kk - 1) * tc >= pe:
                kk -= 1
            while kk < k1 - 1 and kk * tc < pe:
                kk += 1
        t = kk * tc
        if pe <= t <= pe_end:
            s[S.M_FH_MAX] = max(s[S.M_FH_MAX], abs(sig[SIG.FEEDHORN_DEFLECTION_MM]))
    au = abs(sig[SIG.U_CALCULATED_BITS])
    s[S.M_PEAK_U] = max(s[S.M_PEAK_U], au)
    if au > f[P.U_MAX_BITS] and f[P.SATURATION] != 0:
        s[S.M_N_SAT] += n
    s[S.M_PEAK_UA] = max(s[S.M_PEAK_UA], abs(sig[SIG.U_APPLIED_BITS]))
    s[S.M_Y] = y
    _boresight(f, s, k1, sig[SIG.BEAM_BITS] - target, move, out_abs)
    _current(f, s, n, sig[SIG.CURRENT_A])


@njit(inline="always")
def _current(f, s, n, i):
    """Fold ``n`` periods of the armature current ``i`` [A]: its peak, its square's sum, and
    the winding's rise, T <- T d + g i^2 each period (d = exp(-T / tau), g = Rth Rm (1 - d)),
    over n periods at once in closed form (the rise is monotone between its two ends)."""
    i2 = i * i
    s[S.M_I_PEAK] = max(s[S.M_I_PEAK], abs(i))
    s[S.M_I2_SUM] += n * i2
    s[S.M_N] += n
    d = f[P.TH_DECAY]
    steady = f[P.TH_GAIN] * i2 / (1.0 - d) if d < 1.0 else 0.0
    temp = steady + (s[S.M_TEMP_C] - steady) * d**n
    s[S.M_TEMP_C] = temp
    s[S.M_TEMP_MAX_C] = max(s[S.M_TEMP_MAX_C], temp)


@njit(inline="always")
def _boresight(f, s, k1, off, move, reading_out):
    """Fold the beam's offset from the target ``off`` [BITS] (beam_bits - target) of the
    periods up to ``k1 - 1``: how far beyond the target it went, its last period out of the
    absolute band, and its extremes since the reading was last out of that band
    (``reading_out``: this period's reading is)."""
    if move != 0:
        beyond = off if move > 0 else -off
        s[S.M_B_MAX] = max(s[S.M_B_MAX], beyond)
    out_b = abs(off) > f[P.BAND_ABS_BITS]
    if out_b:
        s[S.M_B_LAST_OUT] = k1 - 1
    s[S.M_B_OUT_LAST] = 1.0 if out_b else 0.0
    s[S.M_B_LAST] = off
    if reading_out:
        s[S.M_B_HI], s[S.M_B_LO] = -math.inf, math.inf
    else:
        s[S.M_B_HI] = max(s[S.M_B_HI], off)
        s[S.M_B_LO] = min(s[S.M_B_LO], off)


@njit(inline="always")
def _settling_s(out_at_end, last_out, tc):
    """Settling time [s] into a band: NaN if the run ended outside it, 0 if it never left
    it, else the end of the last period outside it (``last_out`` its index)."""
    if out_at_end != 0:
        return math.nan
    return 0.0 if last_out < 0 else (int(last_out) + 1) * tc


@njit
def metric_finish(f, s, o):
    """The step metrics of a finished row (columns of schema.METRICS) into ``o``."""
    start, target = f[P.START_BITS], f[P.TARGET_BITS]
    tc = f[P.PERIOD_S]
    move = target - start
    if move != 0:
        i_lo, i_hi = int(s[S.M_I_LO]), int(s[S.M_I_HI])
        o[M.OVERSHOOT_PCT] = max(0.0, s[S.M_REL_MAX] - 1.0) * 100.0
        peak = start + max(1.0, s[S.M_REL_MAX]) * move
        o[M.OVERSHOOT_DEG] = abs(_crank_deg(f, peak) - _crank_deg(f, target))
        jl = i_lo if i_lo >= 0 else 0
        jh = i_hi if i_hi >= 0 else 0
        ok_lo = i_lo >= 0 or s[S.M_REL0] >= f[P.RISE_LO]
        ok_hi = i_hi >= 0 or s[S.M_REL0] >= f[P.RISE_HI]
        o[M.RISE_TIME_S] = jh * tc - jl * tc if (ok_hi and ok_lo) else math.nan
    else:
        o[M.OVERSHOOT_PCT] = math.nan
        o[M.OVERSHOOT_DEG] = math.nan
        o[M.RISE_TIME_S] = math.nan
    o[M.SETTLING_TIME_S] = _settling_s(s[S.M_OUT_LAST], s[S.M_LAST_OUT], tc)
    o[M.SETTLING_ABS_S] = _settling_s(s[S.M_OUT_LAST_ABS], s[S.M_LAST_OUT_ABS], tc)
    y = s[S.M_Y]
    settled = s[S.M_OUT_LAST] == 0
    o[M.SETTLED] = 1.0 if settled else 0.0
    o[M.FINAL_ERROR_BITS] = target - y
    o[M.FINAL_ERROR_DEG] = _crank_deg(f, target) - _crank_deg(f, y)
    o[M.STEADY_STATE_ERROR_BITS] = target - y if settled else math.nan
    o[M.PEAK_SPEED_BITS_S] = s[S.M_PEAK_V]
    o[M.END_STOP_S] = s[S.M_N_STOP] * tc
    o[M.INHIBIT_S] = s[S.M_N_INHIBIT] * tc
    flexible = f[P.PLANT] == 3  # the feedhorn figures of a rigid plant: NaN (null, n/a)
    o[M.FEEDHORN_RESIDUAL_MM] = s[S.M_FH_MAX] * f[P.FH_MM_PER_MM] if flexible else math.nan
    o[M.FEEDHORN_RESIDUAL_DEG] = s[S.M_FH_MAX] * f[P.FH_DEG_PER_MM] if flexible else math.nan
    o[M.FINAL_BITS] = y
    o[M.PEAK_U_BITS] = s[S.M_PEAK_U]
    o[M.PEAK_U_APPLIED_BITS] = s[S.M_PEAK_UA]
    o[M.SATURATED_S] = s[S.M_N_SAT] * tc
    o[M.RESIDUAL_OSCILLATION_BITS] = s[S.M_Y_MAX] - s[S.M_Y_MIN]
    o[M.RESIDUAL_DEFLECTION_MM] = s[S.M_DEF_MAX] if flexible else math.nan
    o[M.STALLED_AT_S] = s[S.STALLED_AT_S]
    _boresight_finish(f, s, o, move, tc)
    o[M.PEAK_CURRENT_A] = s[S.M_I_PEAK]
    o[M.RMS_CURRENT_A] = math.sqrt(s[S.M_I2_SUM] / s[S.M_N]) if s[S.M_N] > 0 else math.nan
    o[M.WINDING_TEMP_RISE_C] = s[S.M_TEMP_MAX_C]


@njit(inline="always")
def _deg_off(f, target, off):
    """|elevation(target + off) - elevation(target)| [deg] (exact kinematics)."""
    return abs(_crank_deg(f, target + off) - _crank_deg(f, target))


@njit(inline="always")
def _boresight_finish(f, s, o, move, tc):
    """The boresight metrics: overshoot (NaN for no move), the residual (NaN unless the
    reading ended settled in +-band_deg) and the settling time, in degrees of elevation."""
    target = f[P.TARGET_BITS]
    if move != 0:
        beyond = s[S.M_B_MAX] if move > 0 else -s[S.M_B_MAX]
        o[M.BORESIGHT_OVERSHOOT_DEG] = _deg_off(f, target, beyond)
    else:
        o[M.BORESIGHT_OVERSHOOT_DEG] = math.nan
    if s[S.M_OUT_LAST_ABS] == 0 and s[S.M_B_HI] >= s[S.M_B_LO]:
        hi = _deg_off(f, target, s[S.M_B_HI])
        lo = _deg_off(f, target, s[S.M_B_LO])
        o[M.BORESIGHT_RESIDUAL_DEG] = max(hi, lo)
    else:
        o[M.BORESIGHT_RESIDUAL_DEG] = math.nan
    o[M.BORESIGHT_SETTLING_S] = _settling_s(s[S.M_B_OUT_LAST], s[S.M_B_LAST_OUT], tc)
    o[M.BORESIGHT_FINAL_ERROR_DEG] = _crank_deg(f, target) - _crank_deg(f, target + s[S.M_B_LAST])
