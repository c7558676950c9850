"""Linearised antenna (SPEC 5.2): K1 x'' + K2 x' + K3 x = F about theta_b = 0, x_m0.

K1 = Jeq + k Ma Ra^2, K2 = Beq + k Ba, K3 = (g / (L1 A1)) Mm - g k Ma Ra, k = 1 / (A1 L1^2),
A1 = C1 / (LR + x_m0).  With the profile's inconclusive Mm, Ra, K3 is negative: the open loop
has an unstable real root, which :meth:`open_loop_poles` reports.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._lazy import control
from .base import PlantModel
from .params import G_M_S2


@dataclass(frozen=True)
class LinearizedCoefficients:
    k_per_m2: float
    g_over_l1a1_per_s2: float
    gk_per_s2_m: float
    a1: float
    k1_kg: float
    k2_n_s_per_m: float
    k3_n_per_m: float


class LinearizedPlant(PlantModel):
    kind = "linearized"

    def coefficients(self) -> LinearizedCoefficients:
        p, g = self.p, self._g
        a1 = g.c1 / (g.actuator_chassis_m + p.lumped_mass_stroke_m)
        k = 1.0 / (a1 * p.crank_m**2)
        ba = p.feedhorn_damping_n_s_per_m()
        return LinearizedCoefficients(
            k_per_m2=k,
            g_over_l1a1_per_s2=G_M_S2 / (p.crank_m * a1),
            gk_per_s2_m=G_M_S2 * k,
            a1=a1,
            k1_kg=p.mass_kg + k * p.antenna_mass_kg * p.antenna_radius_m**2,
            k2_n_s_per_m=p.damping_n_s_per_m + k * ba,
            k3_n_per_m=G_M_S2 / (p.crank_m * a1) * p.moving_mass_kg
            - G_M_S2 * k * p.antenna_mass_kg * p.antenna_radius_m,
        )

    def state_space(self) -> control.StateSpace:
        c, p = self.coefficients(), self.p
        A = np.array([[0.0, 1.0], [-c.k3_n_per_m / c.k1_kg, -c.k2_n_s_per_m / c.k1_kg]])
        B = np.array([[0.0], [p.design_newtons_per_bit / c.k1_kg]])
        return control.ss(A, B, np.array([[p.bits_per_m, 0.0]]), 0.0)

    def mass_damping(self, x: float) -> tuple[float, float]:
        c = self.coefficients_cached
        return c.k1_kg, c.k2_n_s_per_m

    @property
    def coefficients_cached(self) -> LinearizedCoefficients:
        c = self.__dict__.get("_coef")
        if c is None:
            c = self.__dict__["_coef"] = self.coefficients()
        return c

    def _gravity_linkage(self, x: float, th1: float, tha: float) -> float:
        return -self.coefficients_cached.k3_n_per_m * (x - self.p.lumped_mass_stroke_m)
