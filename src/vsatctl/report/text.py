"""Wording shared by the report's sections: controllers, trajectories and numbers as prose, every
value from the object it describes (nothing here knows the SF1200)."""

from __future__ import annotations

import math

from ..control import ControllerSpec, TrajectorySpec


def gains(spec: ControllerSpec) -> str:
    """'PI Kp 2.4, Ki 5', 'PID-LPF Kp 2, Ki 3, Kd 0.25', 'lead 300 (s + 20)/(s + 300)'."""
    if spec.kind == "lead":
        k, z, p = spec.lead
        return f"lead {k:g} (s + {z:g})/(s + {p:g})"
    parts = []
    for name, v in (("Kp", spec.kp), ("Ki", spec.ki), ("Kd", spec.kd)):
        if v is not None and not (spec.kind == "p" and name != "Kp"):
            parts.append(f"{name} {v:g}")
    if spec.acc_limit is not None:
        parts.append(f"accumulated-error limit {spec.acc_limit:g}")
    return f"{spec.kind.upper()} " + ", ".join(parts)


def short_gains(spec: ControllerSpec) -> str:
    """'PI 2.4/5', 'PID-LPF 2/3/0.25'."""
    vals = [v for v in (spec.kp, spec.ki, spec.kd) if v is not None]
    return f"{spec.kind.upper()} " + "/".join(f"{v:g}" for v in vals)


def trapezoid(t: TrajectorySpec | None) -> str:
    if t is None:
        return "no trajectory"
    d = t.decel_bits_s2
    if d is None or d == t.accel_bits_s2:
        if t.vmax_bits_s == t.accel_bits_s2:
            return f"V = A = {t.vmax_bits_s:g} BITS/s, BITS/s^2"
        return f"V = {t.vmax_bits_s:g} BITS/s, A = {t.accel_bits_s2:g} BITS/s^2"
    return f"V = {t.vmax_bits_s:g} BITS/s, A = {t.accel_bits_s2:g}, D = {d:g} BITS/s^2"


def notch(spec: ControllerSpec) -> str:
    (wn, z), (n1, n2) = spec.notch, spec.notch_poles
    return f"wn {wn:g} rad/s, zeta {z:g}, poles {n1:g}, {n2:g}"


def lowpass(spec: ControllerSpec) -> str:
    wc, z = spec.lpf
    return f"wc {wc:g} rad/s = {wc / math.tau:.3g} Hz, zeta {z:g}"


def kilo(v: float) -> str:
    """A thousands-separated integer ('10 945'), as the report's prose writes masses."""
    return f"{v:,.0f}".replace(",", " ")


def loss_cell(loss_db: float, beam):
    """A pointing loss [dB] for a table: the number within the main lobe; beyond it (more
    than the beam model's coefficient, the loss at theta = theta_3dB) the 12 (theta /
    theta_3dB)^2 rule no longer describes the beam, and the cell says so."""
    c = beam.coefficient_db
    return f"> {c:g} (off the main lobe)" if loss_db > c else loss_db
