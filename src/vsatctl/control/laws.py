"""The controllers' scalar laws of SPEC 6, compiled with numba (T = 0.01 s).

* P:    u = Kp e
* PI:   x(k+1) = x(k) + e(k);  u(k) = Kp e(k) + Ki T (e(k) + x(k)),  |x| <= acc_limit
* PID:  u(k) = Kp e(k) + Kd (e(k)/T - xD(k)) + Ki T (e(k) + xI(k)),
        xD(k+1) = e(k)/T,  xI(k+1) = xI(k) + e(k)  (Appendix B, eq. A2.7);
        optionally the differentiated error passes through a 2nd-order low-pass.
* Lead (and any second-order compensator): its difference equation.

Compiled once; the batch kernel (:mod:`vsatctl.sim.kernel.step`) calls them in its loop and
the controller classes of :mod:`.pid` call the same functions one value at a time.  Each
takes the fixed-point format ``fx`` (:func:`.fixedpoint.fixed_format`; scale 0: floating
point) and returns its output with the state after the sample.
"""

from __future__ import annotations

from .._jit import njit
from .filters import biquad_step
from .fixedpoint import acc_limit_q, clamp_int, coef_int, div_round, to_grid


@njit
def accumulate(acc, e, limit):
    """x(k+1) = x(k) + e(k), clamped to |x| <= limit (inf: no limit)."""
    a = acc + e
    return limit if a > limit else (-limit if a < -limit else a)


@njit
def p_step(kp, fx, e):
    """P: u = Kp e.  ``fx``: the fixed-point format (:func:`.fixedpoint.fixed_format`)."""
    if fx[0] == 0.0:
        return kp * e
    q = int(fx[1] * fx[1])
    return float(div_round(coef_int(kp, fx[0]) * to_grid(e, q), int(fx[0]) * q))


@njit
def pi_step(kp, kit, acc_limit, fx, e, acc):
    """PI: u = Kp e + Ki T (e + x); returns (u, x(k+1))."""
    if fx[0] == 0.0:
        u = kp * e + kit * (e + acc)
        return u, accumulate(acc, e, acc_limit)
    q = int(fx[1] * fx[1])
    eq, aq = to_grid(e, q), to_grid(acc, q)
    u = div_round(coef_int(kp, fx[0]) * eq + coef_int(kit, fx[0]) * (eq + aq), int(fx[0]) * q)
    return float(u), clamp_int(aq + eq, acc_limit_q(acc_limit, q)) / q


@njit
def pid_step(kp, kit, kd, acc_limit, fx, dt, e, acc, xd, has_lpf, lpf, lr1, lr2, ly1, ly2):
    """PID of Appendix B with the optional low-pass ``lpf`` = (b0, b1, b2, a1, a2) on the
    differentiated error; returns (u, x_I, x_D, d, lr1, lr2, ly1, ly2) after this sample.
    Fixed point: e/T is e x rate on the grid, the low-pass output whole counts/s."""
    if fx[0] == 0.0:
        d = e / dt - xd
        if has_lpf:
            d, lr1, lr2, ly1, ly2 = biquad_step(
                lpf[0], lpf[1], lpf[2], lpf[3], lpf[4], fx, d, lr1, lr2, ly1, ly2
            )
        u = kp * e + kd * d + kit * (e + acc)
        return u, accumulate(acc, e, acc_limit), e / dt, d, lr1, lr2, ly1, ly2
    rate = int(fx[1])
    q = rate * rate
    eq, aq = to_grid(e, q), to_grid(acc, q)
    dq = eq * rate - to_grid(xd, q)
    d = dq / q
    if has_lpf:
        d, lr1, lr2, ly1, ly2 = biquad_step(
            lpf[0], lpf[1], lpf[2], lpf[3], lpf[4], fx, d, lr1, lr2, ly1, ly2
        )
        dq = int(d) * q
    sc = fx[0]
    num = coef_int(kp, sc) * eq + coef_int(kd, sc) * dq + coef_int(kit, sc) * (eq + aq)
    u = div_round(num, int(sc) * q)
    aq = clamp_int(aq + eq, acc_limit_q(acc_limit, q))
    return float(u), aq / q, eq * rate / q, d, lr1, lr2, ly1, ly2


@njit
def lead_step(b0, b1, b2, a1, a2, fx, e, e1, e2, w1, w2):
    """Second-order difference equation u = b0 e + b1 e1 + b2 e2 - (a1 u1 + a2 u2) (the lead
    and any first- or second-order compensator); returns (u, e1, e2, u1, u2) after it.
    Floating point sums the feedback terms before subtracting them (an order of its own,
    kept bit for bit: :func:`.filters.biquad_step` subtracts them one by one); fixed point
    is the biquad's."""
    if fx[0] == 0.0:
        u = b0 * e + b1 * e1 + b2 * e2
        u = u - (a1 * w1 + a2 * w2)
        return u, e, e1, u, w1
    # fixed point: the filters' biquad on the integer grid, to the letter
    return biquad_step(b0, b1, b2, a1, a2, fx, e, e1, e2, w1, w2)
