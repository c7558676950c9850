"""Least-squares identification of open-loop steps (the ``lsq`` estimator of :mod:`.step`).

Non-linear least squares of eq. 3.8 over the whole response (scipy.optimize.curve_fit) with
c, a and y(0) free; several runs are fitted jointly (shared c and a, one y(0) per run), long
logs averaged in bins of consecutive samples.  It starts from the thesis method's values
(:func:`.step.fit_thesis`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy import optimize

from ..errors import ConfigError, DataError
from ..profile import Profile
from .step_model import (
    _NAN2,
    LINEAR_AFTER_TAU,
    StepFit,
    StepLog,
    _ci,
    _mass_damping_ci,
    _mse,
    mass_damping,
    openloop_step_bits,
)


def _initial_guess(step: StepLog, profile: Profile) -> tuple[float, float]:
    tau_b, y_b, _ = _bin_step(step, FIT_MAX_SAMPLES)
    if tau_b.size < step.tau_s.size:  # a long step: the thesis start from its bin means
        step = StepLog(
            step.source,
            tau_b,
            y_b,
            step.amp_bits,
            step.t0_s,
            step.y0_bits,
            int(np.count_nonzero(tau_b < 0)),
        )
    from .step import fit_thesis  # the thesis method's start (it imports this module)

    try:
        f = fit_thesis(step, profile)
        if np.isfinite(f.c) and np.isfinite(f.a) and f.a > 0 and f.c > 0:
            return f.c, f.a
    except DataError:
        pass
    tau, y = step.response
    slope = np.polyfit(tau[tau >= 0.5 * tau[-1]], y[tau >= 0.5 * tau[-1]], 1)[0]
    return max(abs(slope / step.amp_bits), 1e-6), 10.0 / max(tau[-1], 1e-3)


#: Most samples the least-squares fit uses for one step (several steps share 4x this).  A
#: longer log (100 kHz) is averaged over bins of consecutive samples, pre-step and response
#: apart, each bin weighted by its count: the fit keeps the information of every sample, and
#: the bias of averaging a curve, y'' w^2 / 24 for bins of width w, is below 2e-4 BITS for
#: the SF1200 (y'' <= c Amp a = 4500 BITS/s^2, w = 1 ms for a 20 s step), far below the
#: potentiometer's 1 BIT.
FIT_MAX_SAMPLES = 20000


def _bin_means(x: np.ndarray, k: int) -> np.ndarray:
    n = x.size // k * k
    head = x[:n].reshape(-1, k).mean(axis=1)
    return np.r_[head, x[n:].mean()] if x.size > n else head


def _bin_step(step: StepLog, max_samples: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(tau, y, counts) of a step, averaged in bins so that at most ``max_samples`` remain."""
    tau, y = step.tau_s, step.position_bits
    k = int(np.ceil(tau.size / max_samples))
    if k <= 1:
        return tau, y, np.ones(tau.size)
    out_t, out_y, out_n = [], [], []
    for m in (tau < 0, tau >= 0):
        tt, yy = tau[m], y[m]
        if tt.size == 0:
            continue
        counts = np.full(tt.size // k, float(k))
        if tt.size % k:
            counts = np.r_[counts, float(tt.size % k)]
        out_t.append(_bin_means(tt, k))
        out_y.append(_bin_means(yy, k))
        out_n.append(counts)
    return np.concatenate(out_t), np.concatenate(out_y), np.concatenate(out_n)


def fit_lsq(steps: Sequence[StepLog], profile: Profile) -> StepFit:
    """Joint non-linear least squares of eq. 3.8 over one or several steps.

    c and a are shared, y(0) is free per run; pre-step samples (tau < 0) enter the fit as the
    constant y(0).  Returns a :class:`StepFit` (for several runs its ``source`` lists them,
    ``amp_bits``/``slope``/``intercept`` are those of the first run, and ``mse_bits2`` is
    pooled over every response sample).

    Raises
    ------
    DataError
        The fit does not converge or gives a non-positive c or a.
    """
    if not steps:
        raise ConfigError("fit_lsq needs at least one step")
    guesses = [_initial_guess(s, profile) for s in steps]
    c0 = float(np.median([g[0] for g in guesses]))
    a0 = float(np.median([g[1] for g in guesses]))
    per_step = max(FIT_MAX_SAMPLES // len(steps), 1000)
    binned = [_bin_step(s, per_step) for s in steps]
    taus = [b[0] for b in binned]
    ys = [b[1] for b in binned]
    sigma_all = np.concatenate([1.0 / np.sqrt(b[2]) for b in binned])
    sizes = [t.size for t in taus]
    idx = np.repeat(np.arange(len(steps)), sizes)
    tau_all = np.concatenate(taus)
    amp_all = np.repeat([s.amp_bits for s in steps], sizes)
    y_all = np.concatenate(ys)
    n_raw = sum(s.tau_s.size for s in steps)

    def model(_x, c, a, *y0s):
        return openloop_step_bits(
            tau_all, c=c, a_per_s=a, amp_bits=amp_all, y0_bits=np.asarray(y0s)[idx]
        )

    p0 = [c0, a0, *(s.y0_bits for s in steps)]
    lo = [1e-9, 1e-6, *([-np.inf] * len(steps))]
    hi = [np.inf, 1e6, *([np.inf] * len(steps))]
    names = ", ".join(s.source for s in steps)
    try:
        popt, pcov = optimize.curve_fit(
            model,
            tau_all,
            y_all,
            p0=p0,
            sigma=sigma_all,
            bounds=(lo, hi),
            x_scale="jac",
            max_nfev=20000,
        )
    except (RuntimeError, ValueError) as err:
        raise DataError(f"{names}: least-squares fit of eq. 3.8 failed ({err})") from None
    c, a = float(popt[0]), float(popt[1])
    dof = n_raw - popt.size
    sd = np.sqrt(np.clip(np.diag(pcov), 0, None)) if np.all(np.isfinite(pcov)) else None
    c_ci = _ci(c, sd[0], dof) if sd is not None else _NAN2
    a_ci = _ci(a, sd[1], dof) if sd is not None else _NAN2
    jeq, beq = mass_damping(c, a, profile)
    jci, bci = _mass_damping_ci(c, a, pcov[:2, :2] if sd is not None else None, dof, profile)
    # the error of the fit over every logged response sample (not the bin means)
    sq = [
        _mse(st, c, a, float(y0)) * np.count_nonzero(st.tau_s >= 0)
        for st, y0 in zip(steps, popt[2:], strict=True)
    ]
    n_resp = sum(int(np.count_nonzero(st.tau_s >= 0)) for st in steps)
    mse = float(sum(sq) / n_resp)
    first = steps[0]
    y0_first = float(popt[2])
    return StepFit(
        source=names,
        method="lsq",
        amp_bits=first.amp_bits,
        c=c,
        a=a,
        y0_bits=y0_first,
        jeq_kg=jeq,
        beq_ns_per_m=beq,
        mse_bits2=mse,
        slope_bits_s=c * first.amp_bits,
        intercept_bits=y0_first - c * first.amp_bits / a,
        linear_from_s=LINEAR_AFTER_TAU / a,
        linear_to_s=float(first.tau_s[-1]),
        c_ci95=c_ci,
        a_ci95=a_ci,
        jeq_ci95=jci,
        beq_ci95=bci,
        n_samples=n_resp,
    )
