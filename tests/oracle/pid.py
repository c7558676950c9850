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

from vsatctl._lazy import control
from vsatctl.errors import ConfigError, is_number

from .filters import LowPassFilter, NotchFilter
from .fixedpoint import Grid, quantize_coefficient, round_half_away

ControllerKind = Literal["p", "lead", "pi", "pid", "pi-notch", "pid-lpf", "notch"]
DiscretisationMethod = Literal["backward_euler", "forward_euler", "tustin", "zoh", "foh"]
METHODS = ("backward_euler", "forward_euler", "tustin", "zoh", "foh")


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

    @property
    def state(self) -> dict:
        return {}

    def _out(self, u: float) -> float:
        return round_half_away(u) if self.fixed_point else u

    def _q(self, c: float) -> float:
        return quantize_coefficient(c, self.scale) if self.fixed_point else c

    @property
    def grid(self) -> Grid:
        return Grid(self.scale, self.dt_s)


def _accumulate(acc: float, error: float, limit: float | None) -> float:
    """x(k+1) = x(k) + e(k), clamped to |x| <= limit (the firmware's accumulated-error limit)."""
    acc += error
    if limit is not None:
        acc = limit if acc > limit else (-limit if acc < -limit else acc)
    return acc


class PController(Controller):
    def __init__(self, kp: float, dt_s: float = 0.01, *, fixed_point=False, scale=100):
        self.kp, self.dt_s, self.fixed_point, self.scale = float(kp), dt_s, fixed_point, scale
        self._kp = self._q(self.kp)

    def reset(self) -> None:
        pass

    def step(self, error: float) -> float:
        if self.fixed_point:
            g = self.grid
            return float(g.out(g.coef(self._kp) * g.on(error)))
        return self._out(self._kp * error)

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
        if self.fixed_point:
            g = self.grid
            e, acc = g.on(error), g.on(self.acc)
            u = g.out(g.coef(self._kp) * e + g.coef(self._kit) * (e + acc))
            lim = g.acc_limit(self.acc_limit)
            self.acc = max(-lim, min(lim, acc + e)) / g.q
            return float(u)
        u = self._kp * error + self._kit * (error + self.acc)
        self.acc = _accumulate(self.acc, error, self.acc_limit)
        return self._out(u)

    @property
    def state(self) -> dict:
        return {"accumulated_error": self.acc}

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
        if self.fixed_point:
            return self._step_fixed(error)
        d = error / self.dt_s - self.xd
        if self.lpf is not None:
            d = self.lpf.step(d)
        self.derivative = d
        u = self._kp * error + self._kd * d + self._kit * (error + self.acc)
        self.xd = error / self.dt_s
        self.acc = _accumulate(self.acc, error, self.acc_limit)
        return self._out(u)

    def _step_fixed(self, error: float) -> float:
        g = self.grid
        e, acc = g.on(error), g.on(self.acc)
        d = e * g.rate - g.on(self.xd)
        if self.lpf is not None:
            y = self.lpf.step_grid(d)
            self.derivative = float(y)
            d = y * g.q
        else:
            self.derivative = d / g.q
        u = g.out(g.coef(self._kp) * e + g.coef(self._kd) * d + g.coef(self._kit) * (e + acc))
        self.xd = e * g.rate / g.q
        lim = g.acc_limit(self.acc_limit)
        self.acc = max(-lim, min(lim, acc + e)) / g.q
        return float(u)

    @property
    def state(self) -> dict:
        return {"accumulated_error": self.acc, "differentiated_error": self.derivative}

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
        zero = 0 if self.fixed_point else 0.0
        self._e = [zero] * len(self._b)
        self._u = [zero] * len(self._a)

    def step(self, error: float) -> float:
        if self.fixed_point:  # errors kept on the grid (whole q), outputs whole counts
            g = self.grid
            self._e = [g.on(error)] + self._e[:-1]
            num = sum(g.coef(b) * e for b, e in zip(self._b, self._e, strict=True)) - g.q * sum(
                g.coef(a) * int(v) for a, v in zip(self._a, self._u, strict=True)
            )
            u = float(g.out_guarded(num))
            self._u = [u] + self._u[:-1]
            return u
        self._e = [error] + self._e[:-1]
        u = sum(b * e for b, e in zip(self._b, self._e, strict=True)) - sum(
            a * v for a, v in zip(self._a, self._u, strict=True)
        )
        u = self._out(u)
        self._u = [u] + self._u[:-1]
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
        self.pre_filter = u
        return self.filter.step(u)

    @property
    def state(self) -> dict:
        return {} if self.controller is None else self.controller.state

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
    """What controller to build.  Unset gains take the thesis's values for that kind."""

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

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ConfigError(f"controller must be one of {', '.join(KINDS)}; got {self.kind!r}")
        # a filter given to its base controller selects the filtered kind
        if self.kind == "pid" and self.lpf is not None:
            object.__setattr__(self, "kind", "pid-lpf")
        if self.kind == "pi" and (self.notch is not None or self.notch_poles is not None):
            object.__setattr__(self, "kind", "pi-notch")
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

    def to_dict(self) -> dict:
        return {k: v for k, v in asdict(self).items() if v is not None}

    def label(self) -> str:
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
        return f"{k.upper()} " + " ".join(parts)


def build_controller(spec: ControllerSpec, dt_s: float = 0.01, *, scale: int = 100) -> Controller:
    """Make the discrete controller a :class:`ControllerSpec` describes at period ``dt_s``."""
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


# --- issue 14: feed-forward and anti-windup, written out plainly ----------------------------
class FeedForwardTerm:
    """u_ff = K (v / c + a / (c a) + dead zone in the direction of motion) (control.feedforward),
    with the coefficients of its spec (quantised in fixed point) and the firmware's rounding."""

    def __init__(self, spec, scale: int = 100, dt_s: float = 0.01):
        self.spec = spec
        self.inv_c, self.inv_ca, self.up, self.down, self.gain = spec.coefficients(scale)
        self.grid = Grid(scale, dt_s) if spec.fixed_point else None

    def step(self, velocity: float, acceleration: float) -> float:
        if self.gain == 0.0:
            return 0.0
        direction = velocity if velocity != 0.0 else acceleration
        dz = self.up if direction > 0 else (self.down if direction < 0 else 0.0)
        g = self.grid
        if g is None:
            return self.gain * (self.inv_c * velocity + self.inv_ca * acceleration + dz)
        # Python ints: G (C v_q + CA a_q + dz scale q) / (scale^2 q), rounded half away
        num = g.coef(self.inv_c) * g.on(velocity) + g.coef(self.inv_ca) * g.on(acceleration)
        num = g.coef(self.gain) * (num + int(dz) * g.scale * g.q)
        den = g.scale * g.scale * g.q
        mag = (2 * abs(num) + den) // (2 * den)
        return float(mag if num >= 0 else -mag)


class IntegratorGuard:
    """The anti-windup update of the accumulated error after the controller's output is known
    (control.antiwindup): conditional integration or back-calculation, with |Ki T x| <= u_max."""

    def __init__(self, mode: str, limit: float, kt_over_ki: float, fixed_point: bool,
                 scale: int = 100, dt_s: float = 0.01):  # fmt: skip
        self.mode, self.limit, self.kt_over_ki = mode, limit, kt_over_ki
        self.fixed_point = fixed_point
        self.grid = Grid(scale, dt_s) if fixed_point else None

    def update(self, acc: float, error: float, u_cmd: float, u_sat: float) -> float:
        g = self.grid
        if g is not None:  # whole q, Python ints
            a, e = g.on(acc), g.on(error)
            if self.mode == "conditional":
                further = (e > 0 and u_cmd > 0) or (e < 0 and u_cmd < 0)
                new = a if (u_sat != u_cmd and further) else a + e
            else:
                num = g.coef(self.kt_over_ki) * (int(u_sat) - int(u_cmd))
                mag = (2 * abs(num) + g.scale) // (2 * g.scale)
                new = a + e + (mag if num >= 0 else -mag) * g.q
            lim = g.acc_limit(None if math.isinf(self.limit) else self.limit)
            return max(-lim, min(lim, new)) / g.q
        if self.mode == "conditional":
            saturated_further = u_sat != u_cmd and error * u_cmd > 0.0
            new = acc if saturated_further else acc + error
        else:  # back-calculation
            new = acc + error + self.kt_over_ki * (u_sat - u_cmd)
        return max(-self.limit, min(self.limit, new))
