"""Open-loop step identification of the actuator (SPEC section 9, thesis section 3.1).

The actuator alone, BITS(s)/bits(s) = c a / (s (s + a)), answers a PWM step of amplitude Amp
applied at t0 with (thesis eq. 3.8)::

    y(t) = (c Amp / a) (-1 + a tau + exp(-a tau)) + y(0),   tau = t - t0 >= 0

Two estimators are offered.

``thesis``
    Once the exponential has died out (after about five time constants, tau > 5/a) the
    response is the line y2 = O.Lm tau + O.Lc with slope O.Lm = c Amp and intercept
    O.Lc = y(0) - c Amp / a (eq. 3.10), hence c = O.Lm / Amp (eq. 3.11) and
    a = O.Lm / (y(0) - O.Lc) (eq. 3.12).  The linear part is found automatically: fit a line
    to the second half of the step, compute a, refit from tau = 5/a, and repeat until the
    start stops moving (the residual of the exponential there is exp(-5) = 0.7 % of
    c Amp / a, far below the potentiometer's 1-BIT resolution for the SF1200).  y(0) is the
    mean of the samples logged before the step (or the first sample when there are none).

``lsq``
    Non-linear least squares of eq. 3.8 over the whole response (scipy.optimize.curve_fit)
    with c, a and y(0) free; several runs are fitted jointly (shared c and a, one y(0) per run).
    The covariance gives 95 % confidence intervals (Student t).  It uses the transient too and
    is the better estimator; the thesis method is kept to reproduce Table 3-3.

Jeq and Beq follow from c a = KM Kamp Kin Kpot / (Rm Jeq) and a = Beq / Jeq (SPEC 5.1).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..errors import ConfigError, DataError
from ..profile import Profile
from .io import LogData
from .step_lsq import FIT_MAX_SAMPLES, fit_lsq
from .step_model import (
    LINEAR_AFTER_TAU,
    Method,
    OpenLoopResult,
    StepFit,
    StepLog,
    _ci,
    _mass_damping_ci,
    _mse,
    _pre_var,
    _t95,
    drive_gain,
    mass_damping,
    openloop_step_bits,
)

__all__ = [
    "FIT_MAX_SAMPLES",
    "LINEAR_AFTER_TAU",
    "MIN_TRAVEL_BITS",
    "Method",
    "OpenLoopResult",
    "StepFit",
    "StepLog",
    "drive_gain",
    "fit_lsq",
    "fit_thesis",
    "identify_openloop",
    "mass_damping",
    "openloop_step_bits",
    "step_from_log",
]


#: the least travel an open-loop step must show to identify c and a from it [BITS]
MIN_TRAVEL_BITS = 20.0


def step_from_log(
    log: LogData,
    *,
    pwm_bits: float | None = None,
    position_col: str = "position_bits",
    u_col: str = "u_bits",
    min_samples: int = 10,
) -> StepLog:
    """Cut the step out of a log.

    With a ``u_col`` column the step starts at the first sample with ``|u| > |Amp|/2`` and
    ends where u leaves the step value (the samples before it give y(0)); the amplitude
    ``pwm_bits`` defaults to the logged step value and must agree with it.  Without one the
    step is taken to start at the first sample and ``pwm_bits`` is required.

    Raises
    ------
    DataError
        No step in u, ``pwm_bits`` disagreeing with u, or too few samples in the step.
    """
    t = log.time_s
    y = log[position_col]
    src = log.source
    if log.has(u_col):
        u = log[u_col]
        big = np.abs(u) > 0.5 * (abs(pwm_bits) if pwm_bits else np.max(np.abs(u)))
        if not np.any(big) or np.max(np.abs(u)) == 0:
            raise DataError(f"{src}: column {u_col!r} never steps away from 0: no step to fit")
        k0 = int(np.argmax(big))
        u_step = float(np.median(u[k0 : k0 + 5]))
        if pwm_bits is None:
            pwm_bits = u_step
        elif abs(u_step - pwm_bits) > 0.5 + 0.01 * abs(pwm_bits):
            raise DataError(
                f"{src}: --pwm {pwm_bits:g} but column {u_col!r} steps to {u_step:g} "
                f"on line {log.line(k0)}"
            )
        off = np.nonzero(np.abs(u[k0:] - u_step) > 0.5 + 0.01 * abs(u_step))[0]
        k1 = k0 + int(off[0]) if off.size else len(t)
        pre = slice(0, k0)
        n_pre = k0
    else:
        if pwm_bits is None:
            raise DataError(
                f"{src}: no {u_col!r} column to read the step amplitude from; give --pwm"
            )
        k0, k1, pre, n_pre = 0, len(t), slice(0, 1), 0
    if pwm_bits == 0:
        raise ConfigError("pwm_bits must not be 0")
    if k1 - k0 < min_samples:
        raise DataError(
            f"{src}: the step has {k1 - k0} samples (lines {log.line(k0)}..{log.line(k1 - 1)}), "
            f"open-loop identification needs at least {min_samples}"
        )
    y0 = float(np.mean(y[pre][-20:])) if n_pre else float(y[0])
    moved = float(np.ptp(y[k0:k1]))
    if moved < MIN_TRAVEL_BITS:
        raise DataError(
            f"{src}: the position moves only {moved:g} BITS during the step (lines "
            f"{log.line(k0)}..{log.line(k1 - 1)}); an open-loop step needs the actuator to travel "
            f"(at least {MIN_TRAVEL_BITS:g} BITS) -- is the PWM inside the dead zone?"
        )
    return StepLog(
        source=src,
        tau_s=t[:k1] - t[k0],
        position_bits=np.asarray(y[:k1], dtype=float),
        amp_bits=float(pwm_bits),
        t0_s=float(t[k0]),
        y0_bits=y0,
        n_pre=n_pre,
    )


def fit_thesis(
    step: StepLog, profile: Profile, *, linear_from_s: float | None = None, max_iter: int = 20
) -> StepFit:
    """The thesis's slope/intercept method on one step (eqs. 3.10-3.12).

    Parameters
    ----------
    step : StepLog
    profile : Profile
        Supplies KM, Kamp, Kpot, Rm for Jeq and Beq.
    linear_from_s : float, optional
        Start of the linear part after the step [s].  Default: found automatically at
        ``LINEAR_AFTER_TAU / a`` by fixed-point iteration (see the module docstring).

    Raises
    ------
    DataError
        The response does not curve the way eq. 3.8 does (a <= 0), or the step ends before
        the linear part has enough samples.
    """
    tau, y = step.response
    y0 = step.y0_bits
    src = step.source
    min_lin = 5

    def line(start):
        # least-squares line over tau >= start: a tail of the (increasing) samples, fitted in
        # closed form on centred sums, so a million-sample step needs no copies of it
        k = int(np.searchsorted(tau, start - 1e-12, side="left"))
        n = tau.size - k
        if n < min_lin:
            raise DataError(
                f"{src}: the step ends {tau[-1]:.3g} s after it starts, but its linear part "
                f"starts at {start:.3g} s ({LINEAR_AFTER_TAU:g}/a): log a longer step"
            )
        x, yy = tau[k:], y[k:]
        xm, ym = float(np.mean(x)), float(np.mean(yy))
        dx = x - xm
        sxx = float(dx @ dx)
        slope = float(dx @ (yy - ym)) / sxx
        icpt = ym - slope * xm
        resid = (yy - ym) - slope * dx
        dof = n - 2
        s2 = float(resid @ resid / dof) if dof > 0 else float("nan")
        # (A^T A)^-1 of A = [x, 1], ordered (slope, intercept) as np.polyfit's cov
        cov = np.array([[1.0 / sxx, -xm / sxx], [-xm / sxx, 1.0 / n + xm * xm / sxx]])
        return slope, icpt, cov * s2, dof, s2

    def pole(slope, icpt):
        gap = y0 - icpt
        a = slope / gap if gap != 0 else float("nan")
        if not np.isfinite(a) or a <= 0:
            raise DataError(
                f"{src}: the linear part (slope {slope:.4g} BITS/s, intercept {icpt:.6g} BITS) "
                f"does not lie on the side of y(0) = {y0:.6g} BITS that eq. 3.8 requires; "
                "is this an open-loop step from rest?"
            )
        return a

    if linear_from_s is not None:
        start = float(linear_from_s)
        slope, icpt, cov, dof, s2 = line(start)
        a = pole(slope, icpt)
    else:
        start = 0.5 * float(tau[-1])
        dt = float(np.median(np.diff(tau)))
        for _ in range(max_iter):
            slope, icpt, cov, dof, s2 = line(start)
            a = pole(slope, icpt)
            new = LINEAR_AFTER_TAU / a
            if abs(new - start) < 0.5 * dt:
                start = new
                break
            start = new
        slope, icpt, cov, dof, s2 = line(start)
        a = pole(slope, icpt)
    amp = step.amp_bits
    c = slope / amp
    # Delta method: c = m / Amp, a = m / (y0 - b); y0's variance from the pre-step samples.
    # Without pre-step samples y(0) is one sample: its variance is the line's residual one.
    var_y0 = _pre_var(step) if step.n_pre else max(s2, 1.0 / 12.0)
    gap = y0 - icpt
    g_c = np.array([1 / amp, 0.0, 0.0])
    g_a = np.array([1 / gap, slope / gap**2, -slope / gap**2])
    full = np.zeros((3, 3))
    full[:2, :2] = cov
    full[2, 2] = var_y0
    sd_c = float(np.sqrt(g_c @ full @ g_c))
    sd_a = float(np.sqrt(g_a @ full @ g_a))
    cov_ca = np.array([[sd_c**2, g_c @ full @ g_a], [g_c @ full @ g_a, sd_a**2]])
    jeq, beq = mass_damping(c, a, profile)
    jci, bci = _mass_damping_ci(c, a, cov_ca, dof, profile)
    return StepFit(
        source=src,
        method="thesis",
        amp_bits=amp,
        c=float(c),
        a=float(a),
        y0_bits=y0,
        jeq_kg=jeq,
        beq_ns_per_m=beq,
        mse_bits2=_mse(step, c, a, y0),
        slope_bits_s=slope,
        intercept_bits=icpt,
        linear_from_s=float(start),
        linear_to_s=float(tau[-1]),
        c_ci95=_ci(c, sd_c, dof),
        a_ci95=_ci(a, sd_a, dof),
        jeq_ci95=jci,
        beq_ci95=bci,
        n_samples=int(tau.size),
    )


def identify_openloop(
    steps: Sequence[StepLog],
    profile: Profile,
    *,
    method: Method = "lsq",
    linear_from_s: float | None = None,
) -> OpenLoopResult:
    """Identify c, a, Jeq, Beq from one or several open-loop steps (SPEC 9).

    Parameters
    ----------
    steps : sequence of StepLog
        From :func:`step_from_log`; typically PWM 150 and 200 bits.
    profile : Profile
        Supplies the drive electronics for Jeq and Beq.
    method : {"lsq", "thesis"}
        ``lsq``: joint least squares (per-run fits in ``runs``).  ``thesis``: slope/intercept
        per run, averaged (Table 3-3).
    linear_from_s : float, optional
        Thesis method only: start of the linear part [s after the step]; default automatic.

    Returns
    -------
    OpenLoopResult
        The model gain ``c`` and pole ``a`` [1/s] of BITS(s)/bits(s) = c a / (s (s + a)),
        the equivalent mass ``jeq_kg`` [kg] and damping ``beq_ns_per_m`` [N s/m], the mean
        squared error ``mse_bits2`` [BITS^2], 95 % intervals, and the per-run fits
        ``runs``; ``profile_updates()`` gives the ``[actuator]`` fields to write.

    Raises
    ------
    ConfigError
        An unknown ``method``, or no step.
    DataError
        A step that cannot be fitted.

    Examples
    --------
    >>> from vsatctl import load_profile
    >>> from vsatctl.ident import synthetic
    >>> log = synthetic.openloop_step_log(c=1.5, a_per_s=20.0, pwm_bits=150, quantize=False)
    >>> r = identify_openloop([step_from_log(log)], load_profile())
    >>> round(r.c, 3), round(r.a, 2)
    (1.5, 20.0)
    """
    if method not in ("lsq", "thesis"):
        raise ConfigError(f"method must be one of lsq, thesis; got {method!r}")
    if not steps:
        raise ConfigError("identify_openloop needs at least one step")
    if method == "thesis":
        runs = tuple(fit_thesis(s, profile, linear_from_s=linear_from_s) for s in steps)
        c = float(np.mean([r.c for r in runs]))
        a = float(np.mean([r.a for r in runs]))
        n = len(runs)
        sd_c = np.sqrt(sum(((r.c_ci95[1] - r.c_ci95[0]) / 2 / _t95_or1(r)) ** 2 for r in runs)) / n
        sd_a = np.sqrt(sum(((r.a_ci95[1] - r.a_ci95[0]) / 2 / _t95_or1(r)) ** 2 for r in runs)) / n
        dof = sum(r.n_samples for r in runs) - 2 * n
        c_ci, a_ci = _ci(c, sd_c, dof), _ci(a, sd_a, dof)
        cov = np.diag([sd_c**2, sd_a**2])
        jci, bci = _mass_damping_ci(c, a, cov, dof, profile)
        mse = float(np.mean([_mse(s, c, a, r.y0_bits) for s, r in zip(steps, runs, strict=True)]))
    else:
        joint = fit_lsq(steps, profile)
        runs = tuple(fit_lsq([s], profile) for s in steps) if len(steps) > 1 else (joint,)
        c, a, mse = joint.c, joint.a, joint.mse_bits2
        c_ci, a_ci, jci, bci = joint.c_ci95, joint.a_ci95, joint.jeq_ci95, joint.beq_ci95
    jeq, beq = mass_damping(c, a, profile)
    return OpenLoopResult(
        method=method,
        c=c,
        a=a,
        jeq_kg=jeq,
        beq_ns_per_m=beq,
        mse_bits2=mse,
        c_ci95=c_ci,
        a_ci95=a_ci,
        jeq_ci95=jci,
        beq_ci95=bci,
        runs=runs,
    )


def _t95_or1(run: StepFit) -> float:
    q = _t95(run.n_samples - 2)
    return q if np.isfinite(q) else 1.0
