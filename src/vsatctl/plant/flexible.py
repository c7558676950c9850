"""Flexible feedhorn (SPEC 5.4): the actuator mass Jeq (damping Beq) coupled through a spring
Ka = Ma wna^2 and a damper Ba = 2 zeta wna Ma to the antenna mass Ma.

The potentiometer measures the actuator; the feedhorn deflection q = y - x is reported.  In the
simulator the damping ratio is ``feedhorn_zeta_motion`` (0.05) while the actuator moves and
``feedhorn_zeta`` (0.0133) while it is stopped; the relative coordinate obeys
q'' + 2 zeta wn q' + wn^2 q = -x'' and is integrated exactly for the step's mean acceleration.
"""

from __future__ import annotations

import numpy as np

from .._lazy import control
from .base import PlantModel, clean_tf


class FlexiblePlant(PlantModel):
    kind = "flexible"

    def __init__(self, params, linkage, *, zeta: float | None = None):
        super().__init__(params, linkage)
        self.zeta = params.feedhorn_zeta_motion if zeta is None else zeta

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
        B = np.array([[0.0], [p.design_newtons_per_bit / j], [0.0], [0.0]])
        C = np.array([[p.bits_per_m, 0.0, 0.0, 0.0]])
        return control.ss(A, B, C, 0.0)

    def transfer_function(self, zeta: float | None = None) -> control.TransferFunction:
        """BITS(s)/bits(s) with the feedhorn damping ``zeta`` (default: in motion, 0.05)."""
        return clean_tf(control.ss2tf(self.state_space(zeta)))
