"""The quantised integer coefficients of a controller: the firmware's numbers (issue 28).

A pure function of a fixed-point :class:`~vsatctl.control.pid.ControllerSpec`, its period and
the fixed-point scale: every coefficient is the simulator's own, quantised by the same
``quantize_coefficient`` and multiplied by the scale, so the generated C, the SIL and the
kernel compute with exactly these numbers (``ResolvedLoop.coefficients`` holds them).  Units:
counts (potentiometer BITS), q = 1/rate^2 of a count.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError
from .filters import lowpass_coefficients, notch_coefficients
from .fixedpoint import ACC_GUARD_Q, INT64_HEADROOM, quantize_coefficient, worst_intermediate
from .pid import ControllerSpec, LeadController, discretize

KIND_CODES = {"none": 0, "p": 1, "lead": 2, "pi": 3, "pid": 4}
#: ControllerSpec kind -> (core kind, low-pass, notch)
KIND_LAYOUT = {
    "p": ("p", False, False),
    "lead": ("lead", False, False),
    "pi": ("pi", False, False),
    "pid": ("pid", False, False),
    "pi-notch": ("pi", False, True),
    "pid-lpf": ("pid", True, False),
    "notch": ("none", False, True),
}

def coefficient_int(value: float, scale: int) -> int:
    """The firmware integer of a coefficient: the simulator's quantised value times scale."""
    return int(round(quantize_coefficient(float(value), scale) * scale))


@dataclass(frozen=True)
class CtrlParams:
    """The C ``vsat_ctrl_params_t`` of one controller."""

    kind: str
    has_lpf: bool = False
    has_notch: bool = False
    kp: int = 0
    kit: int = 0
    kd: int = 0
    lead: tuple[int, int, int] = (0, 0, 0)  # b0, b1, a1
    acc_limit_q: int = ACC_GUARD_Q
    lpf: tuple[int, int, int, int, int] = (0, 0, 0, 0, 0)  # b0 b1 b2 a1 a2
    notch: tuple[int, int, int, int, int] = (0, 0, 0, 0, 0)
    source: dict = field(default_factory=dict)  # the float values, for the header comments

    def flat(self) -> list[int]:
        """The struct as a flat list (the order of the SIL shim)."""
        return [
            KIND_CODES[self.kind],
            int(self.has_lpf),
            int(self.has_notch),
            self.kp,
            self.kit,
            self.kd,
            *self.lead,
            self.acc_limit_q,
            *self.lpf,
            *self.notch,
        ]


def _biquad(b, a, scale: int) -> tuple[int, int, int, int, int]:
    return (*(coefficient_int(v, scale) for v in b), *(coefficient_int(v, scale) for v in a[1:]))


def ctrl_params(spec: ControllerSpec, dt_s: float, scale: int, q: int) -> CtrlParams:
    """The integer controller of ``spec`` (a fixed-point :class:`ControllerSpec`)."""
    core, has_lpf, has_notch = KIND_LAYOUT[spec.kind]
    kw: dict = {"kind": core, "has_lpf": has_lpf, "has_notch": has_notch, "source": {}}
    src = kw["source"]
    if core in ("p", "pi", "pid"):
        kw["kp"], src["kp"] = coefficient_int(spec.kp, scale), spec.kp
    if core in ("pi", "pid"):
        kw["kit"], src["ki T"] = coefficient_int(spec.ki * dt_s, scale), spec.ki * dt_s
    if core == "pid":
        kw["kd"], src["kd"] = coefficient_int(spec.kd, scale), spec.kd
    if core == "lead":
        k, z, p = spec.lead
        d = discretize(LeadController(k, z, p, dt_s).continuous_tf(), dt_s, spec.method)
        num, den = np.atleast_1d(d.num[0][0]), np.atleast_1d(d.den[0][0])
        num, den = num / den[0], den / den[0]
        if len(den) != 2 or len(num) > 2:
            raise ConfigError(f"the firmware's lead is first order; {spec.method} gave {d}")
        num = np.concatenate([np.zeros(2 - len(num)), num])
        kw["lead"] = tuple(coefficient_int(v, scale) for v in (num[0], num[1], den[1]))
        src["lead b0, b1, a1"] = (float(num[0]), float(num[1]), float(den[1]))
    if spec.acc_limit is not None:
        lim_q = spec.acc_limit * q
        if abs(lim_q - round(lim_q)) > 1e-6:
            raise ConfigError(
                f"acc_limit must be a multiple of 1/{q} BITS for the firmware, "
                f"got {spec.acc_limit:g}"
            )
        kw["acc_limit_q"], src["acc_limit"] = int(round(lim_q)), spec.acc_limit
    if has_lpf:
        b, a = lowpass_coefficients(spec.lpf[0], spec.lpf[1], dt_s)
        kw["lpf"], src["lpf b, a"] = _biquad(b, a, scale), (b.tolist(), a.tolist())
    if has_notch:
        n1, n2 = spec.notch_poles
        b, a = notch_coefficients(spec.notch[0], spec.notch[1], n1, n2, dt_s)
        kw["notch"], src["notch b, a"] = _biquad(b, a, scale), (b.tolist(), a.tolist())
    cp = CtrlParams(**kw)
    _check_headroom(cp, dt_s, q)
    return cp


def _check_headroom(cp: CtrlParams, dt_s: float, q: int) -> None:
    """Every int64 product of the core stays below 2^62 for errors within the sensor range."""
    worst = worst_intermediate(
        cp.kp, cp.kit, cp.kd, cp.acc_limit_q, cp.lead[:2], cp.lpf[:3], cp.notch[:3],
        round(1 / dt_s), q, (cp.lead[2], *cp.lpf[3:], *cp.notch[3:]),
    )  # fmt: skip
    if worst >= INT64_HEADROOM:
        raise ConfigError(
            "controller gains too large for the firmware's 64-bit fixed point "
            f"(worst intermediate {worst:.3g} >= 2^62); lower the gains or set acc_limit"
        )
