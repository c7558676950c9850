"""The open-loop step model of the actuator and its records (SPEC section 9, thesis 3.1).

Eq. 3.8, the response of BITS(s)/bits(s) = c a / (s (s + a)) to a PWM step; Jeq and Beq from
c and a (SPEC 5.1) with their 95 % intervals; one logged step (:class:`StepLog`), the fit of
one run (:class:`StepFit`) and the combined result (:class:`OpenLoopResult`).  The
estimators are :mod:`.step` (the thesis's slope/intercept method) and :mod:`.step_lsq`
(least squares).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Literal

import numpy as np
from scipy import stats

from ..profile import Profile
from ..units import UnitChain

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


def _pre_var(step: StepLog) -> float:
    """Variance of the y(0) estimate: the pre-step samples' variance over their count
    (at least the 1/12 BITS^2 of the ADC's rounding)."""
    pre = step.position_bits[step.tau_s < 0][-20:]
    n = pre.size
    v = float(np.var(pre, ddof=1)) if n > 1 else 0.0
    return max(v, 1.0 / 12.0) / max(n, 1)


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
            **{k: getattr(self, k) for k in "method c a jeq_kg beq_ns_per_m mse_bits2".split()},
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
