"""The plant family's common interface and the actuator-body integrator with stiction.

Every model is an actuator body of effective mass M(x) and damping B(x) (actuator
coordinates, metres) under the applied force, with stiction and coulomb friction; the flexible
model adds the feedhorn's relative coordinate.  The classes give the LTI views (state space,
transfer functions, linearisations); the simulator's step is the compiled scalar code of
:mod:`.body` (used by :mod:`vsatctl.sim.kernel.step`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import linkage_math as lm
from .._lazy import control
from ..kinematics import ElevationLinkage
from .body import advance_body, linkage_gravity
from .params import AxisParams


@dataclass(frozen=True)
class Stiction:
    """Breakaway band and kinetic friction of the actuator body, in newtons."""

    breakaway_up_n: float  # >= 0: a stopped actuator starts moving up when F > this
    breakaway_down_n: float  # <= 0: ... down when F < this
    coulomb_up_n: float  # kinetic friction magnitude while moving up
    viscous_n_s_per_m: float
    coulomb_down_n: float | None = None  # ... while moving down (None: same as up)

    @property
    def any_friction(self) -> bool:
        return (
            self.breakaway_up_n > 0
            or self.breakaway_down_n < 0
            or self.coulomb_up_n > 0
            or bool(self.coulomb_down_n)
        )

    def advance(self, x, v, mass, damping, force, dt) -> tuple[float, float]:
        """:func:`vsatctl.plant.body.advance_body` with this friction."""
        cd = self.coulomb_up_n if self.coulomb_down_n is None else self.coulomb_down_n
        b = damping + self.viscous_n_s_per_m
        return advance_body(
            float(x), float(v), float(mass), float(damping), float(force), float(dt),
            self.breakaway_up_n, self.breakaway_down_n, self.coulomb_up_n,
            self.viscous_n_s_per_m, cd, self.any_friction, math.exp(-(b / mass) * dt),
        )  # fmt: skip


def clean_tf(sys: control.TransferFunction, rel_tol: float = 1e-9) -> control.TransferFunction:
    """Drop coefficients that are round-off (below ``rel_tol`` of the largest) and the leading
    zeros they leave, so that printed transfer functions read as the maths does."""

    def trim(c):
        c = np.array(c, dtype=float)
        c[np.abs(c) < rel_tol * np.max(np.abs(c))] = 0.0
        nz = np.flatnonzero(c)
        return c[nz[0] :] if nz.size else np.zeros(1)

    num, den = trim(sys.num[0][0]), trim(sys.den[0][0])
    return control.tf(num / den[0], den / den[0])


class PlantModel:
    """Base class of the plant family.  Positions in metres of stroke, output in BITS.

    Subclasses set ``kind`` and implement :meth:`mass_damping` and, where linear,
    :meth:`state_space`.  ``transfer_function()`` is BITS(s)/bits(s) from the control input
    to the potentiometer reading.
    """

    kind = "base"

    def __init__(self, params: AxisParams, linkage: ElevationLinkage):
        self.p = params
        self.linkage = linkage
        g = linkage.geometry
        self._g = g
        self.crank_ref_rad = float(
            np.radians(linkage.pose(params.lumped_mass_stroke_m, limits="mechanical").crank_deg)
        )

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.kind}>"

    # --- LTI ---------------------------------------------------------------------------------
    def state_space(self) -> control.StateSpace:
        raise NotImplementedError

    def transfer_function(self) -> control.TransferFunction:
        """BITS(s)/bits(s) from the state space, with round-off coefficients removed."""
        return clean_tf(control.ss2tf(self.state_space()))

    def open_loop_poles(self) -> np.ndarray:
        return np.sort_complex(np.linalg.eigvals(self.state_space().A))

    # --- simulation (the step itself is vsatctl.sim.kernel.step on plant.body) -------------------
    def mass_damping(self, x: float) -> tuple[float, float]:
        return self.p.mass_kg, self.p.damping_n_s_per_m

    # --- forces resolved through the linkage (evaluated once per controller period) ---------
    def pose_angles(self, x: float) -> tuple[float, float]:
        """Crank angle theta1 and coupler angle thetaA [rad] at stroke ``x`` (scalar maths)."""
        return lm.crank_and_coupler_rad(self._g, x)

    def _gravity_linkage(self, x: float, th1: float, tha: float) -> float:
        p = self.p
        c_ab = math.cos(tha + (th1 - self.crank_ref_rad))
        lever = p.moving_mass_kg * p.crank_m - p.antenna_mass_kg * p.antenna_radius_m
        return linkage_gravity(math.sin(th1 - self.crank_ref_rad), c_ab, lever, p.crank_m)

    def gravity_force_n(self, x: float, mode: str) -> float:
        """Gravity on the actuator (positive = extending).

        "constant": -Jeq g_corr (the actuator-only model's correction, thesis Fig. 3.19).
        "linkage": -(Mm L1 - Ma Ra) g sin(theta_b) / (L1 cos(theta_a + theta_b))  (eq. 3.18).
        """
        if mode == "off":
            return 0.0
        if mode == "constant":
            return -self.p.mass_kg * self.p.gravity_corr_m_s2
        th1, tha = self.pose_angles(x)
        return self._gravity_linkage(x, th1, tha)
