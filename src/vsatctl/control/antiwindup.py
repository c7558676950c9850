"""Anti-windup of the PI/PID integrator (issue 14, item 2).

The firmware's PI is u(k) = Kp e(k) + Ki T (e(k) + x(k)), x(k+1) = x(k) + e(k) (SPEC 6); the
integral's contribution is I(k) = Ki T x(k).  :func:`integrator_update` is the one update of x
every PI/PID calls after the drive has been saturated:

* ``none`` (0): x + e.
* ``clamp-sum`` (1): x + e clamped to |x| <= limit (today's accumulated-error limit
  ``--acc-limit``: it bounds the error sum, so the integral can supply only Ki T limit bits).
* ``conditional`` (2): conditional integration -- x is frozen while the command is saturated
  and the error would drive it further into saturation (e u_cmd > 0); and the integral's
  contribution itself is bounded, |Ki T x| <= u_max (``limit`` = u_max / (Ki T)).
* ``back-calculation`` (3): the integral is pulled back by the saturation excess,
  I(k+1) = I(k) + Ki T e(k) + Kt T (u_sat - u_cmd), i.e.
  x(k+1) = x(k) + e(k) + (Kt / Ki) (u_sat - u_cmd), with the same bound |Ki T x| <= u_max.
  Kt [1/s] is the tracking gain (1/Tt; a usual choice is Kt = Ki / Kp = 1/Ti).

Loop order (one controller period): e = r - y; u_cmd = C(e, x) + u_ff; u_sat = sat(u_cmd)
(the drive chain's ±u_max, and the integer PWM); x <- integrator_update(x, e, u_cmd, u_sat,...);
u_sat goes to the delay / plant.  ``u_sat`` is the saturation the controller can know (the
input limit), not the plant's dead zone.

Fixed point (firmware x100), on the firmware's integer grid (control.fixedpoint): errors and x
lie on q = 1/rate^2 of a count and are added as integers; Kt/Ki is quantised to 0.01 (the
integer KT = Kt/Ki x100) and the back-calculation correction is the exact
KT (u_sat - u_cmd) / 100 rounded half away from zero to whole counts; the bound u_max/(Ki T) is
rounded down to whole counts.  With integer errors and gains exact in 0.01 (PI 2.4/5: Kp 2.4,
Ki T 0.05) the fixed-point x equals the float x for none, clamp-sum and conditional, except
where rounding u to an integer moves it across the saturation limit (|u| within 1 of u_max);
u itself differs by at most the two roundings (<= 1 bit).  For back-calculation each update
differs by <= 0.5 + 0.005 |u_sat - u_cmd| (tests/test_antiwindup.py).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from .._jit import njit
from ..errors import ConfigError, is_number
from ._state import state_view
from .fixedpoint import (
    acc_limit_q,
    clamp_int,
    coef_int,
    div_round,
    fixed_format,
    quantize_coefficient,
    to_grid,
)
from .fixedpoint import round_half_away as round_fw
from .laws import pi_step as pi_law

MODES = ("none", "clamp-sum", "conditional", "back-calculation")
NONE, CLAMP_SUM, CONDITIONAL, BACK_CALCULATION = 0, 1, 2, 3


@njit(cache=True)
def integrator_update(
    acc: float,
    error: float,
    u_cmd: float,
    u_sat: float,
    mode: int,
    limit: float,
    kt_over_ki: float,
    fx,
) -> float:
    """x(k+1) from x(k) = ``acc``, e(k), the unsaturated command and the saturated one.

    ``limit``: the accumulated-error limit for clamp-sum, u_max / (Ki T) for conditional and
    back-calculation (inf: none).  ``kt_over_ki``: Kt / Ki (back-calculation only).  ``fx``:
    the fixed-point format (:func:`.fixedpoint.fixed_format`; scale 0: floating point), in
    which x, e lie on the grid q and u_cmd, u_sat are whole counts."""
    if fx[0] != 0.0:
        q = int(fx[1] * fx[1])
        aq, eq = to_grid(acc, q), to_grid(error, q)
        if mode == 2:
            further = (eq > 0 and u_cmd > 0.0) or (eq < 0 and u_cmd < 0.0)
            nq = aq if (u_sat != u_cmd and further) else aq + eq
        elif mode == 3:
            du = int(u_sat) - int(u_cmd)
            nq = aq + eq + div_round(coef_int(kt_over_ki, fx[0]) * du, int(fx[0])) * q
        else:
            nq = aq + eq
        return clamp_int(nq, acc_limit_q(limit if mode != 0 else math.inf, q)) / q
    if mode == 2:  # conditional: freeze while saturated in the error's direction
        if u_sat != u_cmd and error * u_cmd > 0.0:
            new = acc
        else:
            new = acc + error
    elif mode == 3:
        new = acc + error + kt_over_ki * (u_sat - u_cmd)
    else:
        new = acc + error
    if mode != 0:
        if new > limit:
            new = limit
        elif new < -limit:
            new = -limit
    return new


@njit(cache=True)
def pi_step(
    state,
    error: float,
    u_ff: float,
    kp: float,
    kit: float,
    u_max: float,
    mode: int,
    limit: float,
    kt_over_ki: float,
    fx,
) -> float:
    """One PI period with feed-forward and anti-windup; ``state[0]`` = x (accumulated error),
    ``state[1]`` = the last u_cmd (unsaturated, for telemetry).  Returns u_sat [bits].  The
    PI law is control.laws's (exact on the integer grid in fixed point, ``fx``)."""
    acc = state[0]
    u, _ = pi_law(kp, kit, math.inf, fx, error, acc)
    u_cmd = u + u_ff
    if fx[0] != 0.0:
        u_cmd = round_fw(u_cmd)
    u_sat = u_cmd
    if u_sat > u_max:
        u_sat = u_max
    elif u_sat < -u_max:
        u_sat = -u_max
    state[0] = integrator_update(acc, error, u_cmd, u_sat, mode, limit, kt_over_ki, fx)
    state[1] = u_cmd
    return u_sat


@dataclass(frozen=True)
class AntiWindupSpec:
    """How the integrator is kept from winding up; ``acc_limit`` for clamp-sum [BITS],
    ``kt_per_s`` for back-calculation (None: Ki / Kp)."""

    mode: str = "conditional"
    acc_limit: float | None = None
    kt_per_s: float | None = None

    def __post_init__(self):
        if self.mode not in MODES:
            raise ConfigError(f"anti-windup must be one of {', '.join(MODES)}; got {self.mode!r}")
        if self.mode == "clamp-sum":
            if self.acc_limit is None:
                raise ConfigError("anti-windup clamp-sum needs acc_limit (BITS, > 0)")
        elif self.acc_limit is not None:
            raise ConfigError(f"acc_limit applies to anti-windup clamp-sum only, not {self.mode}")
        if self.acc_limit is not None and not (
            is_number(self.acc_limit) and 0 < self.acc_limit <= 1e9
        ):
            raise ConfigError(
                f"acc_limit must be within 0..1e9 BITS (exclusive of 0), got {self.acc_limit!r}"
            )
        if self.kt_per_s is not None:
            if self.mode != "back-calculation":
                raise ConfigError(
                    f"kt applies to anti-windup back-calculation only, not {self.mode}"
                )
            if not (is_number(self.kt_per_s) and 0 < self.kt_per_s <= 1e4):
                raise ConfigError(
                    f"kt must be within 0..1e4 1/s (exclusive of 0), got {self.kt_per_s!r}"
                )

    @property
    def code(self) -> int:
        return MODES.index(self.mode)

    def parameters(
        self, kp: float, ki: float, dt_s: float, u_max_bits: float, *, fixed_point=False, scale=100
    ) -> tuple[int, float, float]:
        """(mode, limit, kt_over_ki) as :func:`integrator_update` takes them."""
        kit = ki * dt_s
        if fixed_point:
            kit = quantize_coefficient(kit, scale)
        if self.mode == "clamp-sum":
            limit = float(self.acc_limit)
        elif self.mode in ("conditional", "back-calculation") and kit > 0:
            limit = u_max_bits / kit
            if fixed_point:
                limit = float(math.floor(limit))
        else:
            limit = math.inf
        kt_ki = 0.0
        if self.mode == "back-calculation" and ki > 0:
            kt = ki / kp if (self.kt_per_s is None and kp > 0) else (self.kt_per_s or 1.0)
            kt_ki = kt / ki
            if fixed_point:
                kt_ki = quantize_coefficient(kt_ki, scale)
        return self.code, limit, kt_ki

    def to_dict(self) -> dict:
        return {k: v for k, v in asdict(self).items() if v is not None}


class AntiWindupPI:
    """The firmware PI with feed-forward input and anti-windup: ``reset()``,
    ``step(error, u_ff=0) -> u_sat``; ``acc`` and ``u_cmd`` after each step."""

    def __init__(
        self,
        kp: float,
        ki: float,
        dt_s: float = 0.01,
        *,
        anti_windup: AntiWindupSpec | None = None,
        u_max_bits: float = 255.0,
        fixed_point: bool = False,
        scale: int = 100,
    ):
        self.kp, self.ki, self.dt_s = float(kp), float(ki), float(dt_s)
        self.anti_windup = anti_windup or AntiWindupSpec()
        self.u_max_bits, self.fixed_point = float(u_max_bits), bool(fixed_point)
        q = (lambda c: quantize_coefficient(c, scale)) if fixed_point else (lambda c: c)
        self._kp, self._kit = q(self.kp), q(self.ki * self.dt_s)
        self._aw = self.anti_windup.parameters(
            self.kp, self.ki, self.dt_s, self.u_max_bits, fixed_point=fixed_point, scale=scale
        )
        import numpy as np

        self._fx = fixed_format(scale if fixed_point else 0, self.dt_s)
        self._state = np.zeros(2)

    def __repr__(self):
        return (
            f"<AntiWindupPI kp={self.kp:g} ki={self.ki:g} T={self.dt_s:g} s "
            f"{self.anti_windup.mode}{' fixed' if self.fixed_point else ''}>"
        )

    def reset(self) -> None:
        self._state[:] = 0.0

    acc = state_view(0, "The accumulated error x [BITS] after the last step.", "_state")
    u_cmd = state_view(1, "The command before saturation [bits] of the last step.", "_state")

    def step(self, error: float, u_ff: float = 0.0) -> float:
        return float(
            pi_step(
                self._state, float(error), float(u_ff), self._kp, self._kit, self.u_max_bits,
                *self._aw, self._fx,
            )
        )  # fmt: skip
