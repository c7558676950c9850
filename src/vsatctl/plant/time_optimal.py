"""Time-optimal move of the identified first-order actuator, in closed form (issue 14, item 5).

This is the linear model's bound (no gravity through the linkage, constant friction): the
planning figure of the tuner's search space (:class:`ActuatorLimits`).  The bound every
simulated move reports (``time_optimal_s``, ``time_ratio``) is computed on the simulator's own
plant, gravity and friction included: :mod:`vsatctl.sim.run.bound`.

Model (SPEC 5.1 with the hardware limits): the position y [BITS] obeys
y'' = -a y' + c a (u - f), |u| <= u_max, where c is the identified gain times the simulation's
correction gain, a the model pole and f the friction in input bits, opposing the motion
(+deadzone_up while moving up, deadzone_down (< 0) while moving down: the dead zone is the
breakaway the drive must exceed, and the same force keeps acting while the jack slides).
Pontryagin's principle gives, for a rest-to-rest move of this second-order system, one switch:
full drive towards the target (net u_max - |f|), then full reverse (net u_max + |f|, friction
now helps braking) until the speed is zero exactly at the target.  With V1 = c (u_max - |f|)
and V2 = c (u_max + |f|):

  accelerate t1:  v(t1) = V1 (1 - e^{-a t1}),     x1 = V1 (t1 - (1 - e^{-a t1}) / a)
  brake t2:       t2 = ln((v(t1) + V2) / V2) / a,  x2 = v(t1) / a - V2 t2

and t1 is the root of x1 + x2 = D (monotone in t1, solved by scipy's brentq).  An optional
speed limit adds a cruise arc at ``vmax`` (the input that holds it is interior, the classical
bang-off-bang structure).  The answer is the infimum for *any* controller; a loop with one
period of delay, integer PWM and a settling band can only be slower.

SF1200, 1000 -> 4000 BITS, correction 1.5 (c = 2.25, a = 20, u_max 255, f +30 up): V1 = 506.25
BITS/s, t1 = 5.963 s, t2 = 0.029 s, minimum 5.992 s (issue 14 quotes 5.99 s).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ..errors import ConfigError, is_number


@dataclass(frozen=True)
class ActuatorLimits:
    """The identified actuator under its limits (BITS, input bits, seconds)."""

    c_bits_per_bit_s: float = 2.25
    a_per_s: float = 20.0
    u_max_bits: float = 255.0
    friction_up_bits: float = 30.0
    friction_down_bits: float = -15.0
    vmax_bits_s: float | None = None

    def __post_init__(self):
        for name in ("c_bits_per_bit_s", "a_per_s", "u_max_bits"):
            v = getattr(self, name)
            if not (is_number(v) and 0 < v <= 1e6):
                raise ConfigError(f"{name} must be within 0..1e6 (exclusive of 0), got {v!r}")
        if not (is_number(self.friction_up_bits) and 0 <= self.friction_up_bits < self.u_max_bits):
            raise ConfigError(
                f"friction_up_bits must be within 0..u_max ({self.u_max_bits:g}), got "
                f"{self.friction_up_bits!r}"
            )
        if not (
            is_number(self.friction_down_bits) and -self.u_max_bits < self.friction_down_bits <= 0
        ):
            raise ConfigError(
                f"friction_down_bits must be within -{self.u_max_bits:g}..0, got "
                f"{self.friction_down_bits!r}"
            )
        if self.vmax_bits_s is not None and not (
            is_number(self.vmax_bits_s) and self.vmax_bits_s > 0
        ):
            raise ConfigError(f"vmax_bits_s must be > 0 BITS/s, got {self.vmax_bits_s!r}")

    @classmethod
    def from_profile(cls, profile, *, correction: float | None = None, **kw) -> ActuatorLimits:
        act, fr = profile.actuator, profile.friction
        corr = profile.loop.correction if correction is None else correction
        if not (is_number(corr) and 0.1 <= corr <= 10):
            raise ConfigError(f"correction must be within 0.1..10, got {corr!r}")
        return cls(
            c_bits_per_bit_s=act.model_gain_c * corr,
            a_per_s=act.model_pole_a_per_s,
            u_max_bits=float(profile.limits.u_max_bits),
            friction_up_bits=fr.deadzone_up_bits,
            friction_down_bits=fr.deadzone_down_bits,
            **kw,
        )

    def speeds(self, direction: float) -> tuple[float, float]:
        """(V1, V2): top speed under full drive, and the braking 'speed' c (u_max + |f|)."""
        f = self.friction_up_bits if direction > 0 else -self.friction_down_bits
        return self.c_bits_per_bit_s * (self.u_max_bits - f), self.c_bits_per_bit_s * (
            self.u_max_bits + f
        )

    def to_dict(self) -> dict:
        return {k: v for k, v in asdict(self).items() if v is not None}


@dataclass(frozen=True)
class BangBang:
    """The optimal move: accelerate ``t_accel_s`` (then cruise ``t_cruise_s`` at vmax), brake
    ``t_brake_s``; ``peak_speed_bits_s``."""

    distance_bits: float
    time_s: float
    t_accel_s: float
    t_cruise_s: float
    t_brake_s: float
    peak_speed_bits_s: float

    def to_dict(self) -> dict:
        return asdict(self)


def _accel(t, v1, a):
    e = math.exp(-a * t)
    return v1 * (1 - e), v1 * (t - (1 - e) / a)


def _brake(v0, v2, a):
    t2 = math.log((v0 + v2) / v2) / a
    return t2, v0 / a - v2 * t2


def bang_bang(distance_bits: float, limits: ActuatorLimits) -> BangBang:
    """The time-optimal rest-to-rest move of |distance| BITS (sign = direction)."""
    if not is_number(distance_bits):
        raise ConfigError(f"distance_bits must be a finite number, got {distance_bits!r}")
    d = abs(float(distance_bits))
    if d > 1e6:
        raise ConfigError(f"distance_bits must be within -1e6..1e6, got {distance_bits:g}")
    if d == 0:
        return BangBang(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    a = limits.a_per_s
    v1, v2 = limits.speeds(1.0 if distance_bits > 0 else -1.0)

    def total(t1):
        v, x1 = _accel(t1, v1, a)
        return x1 + _brake(v, v2, a)[1] - d

    vmax = limits.vmax_bits_s
    if vmax is not None and vmax < v1:
        t_hit = -math.log(1 - vmax / v1) / a  # time to reach vmax under full drive
        if total(t_hit) <= 0:  # a cruise arc at vmax
            _, x1 = _accel(t_hit, v1, a)
            t2, x2 = _brake(vmax, v2, a)
            cruise = (d - x1 - x2) / vmax
            return BangBang(d, t_hit + cruise + t2, t_hit, cruise, t2, vmax)
    hi = d / v1 + 10.0 / a + 1.0
    from scipy.optimize import brentq  # on first use: scipy.optimize takes ~0.3 s to import

    t1 = brentq(total, 0.0, hi, xtol=1e-12, rtol=1e-14, maxiter=200)
    v, _ = _accel(t1, v1, a)
    t2, _ = _brake(v, v2, a)
    return BangBang(d, t1 + t2, t1, 0.0, t2, v)


def time_optimal_s(distance_bits, limits: ActuatorLimits | None = None, *, profile=None):
    """Minimum move time [s] for each distance (vectorised; sign = direction).  ``limits``
    default: the profile's (built-in SF1200 with the loop's correction gain)."""
    if limits is None:
        from ..profile import load_profile

        limits = ActuatorLimits.from_profile(profile or load_profile())
    arr = np.asarray(distance_bits, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ConfigError("distance_bits must be finite numbers")
    out = np.array([bang_bang(float(x), limits).time_s for x in arr.ravel()]).reshape(arr.shape)
    return float(out) if out.ndim == 0 else out


def time_ratio(settling_abs_s, start_bits, target_bits, limits: ActuatorLimits | None = None,
               *, profile=None):  # fmt: skip
    """``settling_abs_s`` over the time-optimal bound of the move start -> target (the
    ``time_ratio`` of ``simulate --json``; 1.0 would be a loop as fast as physics allows).
    NaN where the move is empty or the settling time is NaN (never settled).  Vectorised."""
    s = np.asarray(settling_abs_s, dtype=float)
    d = np.asarray(target_bits, dtype=float) - np.asarray(start_bits, dtype=float)
    bound = np.asarray(time_optimal_s(d, limits, profile=profile), dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(bound > 0, s / np.where(bound > 0, bound, 1.0), np.nan)
    return float(out) if out.ndim == 0 else out
