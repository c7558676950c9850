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
from dataclasses import asdict, dataclass
from typing import Literal

import numpy as np
from scipy import optimize, stats

from ..errors import ConfigError, DataError
from ..profile import Profile
from ..units import UnitChain
from .io import LogData

Method = Literal["lsq", "thesis"]

#: Start of the linear part, in time constants 1/a after the step (thesis: "approximately
#: five time constants later, the rest of the response is linear").
LINEAR_AFTER_TAU = 5.0
_NAN2 = (float("nan"), float("nan"))


def openloop_step_bits(time_s, *, c: float, a_per_s: float, amp_bits: float, y0_bits=0.0, t0_s=0.0):
    """Eq. 3.8: actuator position [BITS] for a PWM step of ``amp_bits`` applied at ``t0_s``.

    Before the step the position is ``y0_bits``.  Vectorised over ``time_s``.
    """
    t = np.asarray(time_s, dtype=float)
    tau = np.maximum(t - t0_s, 0.0)
    x = a_per_s * tau
    y = y0_bits + c * amp_bits / a_per_s * (x + np.expm1(-x))  # -1 + x + e^-x without loss
    return float(y) if np.ndim(y) == 0 else y


def drive_gain(profile: Profile) -> float:
    """KM Kamp Kin Kpot / Rm [BITS kg / (bit s^2)]: c a Jeq for the profile's electronics."""
    u = UnitChain.from_profile(profile)
    return u.newtons_per_bit * u.bits_per_m


def mass_damping(c: float, a_per_s: float, profile: Profile) -> tuple[float, float]:
    """Jeq [kg] and Beq [N s/m] from c and a: Jeq = K / (c a), Beq = a Jeq = K / c (SPEC 5.1)."""
    k = drive_gain(profile)
    return k / (c * a_per_s), k / c


def _mass_damping_ci(c, a, cov_ca, dof, profile):
    """95 % intervals of Jeq and Beq by the delta method on (c, a)."""
    if cov_ca is None or not np.all(np.isfinite(cov_ca)):
        return _NAN2, _NAN2
    jeq, beq = mass_damping(c, a, profile)
    gj = np.array([-jeq / c, -jeq / a])
    gb = np.array([-beq / c, 0.0])
    q = _t95(dof)
    sj = float(np.sqrt(max(gj @ cov_ca @ gj, 0.0)))
    sb = float(np.sqrt(max(gb @ cov_ca @ gb, 0.0)))
    return (jeq - q * sj, jeq + q * sj), (beq - q * sb, beq + q * sb)


def _t95(dof) -> float:
    return float(stats.t.ppf(0.975, dof)) if dof and dof > 0 else float("nan")


def _ci(value, sd, dof):
    q = _t95(dof)
    return (float(value - q * sd), float(value + q * sd))


@dataclass(frozen=True)
class StepLog:
    """One open-loop step: samples relative to the step (``tau_s`` < 0 before it)."""

    source: str
    tau_s: np.ndarray
    position_bits: np.ndarray
    amp_bits: float
    t0_s: float
    y0_bits: float  # mean of the pre-step samples (the first sample when there are none)
    n_pre: int

    @property
    def response(self) -> tuple[np.ndarray, np.ndarray]:
        """The samples from the step on (views: tau increases, so they are a tail)."""
        k = int(np.searchsorted(self.tau_s, 0.0, side="left"))
        return self.tau_s[k:], self.position_bits[k:]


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


@dataclass(frozen=True)
class StepFit:
    """Identified actuator model from one run (or the joint result of several).

    ``slope_bits_s`` and ``intercept_bits`` are the thesis's O.Lm and O.Lc (for ``lsq`` they
    are computed from the fitted c, a, y(0)).  ``mse_bits2`` is the mean squared difference
    between the logged response (tau >= 0) and eq. 3.8 with the identified values.
    """

    source: str
    method: str
    amp_bits: float
    c: float
    a: float
    y0_bits: float
    jeq_kg: float
    beq_ns_per_m: float
    mse_bits2: float
    slope_bits_s: float
    intercept_bits: float
    linear_from_s: float
    linear_to_s: float
    c_ci95: tuple[float, float]
    a_ci95: tuple[float, float]
    jeq_ci95: tuple[float, float]
    beq_ci95: tuple[float, float]
    n_samples: int

    @property
    def time_constant_s(self) -> float:
        return 1.0 / self.a

    def to_dict(self) -> dict:
        d = asdict(self)
        d["time_constant_s"] = self.time_constant_s
        return d


@dataclass(frozen=True)
class OpenLoopResult:
    """Combined identification of one or several open-loop steps.

    ``thesis``: c and a are the averages of the runs (as Table 3-3), Jeq and Beq follow from
    them, and ``mse_bits2`` is the average over the runs of the mean squared error of eq. 3.8
    with the averaged values.  ``lsq``: the joint fit (shared c and a).  The 95 % intervals of
    the averaged thesis values reflect the noise within each run only, not the spread
    between runs (``runs`` shows that).
    """

    method: str
    c: float
    a: float
    jeq_kg: float
    beq_ns_per_m: float
    mse_bits2: float
    c_ci95: tuple[float, float]
    a_ci95: tuple[float, float]
    jeq_ci95: tuple[float, float]
    beq_ci95: tuple[float, float]
    runs: tuple[StepFit, ...]

    def to_dict(self) -> dict:
        return {
            "method": self.method,
            "c": self.c,
            "a": self.a,
            "jeq_kg": self.jeq_kg,
            "beq_ns_per_m": self.beq_ns_per_m,
            "mse_bits2": self.mse_bits2,
            "time_constant_s": 1.0 / self.a,
            "ci95": {
                "c": list(self.c_ci95),
                "a": list(self.a_ci95),
                "jeq_kg": list(self.jeq_ci95),
                "beq_ns_per_m": list(self.beq_ci95),
            },
            "runs": [r.to_dict() for r in self.runs],
        }

    def profile_updates(self) -> dict[str, dict[str, float]]:
        """The profile fields this identification sets."""
        return {
            "actuator": {
                "model_gain_c": self.c,
                "model_pole_a_per_s": self.a,
                "effective_mass_kg": self.jeq_kg,
                "effective_damping_n_s_per_m": self.beq_ns_per_m,
            }
        }

    def __repr__(self) -> str:
        return (
            f"<OpenLoopResult {self.method} c={self.c:.4g} a={self.a:.4g} 1/s "
            f"Jeq={self.jeq_kg:.5g} kg Beq={self.beq_ns_per_m:.5g} N s/m "
            f"mse={self.mse_bits2:.3g} BITS^2 runs={len(self.runs)}>"
        )


def _mse(step: StepLog, c: float, a: float, y0: float) -> float:
    tau, y = step.response
    model = openloop_step_bits(tau, c=c, a_per_s=a, amp_bits=step.amp_bits, y0_bits=y0)
    return float(np.mean((y - model) ** 2))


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


def _pre_var(step: StepLog) -> float:
    """Variance of the y(0) estimate: the pre-step samples' variance over their count
    (at least the 1/12 BITS^2 of the ADC's rounding)."""
    pre = step.position_bits[step.tau_s < 0][-20:]
    n = pre.size
    v = float(np.var(pre, ddof=1)) if n > 1 else 0.0
    return max(v, 1.0 / 12.0) / max(n, 1)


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
