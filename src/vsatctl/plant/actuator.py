"""Actuator-only plant (SPEC 5.1): BITS(s)/bits(s) = c a / (s (s + a)).

Physically Jeq x'' + Beq x' = F - F_friction - Jeq g_corr; this is the model the thesis used.
"""

from __future__ import annotations

import numpy as np

from .._lazy import control
from .base import PlantModel


class ActuatorPlant(PlantModel):
    kind = "actuator"

    def state_space(self) -> control.StateSpace:
        p = self.p
        a = p.model_pole_a
        gain = p.design_newtons_per_bit / p.mass_kg  # m/s^2 per bit
        A = np.array([[0.0, 1.0], [0.0, -a]])
        B = np.array([[0.0], [gain]])
        C = np.array([[p.bits_per_m, 0.0]])
        return control.ss(A, B, C, 0.0)

    def transfer_function(self) -> control.TransferFunction:
        p = self.p
        ca, a = p.model_gain_ca, p.model_pole_a
        return control.tf([ca], [1.0, a, 0.0])
