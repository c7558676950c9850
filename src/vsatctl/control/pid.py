"""Discrete controllers of SPEC 6, exactly as the firmware computes them (T = 0.01 s).

The controller classes (P, lead, PI, PID with its optional derivative low-pass, and a chain
with a notch on the control input) run the compiled scalar laws of :mod:`.laws` one sample
at a time; :func:`build_controller` makes one from a :class:`.spec.ControllerSpec`, and
:func:`kernel_columns` gives the same law as the batch kernel's per-row columns.  Also the
discretisation of a continuous compensator and the thesis's gain formulas.
"""

from __future__ import annotations

import math

import numpy as np

from .._lazy import control
from ..errors import ConfigError
from .filters import LowPassFilter, NotchFilter
from .fixedpoint import check_columns_headroom, fixed_format, quantize_coefficient
from .laws import accumulate, lead_step, p_step, pi_step, pid_step
from .spec import (
    DEFAULT_GAINS,
    KINDS,
    METHODS,
    USES,
    ControllerKind,
    ControllerSpec,
    DiscretisationMethod,
)

__all__ = [
    "DEFAULT_GAINS",
    "KINDS",
    "LAW_CODES",
    "METHODS",
    "USES",
    "Controller",
    "ControllerChain",
    "ControllerKind",
    "ControllerSpec",
    "DiscretisationMethod",
    "LeadController",
    "PController",
    "PIController",
    "PIDController",
    "accumulate",
    "build_controller",
    "discrete_gains",
    "discretize",
    "kernel_columns",
    "lead_step",
    "p_step",
    "pi_gains_from_zero",
    "pi_step",
    "pi_zero_from_gains",
    "pid_gains_from_zeros",
    "pid_step",
    "pid_zeros_from_gains",
]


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
