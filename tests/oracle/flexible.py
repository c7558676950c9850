"""Flexible feedhorn (SPEC 5.4): the actuator mass Jeq (damping Beq) coupled through a spring
Ka = Ma wna^2 and a damper Ba = 2 zeta wna Ma to the antenna mass Ma.

The potentiometer measures the actuator; the feedhorn deflection q = y - x is reported.  In the
simulator the damping ratio is ``feedhorn_zeta_motion`` (0.05) while the actuator moves and
``feedhorn_zeta`` (0.0133) while it is stopped; the relative coordinate obeys
q'' + 2 zeta wn q' + wn^2 q = -x'' and is integrated exactly for the step's mean acceleration.
"""

from __future__ import annotations

import math

import numpy as np

from vsatctl._lazy import control

from .base import PlantModel, Stiction, advance_body, clean_tf


def _oscillator_step(wn: float, zeta: float, dt: float) -> tuple[tuple[float, ...], float]:
    """Exact transition matrix of q'' + 2 zeta wn q' + wn^2 q = 0 over dt (underdamped)."""
    wd = wn * math.sqrt(1.0 - zeta * zeta)
    e = math.exp(-zeta * wn * dt)
    c, s = math.cos(wd * dt), math.sin(wd * dt)
    k = zeta * wn / wd
    phi = (e * (c + k * s), e * s / wd, -e * wn * wn * s / wd, e * (c - k * s))
    return phi, wn * wn


class FlexiblePlant(PlantModel):
    kind = "flexible"

    def __init__(self, params, linkage, *, zeta: float | None = None):
        super().__init__(params, linkage)
        self.zeta = params.feedhorn_zeta_motion if zeta is None else zeta
        self._phi_cache: dict = {}

    def state_space(self, zeta: float | None = None) -> control.StateSpace:
        """States [x, x', y, y']; input PWM bits; output BITS of the actuator.  ``zeta``
        defaults to the in-motion damping (SPEC 5: use 0.05 during motion)."""
        p = self.p
        z = self.zeta if zeta is None else zeta
        ka, ba = p.feedhorn_spring_n_per_m(), p.feedhorn_damping_n_s_per_m(z)
        j, b, ma = p.mass_kg, p.damping_n_s_per_m, p.antenna_mass_kg
        A = np.array(
            [
                [0.0, 1.0, 0.0, 0.0],
                [-ka / j, -(b + ba) / j, ka / j, ba / j],
                [0.0, 0.0, 0.0, 1.0],
                [ka / ma, ba / ma, -ka / ma, -ba / ma],
            ]
        )
        B = np.array([[0.0], [p.newtons_per_bit / j], [0.0], [0.0]])
        C = np.array([[p.bits_per_m, 0.0, 0.0, 0.0]])
        return control.ss(A, B, C, 0.0)

    def transfer_function(self, zeta: float | None = None) -> control.TransferFunction:
        """BITS(s)/bits(s) with the feedhorn damping ``zeta`` (default: in motion, 0.05)."""
        return clean_tf(control.ss2tf(self.state_space(zeta)))

    def initial_state(self, stroke_m: float) -> list[float]:
        return [float(stroke_m), 0.0, 0.0, 0.0]

    def advance(self, state, force_n, dt, st: Stiction, mass, damping) -> None:
        p = self.p
        x0, v0, q, qd = state
        ka = p.feedhorn_spring_n_per_m()
        moving = v0 != 0.0
        zeta = p.feedhorn_zeta_motion if moving else p.feedhorn_zeta
        ba = p.feedhorn_damping_n_s_per_m(zeta)
        coupling = ka * q + ba * qd  # the feedhorn pulls on the actuator
        x1, v1 = advance_body(x0, v0, mass, damping, force_n + coupling, dt, st)
        acc = (v1 - v0) / dt
        key = (zeta, dt)
        if key not in self._phi_cache:
            self._phi_cache[key] = _oscillator_step(p.feedhorn_wn_rad_s, zeta, dt)
        (f11, f12, f21, f22), wn2 = self._phi_cache[key]
        q_eq = -acc / wn2
        dq = q - q_eq
        state[0], state[1] = x1, v1
        state[2] = q_eq + f11 * dq + f12 * qd
        state[3] = f21 * dq + f22 * qd

    def deflection_m(self, state) -> float:
        return state[2]
