"""Full nonlinear antenna (SPEC 5.3, Newton-Euler, thesis eq. 3.18).

F = Jeq x'' + Beq x' + (Ma Ra^2 theta_b'' + Ba theta_b' + (Mm L1 - Ma Ra) g sin theta_b)
    / (L1 cos(theta_a + theta_b)),
with theta_b = theta1(x) - theta1(x_m0) from the kinematics and the arc approximation
theta_b' = x' / L1.  The load's inertia and damping make a stroke-dependent effective mass and
damping; its gravity term is applied when gravity is on ("linkage").  The actuator's own mass
and damping are Jeq and a Jeq (the thesis's Mm x_m'' + Bm x_m' with the identified values).
"""

from __future__ import annotations

import math

import numpy as np

from .._lazy import control
from .base import PlantModel
from .body import nonlinear_mass_damping


class NonlinearPlant(PlantModel):
    kind = "nonlinear"

    def mass_damping(self, x: float) -> tuple[float, float]:
        """Effective mass and damping at stroke ``x`` (the simulator's block, plant.body)."""
        p = self.p
        th1, tha = self.pose_angles(x)
        c_ab = math.cos(tha + (th1 - self.crank_ref_rad))
        ma_ra2 = p.antenna_mass_kg * p.antenna_radius_m**2
        return nonlinear_mass_damping(
            c_ab, p.crank_m**2, p.mass_kg, p.damping_n_s_per_m, ma_ra2,
            p.feedhorn_damping_n_s_per_m(),
        )  # fmt: skip

    def state_space(self, stroke_m: float | None = None) -> control.StateSpace:
        """Linearisation about ``stroke_m`` (default: x_m0), gravity included."""
        p = self.p
        x0 = p.lumped_mass_stroke_m if stroke_m is None else float(stroke_m)
        m, b = self.mass_damping(x0)
        h = 1e-6
        k = -(self.gravity_force_n(x0 + h, "linkage") - self.gravity_force_n(x0 - h, "linkage")) / (
            2 * h
        )
        A = np.array([[0.0, 1.0], [-k / m, -b / m]])
        B = np.array([[0.0], [p.design_newtons_per_bit / m]])
        return control.ss(A, B, np.array([[p.bits_per_m, 0.0]]), 0.0)
