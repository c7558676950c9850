"""Full nonlinear antenna (SPEC 5.3, Newton-Euler, thesis eq. 3.18).

F = Jeq x'' + Beq x' + (Ma Ra^2 theta_b'' + Ba theta_b' + (Mm L1 - Ma Ra) g sin theta_b)
    / (L1 cos(theta_a + theta_b)),
with theta_b = theta1(x) - theta1(x_m0) from the kinematics and the arc approximation
theta_b' = x' / L1.  The load's inertia and damping make a stroke-dependent effective mass and
damping; its gravity term is applied when gravity is on ("linkage").  The actuator's own mass
and damping are Jeq and a Jeq (the thesis's Mm x_m'' + Bm x_m' with the identified values).
"""

from __future__ import annotations

import numpy as np

from vsatctl._lazy import control

from .base import PlantModel


class NonlinearPlant(PlantModel):
    kind = "nonlinear"

    def mass_terms(self, x: float, load_inertia: float = 0.0) -> tuple[float, float, float]:
        """(M, B, dM/dx) at ``x``: Lagrange (M = Jeq + (Ma Ra^2 + Mm L1^2 + I_load)
        theta1'^2 - Mm, B = Beq + Ba theta1'^2, ``load_inertia`` I_load = m lever^2 of an added
        load) or the thesis's eq. 3.18 (dM/dx 0, no added inertia)."""
        if self.moment_arm != "lagrange":
            return (*self.mass_damping(x), 0.0)
        p = self.p
        _, _, sphi, cphi, _, _ = self.pose_terms(x)
        d1 = 1.0 / (p.crank_m * sphi)
        da = -cphi / ((self._g.actuator_chassis_m + x) * sphi)
        d2 = -p.crank_m * cphi * (d1 - da) * d1 * d1
        i_sum = p.antenna_mass_kg * p.antenna_radius_m**2 + p.moving_mass_kg * p.crank_m**2
        i_sum = i_sum + load_inertia
        m = p.mass_kg + i_sum * d1 * d1 - p.moving_mass_kg
        b = p.damping_n_s_per_m + p.feedhorn_damping_n_s_per_m() * d1 * d1
        return m, b, 2.0 * i_sum * d1 * d2

    def mass_damping(self, x: float) -> tuple[float, float]:
        """The thesis's eq. 3.18 mass and damping."""
        p = self.p
        cab = self.pose_terms(x)[5]
        den = p.crank_m**2 * cab
        m = p.mass_kg + p.antenna_mass_kg * p.antenna_radius_m**2 / den
        b = p.damping_n_s_per_m + p.feedhorn_damping_n_s_per_m() / den
        return m, b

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
        B = np.array([[0.0], [p.newtons_per_bit / m]])
        return control.ss(A, B, np.array([[p.bits_per_m, 0.0]]), 0.0)
