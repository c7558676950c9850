"""Discrete controllers of SPEC 6, exactly as the firmware computes them (T = 0.01 s).

* P:    u = Kp e
* Lead: G(s) = K (s + z)/(s + p), discretised by backward Euler (or another method)
* PI:   x(k+1) = x(k) + e(k);  u(k) = Kp e(k) + Ki T (e(k) + x(k)),  |x| <= acc_limit
* PID:  u(k) = Kp e(k) + Kd (e(k)/T - xD(k)) + Ki T (e(k) + xI(k)),
        xD(k+1) = e(k)/T,  xI(k+1) = xI(k) + e(k)  (Appendix B, eq. A2.7);
        optionally the differentiated error passes through a 2nd-order low-pass.
A notch on the control input chains after any of them.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Literal

import numpy as np

from .._jit import njit
from .._lazy import control
from ..errors import ConfigError, is_number
from .filters import LowPassFilter, NotchFilter, biquad_step
from .fixedpoint import (
    OUTPUT_GUARD,
    acc_limit_q,
    check_columns_headroom,
    clamp_int,
    coef_int,
    div_round,
    fixed_format,
    quantize_coefficient,
    to_grid,
)

ControllerKind = Literal["p", "lead", "pi", "pid", "pi-notch", "pid-lpf", "notch"]
DiscretisationMethod = Literal["backward_euler", "forward_euler", "tustin", "zoh", "foh"]
METHODS = ("backward_euler", "forward_euler", "tustin", "zoh", "foh")


# --- the scalar laws (compiled once; the batch kernel and the classes below use them) --------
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
    and any first- or second-order compensator); returns (u, e1, e2, u1, u2) after it."""
    if fx[0] == 0.0:
        u = b0 * e + b1 * e1 + b2 * e2
        u = u - (a1 * w1 + a2 * w2)
        return u, e, e1, u, w1
    sc = fx[0]
    q = int(fx[1] * fx[1])
    eq = to_grid(e, q)
    num = (
        coef_int(b0, sc) * eq
        + coef_int(b1, sc) * to_grid(e1, q)
        + coef_int(b2, sc) * to_grid(e2, q)
    )
    num -= (coef_int(a1, sc) * int(w1) + coef_int(a2, sc) * int(w2)) * q
    u = float(clamp_int(div_round(num, int(sc) * q), OUTPUT_GUARD))
    return u, eq / q, e1, u, w1


class Controller:
    """Protocol of every discrete block: ``reset()``, ``step(error) -> u``, transfer functions."""

    dt_s: float
    fixed_point: bool = False
    scale: int = 100

    def reset(self) -> None:
        raise NotImplementedError

    def step(self, error: float) -> float:
        raise NotImplementedError

    def continuous_tf(self) -> control.TransferFunction:
        raise NotImplementedError

    def discrete_tf(self) -> control.TransferFunction:
        """The difference equation as a pulse transfer function U(z)/E(z) (no fixed point,
        no accumulated-error limit)."""
        raise NotImplementedError

    def _q(self, c: float) -> float:
        return quantize_coefficient(c, self.scale) if self.fixed_point else c

    @property
    def _fx(self) -> tuple[float, float]:
        """The blocks' fixed-point format (scale 0: floating point)."""
        return fixed_format(self.scale if self.fixed_point else 0, self.dt_s)


class PController(Controller):
    def __init__(self, kp: float, dt_s: float = 0.01, *, fixed_point=False, scale=100):
        self.kp, self.dt_s, self.fixed_point, self.scale = float(kp), dt_s, fixed_point, scale
        self._kp = self._q(self.kp)

    def reset(self) -> None:
        pass

    def step(self, error: float) -> float:
        return p_step(self._kp, self._fx, float(error))

    def continuous_tf(self):
        return control.tf([self.kp], [1.0])

    def discrete_tf(self):
        return control.tf([self.kp], [1.0], self.dt_s)

    def __repr__(self):
        return f"<PController kp={self.kp:g} T={self.dt_s:g} s>"


class PIController(Controller):
    """PI with the firmware's accumulated error x and its optional limit |x| <= acc_limit."""

    def __init__(
        self,
        kp: float,
        ki: float,
        dt_s: float = 0.01,
        *,
        acc_limit: float | None = None,
        fixed_point=False,
        scale=100,
    ):
        self.kp, self.ki, self.dt_s = float(kp), float(ki), float(dt_s)
        self.acc_limit = None if acc_limit is None else float(acc_limit)
        self.fixed_point, self.scale = fixed_point, scale
        self._kp, self._kit = self._q(self.kp), self._q(self.ki * self.dt_s)
        self.reset()

    def reset(self) -> None:
        self.acc = 0.0

    def step(self, error: float) -> float:
        lim = math.inf if self.acc_limit is None else self.acc_limit
        u, self.acc = pi_step(self._kp, self._kit, lim, self._fx, float(error), self.acc)
        return u

    def continuous_tf(self):
        return control.tf([self.kp, self.ki], [1.0, 0.0])

    def discrete_tf(self):
        kit = self.ki * self.dt_s
        return control.tf([self.kp + kit, -self.kp], [1.0, -1.0], self.dt_s)

    def __repr__(self):
        lim = "" if self.acc_limit is None else f" acc_limit={self.acc_limit:g}"
        return f"<PIController kp={self.kp:g} ki={self.ki:g} T={self.dt_s:g} s{lim}>"


class PIDController(Controller):
    """PID of Appendix B, optionally with a low-pass on the differentiated error."""

    def __init__(
        self,
        kp: float,
        ki: float,
        kd: float,
        dt_s: float = 0.01,
        *,
        acc_limit: float | None = None,
        lpf: tuple[float, float] | None = None,
        fixed_point=False,
        scale=100,
    ):
        self.kp, self.ki, self.kd, self.dt_s = float(kp), float(ki), float(kd), float(dt_s)
        self.acc_limit = None if acc_limit is None else float(acc_limit)
        self.fixed_point, self.scale = fixed_point, scale
        self._kp, self._kit, self._kd = self._q(self.kp), self._q(self.ki * dt_s), self._q(self.kd)
        self.lpf = (
            None
            if lpf is None
            else LowPassFilter(lpf[0], lpf[1], dt_s, fixed_point=fixed_point, scale=scale)
        )
        self.reset()

    def reset(self) -> None:
        self.acc = 0.0
        self.xd = 0.0
        self.derivative = 0.0
        if self.lpf is not None:
            self.lpf.reset()

    def step(self, error: float) -> float:
        lim = math.inf if self.acc_limit is None else self.acc_limit
        f = self.lpf
        c, h = (f.difference_equation, (f.r1, f.r2, f.y1, f.y2)) if f else ((0.0,) * 5, (0.0,) * 4)
        u, self.acc, self.xd, self.derivative, *h = pid_step(
            self._kp, self._kit, self._kd, lim, self._fx, self.dt_s, float(error),
            self.acc, self.xd, f is not None, c, *h,
        )  # fmt: skip
        if f is not None:
            f.r1, f.r2, f.y1, f.y2 = h
        return u

    def continuous_tf(self):
        pid = control.tf([self.kd, self.kp, self.ki], [1.0, 0.0])
        if self.lpf is None:
            return pid
        s = control.tf([1.0, 0.0], [1.0])
        return self.kp + self.ki / s + self.kd * s * self.lpf.continuous_tf()

    def discrete_tf(self):
        t = self.dt_s
        z = control.tf([1.0, 0.0], [1.0], t)
        diff = (z - 1) / (t * z)
        if self.lpf is not None:
            diff = diff * self.lpf.discrete_tf()
        return control.minreal(self.kp + self.kd * diff + self.ki * t * z / (z - 1), verbose=False)

    def __repr__(self):
        lpf = "" if self.lpf is None else f" lpf={self.lpf.wc_rad_s:g},{self.lpf.zeta:g}"
        return (
            f"<PIDController kp={self.kp:g} ki={self.ki:g} kd={self.kd:g} T={self.dt_s:g} s{lpf}>"
        )


class LeadController(Controller):
    """Lead compensator K (s + z)/(s + p), discretised by ``method`` (backward Euler default)."""

    def __init__(
        self,
        k: float,
        zero: float,
        pole: float,
        dt_s: float = 0.01,
        *,
        method: DiscretisationMethod = "backward_euler",
        fixed_point=False,
        scale=100,
    ):
        self.k, self.zero, self.pole, self.dt_s = float(k), float(zero), float(pole), float(dt_s)
        self.method, self.fixed_point, self.scale = method, fixed_point, scale
        d = discretize(self.continuous_tf(), dt_s, method)
        num, den = np.atleast_1d(d.num[0][0]), np.atleast_1d(d.den[0][0])
        num, den = num / den[0], den / den[0]
        num = np.concatenate([np.zeros(len(den) - len(num)), num])
        self._b = [self._q(v) for v in num]
        self._a = [self._q(v) for v in den[1:]]
        self.reset()

    def reset(self) -> None:
        self._hist = (0.0, 0.0, 0.0, 0.0)  # e(k-1), e(k-2), u(k-1), u(k-2)

    @property
    def difference_equation(self) -> tuple[float, float, float, float, float]:
        """(b0, b1, b2, a1, a2) of u = b0 e + b1 e1 + b2 e2 - a1 u1 - a2 u2."""
        b = (list(self._b) + [0.0, 0.0, 0.0])[:3]
        a = (list(self._a) + [0.0, 0.0])[:2]
        return (*b, *a)

    def step(self, error: float) -> float:
        u, *h = lead_step(*self.difference_equation, self._fx, float(error), *self._hist)
        self._hist = tuple(h)
        return u

    def continuous_tf(self):
        return control.tf([self.k, self.k * self.zero], [1.0, self.pole])

    def discrete_tf(self):
        return discretize(self.continuous_tf(), self.dt_s, self.method)

    def __repr__(self):
        return (
            f"<LeadController K={self.k:g} z={self.zero:g} p={self.pole:g} "
            f"T={self.dt_s:g} s {self.method}>"
        )


class ControllerChain(Controller):
    """A controller followed by a filter on its output (e.g. PI + notch on the control input).
    ``controller`` may be None: the notch alone on the error."""

    def __init__(self, controller: Controller | None, output_filter: NotchFilter):
        self.controller, self.filter = controller, output_filter
        self.dt_s = output_filter.dt_s
        self.fixed_point = output_filter.fixed_point

    def reset(self) -> None:
        if self.controller is not None:
            self.controller.reset()
        self.filter.reset()

    def step(self, error: float) -> float:
        u = error if self.controller is None else self.controller.step(error)
        return self.filter.step(u)

    def continuous_tf(self):
        f = self.filter.continuous_tf()
        return f if self.controller is None else self.controller.continuous_tf() * f

    def discrete_tf(self):
        f = self.filter.discrete_tf()
        return f if self.controller is None else self.controller.discrete_tf() * f

    def __repr__(self):
        return f"<ControllerChain {self.controller!r} -> {self.filter!r}>"


def discretize(sys: control.TransferFunction, dt_s: float, method: str) -> control.TransferFunction:
    """Discretise ``sys`` with zoh, foh, tustin, backward_euler (the firmware's s = (z-1)/(Tz))
    or forward_euler (s = (z-1)/T)."""
    if method not in METHODS:
        raise ConfigError(f"method must be one of {', '.join(METHODS)}; got {method!r}")
    num, den = np.trim_zeros(np.atleast_1d(sys.num[0][0]), "f"), sys.den[0][0]
    if len(num) > len(np.trim_zeros(np.atleast_1d(den), "f")):
        raise ConfigError(
            f"cannot discretise an improper transfer function by {method} "
            "(more zeros than poles, e.g. a PID without its low-pass); use its "
            "difference equation (discrete_tf)"
        )
    if method in ("zoh", "foh", "tustin"):
        return control.sample_system(sys, dt_s, method=method)
    alpha = {"backward_euler": 1.0, "forward_euler": 0.0}[method]
    return control.sample_system(sys, dt_s, method="gbt", alpha=alpha)


# --- gain helpers (thesis 4.2, Appendix B) ---------------------------------------------------
def pi_gains_from_zero(a1: float, kp: float) -> tuple[float, float]:
    """PI Kp (s + a1)/s: returns (Kp, Ki) with Ki = Kp a1."""
    return float(kp), float(kp) * float(a1)


def pi_zero_from_gains(kp: float, ki: float) -> float:
    """The PI zero a1 = Ki / Kp (the controller zero is at s = -a1)."""
    if kp == 0:
        raise ConfigError("kp must be > 0 to place the PI zero")
    return ki / kp


def pid_gains_from_zeros(ac1: float, ac2: float, kd: float) -> tuple[float, float, float]:
    """PID Kd (s + ac1)(s + ac2)/s: (Kp, Ki, Kd) with Kp = Kd (ac1 + ac2), Ki = Kd ac1 ac2."""
    return kd * (ac1 + ac2), kd * ac1 * ac2, float(kd)


def pid_zeros_from_gains(kp: float, ki: float, kd: float) -> tuple[complex, complex]:
    """The two PID zeros (roots of Kd s^2 + Kp s + Ki), as s-plane locations."""
    r = np.roots([kd, kp, ki])
    return complex(r[0]), complex(r[1])


# --- specification ---------------------------------------------------------------------------
DEFAULT_GAINS = {
    # thesis: PI 2.4/5 (4.2.3), PI-notch 2.5/4 (5.1.3), PID(-LPF) 2/3/0.25 (5.2.3), lead 300/20/300
    "p": {"kp": 1.0},
    "lead": {"lead": (300.0, 20.0, 300.0)},
    "pi": {"kp": 2.4, "ki": 5.0},
    "pid": {"kp": 2.0, "ki": 3.0, "kd": 0.25},
    "pi-notch": {"kp": 2.5, "ki": 4.0, "notch": (16.0, 0.05), "notch_poles": (20.0, 20.0)},
    "pid-lpf": {"kp": 2.0, "ki": 3.0, "kd": 0.25, "lpf": (82.0, 0.7)},
    "notch": {"notch": (16.0, 0.05), "notch_poles": (20.0, 20.0)},
}
KINDS = tuple(DEFAULT_GAINS)
#: the settings each kind uses; any other one given is an error
USES = {
    "p": ("kp",),
    "lead": ("lead",),
    "pi": ("kp", "ki", "acc_limit"),
    "pid": ("kp", "ki", "kd", "acc_limit"),
    "pi-notch": ("kp", "ki", "acc_limit", "notch", "notch_poles"),
    "pid-lpf": ("kp", "ki", "kd", "acc_limit", "lpf"),
    "notch": ("notch", "notch_poles"),
}


@dataclass(frozen=True)
class ControllerSpec:
    """What controller to build (:func:`build_controller`).  Unset gains take the thesis's
    values for that kind.

    Errors are in potentiometer BITS, outputs in PWM bits (the drive saturates at +-255); the
    discrete laws run at the controller period T.

    Parameters
    ----------
    kind : {"pi", "p", "lead", "pid", "pi-notch", "pid-lpf", "notch"}, optional
        The control law (default "pi").  A notch needs "pi-notch" (or "notch"), a derivative
        low-pass "pid-lpf": a filter never selects another kind.
    kp : float, optional
        Proportional gain [bits/BITS] (0..1e6; default: the thesis's, PI 2.4, PI-notch 2.5,
        PID 2, P 1).
    ki : float, optional
        Integral gain [bits/(BITS s)] (0..1e6; default PI 5, PI-notch 4, PID 3).  Kp and Ki
        may not both be 0.
    kd : float, optional
        Derivative gain [bits s/BITS] (PID kinds; default 0.25).
    acc_limit : float, optional
        Clamp of the accumulated error, |x| <= acc_limit [BITS] (> 0; integrating kinds): the
        clamp-sum anti-windup.  Default None: unclamped.
    lead : (float, float, float), optional
        Lead compensator K (s + z)/(s + p): gain K, zero z and pole p [rad/s] (all > 0;
        default 300, 20, 300).
    notch : (float, float), optional
        Notch zeros: natural frequency wn [rad/s] (> 0) and damping zeta (0 <= zeta < 1);
        default 16 rad/s, 0.05.
    notch_poles : (float, float), optional
        The notch's real poles n1, n2 [rad/s] (> 0; default 20, 20).
    lpf : (float, float), optional
        Low-pass on the derivative of "pid-lpf": cut-off wc [rad/s] and damping zeta (both
        > 0; default 82 rad/s, 0.7).
    method : {"backward_euler", "forward_euler", "tustin", "zoh", "foh"}, optional
        Discretisation of the lead compensator (default "backward_euler", the firmware's).
    fixed_point : bool, optional
        Run the law in the firmware's integer arithmetic: coefficients quantised to 1/scale
        (0.01 at the default scale 100).  Default False: floating point.
    feedforward : float, optional
        Gain K of the trajectory feed-forward through the actuator model (0..10; 0, the
        default: off; 1: the model inverse).  Needs a trajectory.
    anti_windup : {"none", "clamp-sum", "conditional", "back-calculation"}, optional
        The integrator's anti-windup (integrating kinds).  Default None: "clamp-sum" when
        ``acc_limit`` is set, else "none".  "clamp-sum" needs ``acc_limit``; the other two do
        not take it.
    kt : float, optional
        Tracking gain of the back-calculation anti-windup [1/s] (0..1e4, exclusive of 0;
        default None: Ki / Kp).  Only with ``anti_windup="back-calculation"``.

    Raises
    ------
    ConfigError
        An unknown kind or method, a setting the kind does not use, or a value out of its
        range.
    """

    kind: str = "pi"
    kp: float | None = None
    ki: float | None = None
    kd: float | None = None
    acc_limit: float | None = None
    lead: tuple[float, float, float] | None = None  # K, z, p
    notch: tuple[float, float] | None = None  # wn [rad/s], zeta
    notch_poles: tuple[float, float] | None = None  # n1, n2 [rad/s]
    lpf: tuple[float, float] | None = None  # wc [rad/s], zeta
    method: str = "backward_euler"  # discretisation of the lead
    fixed_point: bool = False
    # issue 14: trajectory feed-forward gain (0: off) and the integrator's anti-windup
    feedforward: float = 0.0
    anti_windup: str | None = None  # None: clamp-sum with acc_limit, else none
    kt: float | None = None  # back-calculation tracking gain [1/s] (None: Ki / Kp)

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ConfigError(f"controller must be one of {', '.join(KINDS)}; got {self.kind!r}")
        self._check_beyond()
        # a filter never selects another kind silently: name the explicit one (issue 19)
        for base, names, filtered in (("pi", ("notch", "notch_poles"), "pi-notch"),
                                      ("pid", ("lpf",), "pid-lpf")):  # fmt: skip
            given = [n for n in names if getattr(self, n) is not None]
            if self.kind == base and given:
                raise ConfigError(
                    f"{given[0].replace('_', '-')} needs the {filtered} controller "
                    f"(--controller {filtered}); a {base} controller has no "
                    f"{'notch' if base == 'pi' else 'derivative low-pass'}"
                )
        for name in ("kp", "ki", "kd", "acc_limit", "lead", "notch", "notch_poles", "lpf"):
            if getattr(self, name) is not None and name not in USES[self.kind]:
                raise ConfigError(
                    f"{name.replace('_', '-')} does not apply to a {self.kind} "
                    f"controller (it uses {', '.join(USES[self.kind])})"
                )
        d = DEFAULT_GAINS[self.kind]
        for name in ("kp", "ki", "kd", "lead", "notch", "notch_poles", "lpf"):
            if getattr(self, name) is None and name in d:
                object.__setattr__(self, name, d[name])
        for name in ("kp", "ki", "kd", "acc_limit"):
            v = getattr(self, name)
            if v is not None and not (is_number(v) and v >= 0):
                raise ConfigError(f"{name} must be a finite number >= 0, got {v!r}")
            if v is not None and v > 1e6:
                raise ConfigError(f"{name} must be within 0..1e6, got {v:g}")
            if v is not None and 0 < v < 1e-9:  # numerically zero: kt/ki etc. would overflow
                raise ConfigError(f"{name} must be 0 or within 1e-9..1e6, got {v:g}")
        if self.acc_limit is not None and self.acc_limit <= 0:
            raise ConfigError(f"acc_limit must be > 0 BITS, got {self.acc_limit:g}")
        if (
            self.kind in ("pi", "pi-notch", "pid", "pid-lpf")
            and (self.kp or 0) + (self.ki or 0) == 0
        ):
            raise ConfigError("kp and ki are both 0: the controller would never move the antenna")
        if self.kind == "p" and not self.kp:
            raise ConfigError("kp must be > 0 for a P controller")
        if self.lead is not None:
            k, z, p = self.lead
            if not all(math.isfinite(v) and v > 0 for v in (k, z, p)):
                raise ConfigError(f"lead K,Z,P must be positive numbers, got {self.lead}")
        if self.notch is not None:
            wn, zeta = self.notch
            if not (math.isfinite(wn) and wn > 0 and math.isfinite(zeta) and 0 <= zeta < 1):
                raise ConfigError(
                    f"notch WN,ZETA must have WN > 0 rad/s and ZETA in 0..1, got {self.notch}"
                )
        if self.notch_poles is not None and not all(
            math.isfinite(v) and v > 0 for v in self.notch_poles
        ):
            raise ConfigError(f"notch poles must be positive, got {self.notch_poles}")
        if self.lpf is not None:
            wc, zeta = self.lpf
            if not (math.isfinite(wc) and wc > 0 and math.isfinite(zeta) and zeta > 0):
                raise ConfigError(f"lpf WC,ZETA must be positive, got {self.lpf}")
        if self.method not in METHODS:
            raise ConfigError(f"method must be one of {', '.join(METHODS)}; got {self.method!r}")

    def _check_beyond(self) -> None:
        """Feed-forward and anti-windup (issue 14): ranges, and which kinds they apply to."""
        from .antiwindup import MODES

        ff = self.feedforward
        if not (is_number(ff) and 0 <= ff <= 10):
            raise ConfigError(f"feedforward must be within 0..10 (0 = off), got {ff!r}")
        aw = self.anti_windup
        if aw is None:  # --acc-limit alone is today's clamp-sum
            aw = "clamp-sum" if self.acc_limit is not None else "none"
            object.__setattr__(self, "anti_windup", aw)
        if aw not in MODES:
            raise ConfigError(f"anti-windup must be one of {', '.join(MODES)}; got {aw!r}")
        if aw != "none" and self.kind not in ("pi", "pid", "pi-notch", "pid-lpf"):
            raise ConfigError(
                f"anti-windup {aw} needs a controller with an integrator "
                f"(pi, pid, pi-notch, pid-lpf), not {self.kind}"
            )
        if aw == "clamp-sum" and self.acc_limit is None:
            raise ConfigError("anti-windup clamp-sum needs --acc-limit (BITS, > 0)")
        if aw in ("conditional", "back-calculation") and self.acc_limit is not None:
            raise ConfigError(f"acc-limit is the clamp-sum anti-windup; it does not go with {aw}")
        if self.kt is not None:
            if aw != "back-calculation":
                raise ConfigError(f"kt applies to anti-windup back-calculation only, not {aw}")
            if not (is_number(self.kt) and 0 < self.kt <= 1e4):
                raise ConfigError(f"kt must be within 0..1e4 1/s (exclusive of 0), got {self.kt!r}")

    def to_dict(self) -> dict:
        """JSON-ready: the set fields (the feed-forward and anti-windup only where they differ
        from their defaults).

        Returns
        -------
        dict
        """
        d = {k: v for k, v in asdict(self).items() if v is not None}
        if not self.feedforward:  # the issue-14 blocks appear only when used
            d.pop("feedforward")
        if self.anti_windup == ("clamp-sum" if self.acc_limit is not None else "none"):
            d.pop("anti_windup")
        return d

    def label(self) -> str:
        """The controller in one line, e.g. ``"PI Kp=2.4 Ki=5"`` or ``"PI Kp=16 Ki=10 conditional
        FF=1"``.

        Returns
        -------
        str
        """
        k = self.kind
        if k == "lead":
            return "lead K={:g} z={:g} p={:g}".format(*self.lead)
        if k == "notch":
            return "NOTCH wn={:g} zeta={:g} poles={:g},{:g}".format(*self.notch, *self.notch_poles)
        parts = [f"Kp={self.kp:g}"] if self.kp is not None and k != "notch" else []
        if self.ki is not None and k != "p":
            parts.append(f"Ki={self.ki:g}")
        if k in ("pid", "pid-lpf"):
            parts.append(f"Kd={self.kd:g}")
        if self.acc_limit is not None:
            parts.append(f"acc<={self.acc_limit:g}")
        if self.anti_windup not in (None, "none", "clamp-sum"):
            parts.append(self.anti_windup)
        if self.feedforward:
            parts.append(f"FF={self.feedforward:g}")
        return f"{k.upper()} " + " ".join(parts)


def build_controller(spec: ControllerSpec, dt_s: float = 0.01, *, scale: int = 100) -> Controller:
    """Make the discrete controller a :class:`ControllerSpec` describes at period ``dt_s``.

    Parameters
    ----------
    spec : ControllerSpec
        The controller.
    dt_s : float, optional
        Controller period T [s] (default 0.01).
    scale : int, optional
        Fixed-point scale of the coefficients (1/scale resolution; default 100, the
        firmware's x100); used only with ``spec.fixed_point``.

    Returns
    -------
    Controller
        A :class:`PController`, :class:`LeadController`, :class:`PIController` or
        :class:`PIDController`, or a :class:`ControllerChain` with a notch after the law (a
        "notch" spec: the notch alone).  Its ``step(error_bits)`` gives the output [bits].

    Raises
    ------
    ConfigError
        A notch or low-pass frequency at or above the Nyquist frequency pi/T.
    """
    fp = {"fixed_point": spec.fixed_point, "scale": scale}
    nyquist = math.pi / dt_s
    for name, w in (
        ("notch WN", spec.notch and spec.notch[0]),
        ("lpf WC", spec.lpf and spec.lpf[0]),
    ):
        if w and w >= nyquist:
            raise ConfigError(
                f"{name} must be below the Nyquist frequency pi/T = {nyquist:.1f} "
                f"rad/s at T = {dt_s:g} s, got {w:g}"
            )
    k = spec.kind
    if k == "p":
        return PController(spec.kp, dt_s, **fp)
    if k == "lead":
        return LeadController(*spec.lead, dt_s, method=spec.method, **fp)
    if k in ("pi", "pi-notch"):
        c = PIController(spec.kp, spec.ki, dt_s, acc_limit=spec.acc_limit, **fp)
    elif k in ("pid", "pid-lpf"):
        c = PIDController(
            spec.kp,
            spec.ki,
            spec.kd,
            dt_s,
            acc_limit=spec.acc_limit,
            lpf=spec.lpf if k == "pid-lpf" else None,
            **fp,
        )
    else:
        c = None
    if k in ("pi-notch", "notch"):
        n1, n2 = spec.notch_poles
        return ControllerChain(c, NotchFilter(spec.notch[0], spec.notch[1], n1, n2, dt_s, **fp))
    return c


#: the kernel's controller laws (the notch is a separate stage after any of them)
LAW_CODES = {"p": 0, "pi": 1, "pid": 2, "lead": 3, "none": 4}
_COEF = ("b0", "b1", "b2", "a1", "a2")


def kernel_columns(spec: ControllerSpec, dt_s: float, scale: int = 100) -> dict[str, float]:
    """The controller as the kernel's per-row columns (names of :mod:`vsatctl.sim.kernel.schema`):
    ``law`` (:data:`LAW_CODES`), gains, limits and difference-equation coefficients exactly as
    the controller object computes with them (quantised in fixed point, where gains that
    could overflow the 64-bit integers are refused)."""
    col = _kernel_columns(spec, dt_s, scale)
    if spec.fixed_point:
        check_columns_headroom(col, dt_s, scale)
    return col


def discrete_gains(spec: ControllerSpec, dt_s: float, scale: int = 100) -> tuple[float, ...]:
    """(Kp, Ki T, Kd) of ``spec``'s discrete law at period ``dt_s`` [s], as the controller
    objects compute with them: quantised to 1/``scale`` in fixed point (0 where unused)."""
    def q(c):
        return quantize_coefficient(c, scale) if spec.fixed_point else float(c)

    return q(spec.kp or 0.0), q((spec.ki or 0.0) * dt_s), q(spec.kd or 0.0)


def _kernel_columns(spec: ControllerSpec, dt_s: float, scale: int) -> dict[str, float]:
    """The columns from the spec's own pure functions (gains: :func:`discrete_gains`;
    difference equations: the filters' and the lead's public coefficients)."""
    fp = {"fixed_point": spec.fixed_point, "scale": scale}
    col: dict[str, float] = {"fixed": float(scale) if spec.fixed_point else 0.0,
                             "acc_limit": math.inf}  # fmt: skip
    k = spec.kind
    c = build_controller(spec, dt_s, scale=scale)  # validates the frequencies against Nyquist
    if k in ("pi-notch", "notch"):
        col["has_notch"] = 1.0
        col.update(zip((f"notch_{n}" for n in _COEF), c.filter.difference_equation, strict=True))
    if k == "notch":
        col["law"] = LAW_CODES["none"]
        return col
    if k == "lead":
        col["law"] = LAW_CODES["lead"]
        col.update(zip((f"lead_{n}" for n in _COEF), c.difference_equation, strict=True))
        return col
    kp, kit, kd = discrete_gains(spec, dt_s, scale)
    col["kp"] = kp
    if k == "p":
        col["law"] = LAW_CODES["p"]
        return col
    col["kit"] = kit
    if spec.acc_limit is not None:
        col["acc_limit"] = float(spec.acc_limit)
    col["law"] = LAW_CODES["pi"]
    if k in ("pid", "pid-lpf"):
        col["law"] = LAW_CODES["pid"]
        col["kd"] = kd
        if k == "pid-lpf":
            col["has_lpf"] = 1.0
            lpf = LowPassFilter(spec.lpf[0], spec.lpf[1], dt_s, **fp)
            col.update(zip((f"lpf_{n}" for n in _COEF), lpf.difference_equation, strict=True))
    return col
