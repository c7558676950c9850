"""The plant family's common interface and the actuator-body integrator with stiction.

Every model advances an actuator body of effective mass M(x) and damping B(x) (actuator
coordinates, metres) under the applied force, with stiction and coulomb friction; the flexible
model adds the feedhorn's relative coordinate.  Between two calls forces are frozen, and the
body's motion is integrated exactly (exponential solution of M v' + B v = F), including the
instant a moving actuator stops.  Scalar Python floats: this is the simulator's inner loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vsatctl import linkage_math as lm
from vsatctl._lazy import control
from vsatctl.kinematics import ElevationLinkage
from vsatctl.plant.params import G_M_S2, AxisParams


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


FREE = Stiction(0.0, 0.0, 0.0, 0.0)


def advance_body(
    x: float, v: float, mass: float, damping: float, force: float, dt: float, st: Stiction
) -> tuple[float, float]:
    """Advance position ``x`` [m] and velocity ``v`` [m/s] over ``dt`` with frozen ``force``.

    ``force`` is every force on the body except damping and friction.  A stopped body stays
    stopped while ``breakaway_down_n <= force <= breakaway_up_n``; a moving body feels the
    kinetic friction of its direction and stops exactly when its velocity reaches zero.
    """
    b = damping + st.viscous_n_s_per_m
    rate = b / mass
    t_left = dt
    sticky = st.any_friction
    c_up = st.coulomb_up_n
    c_down = c_up if st.coulomb_down_n is None else st.coulomb_down_n
    for _ in range(4):  # at most: move, stop, break away the other way, move
        if v == 0.0:
            if sticky and st.breakaway_down_n <= force <= st.breakaway_up_n:
                return x, 0.0
            if force == 0.0:
                return x, 0.0
            sgn = 1.0 if force > 0.0 else -1.0
            if (force - sgn * (c_up if sgn > 0 else c_down)) * sgn <= 0.0:
                return x, 0.0  # drive does not exceed kinetic friction: stays put
        else:
            sgn = 1.0 if v > 0.0 else -1.0
        f_net = force - sgn * (c_up if sgn > 0 else c_down)
        v_inf = f_net / b
        decay = math.exp(-rate * t_left)
        v_end = v_inf + (v - v_inf) * decay
        if v_end * sgn >= 0.0 or not sticky:
            x += v_inf * t_left + (v - v_inf) * (1.0 - decay) / rate
            return x, v_end
        # velocity reaches zero inside the step: stop there, then re-check stiction
        t_zero = -math.log(v_inf / (v_inf - v)) / rate
        x += v_inf * t_zero + (v - v_inf) * (1.0 - math.exp(-rate * t_zero)) / rate
        v = 0.0
        t_left -= t_zero
        if t_left <= 1e-12:
            break
    return x, v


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
        self._crank_ref = float(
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

    # --- simulation --------------------------------------------------------------------------
    def initial_state(self, stroke_m: float) -> list[float]:
        return [float(stroke_m), 0.0]

    def mass_damping(self, x: float) -> tuple[float, float]:
        return self.p.mass_kg, self.p.damping_n_s_per_m

    def advance(
        self,
        state: list[float],
        force_n: float,
        dt: float,
        st: Stiction,
        mass: float,
        damping: float,
    ) -> None:
        """Advance ``state`` in place over ``dt`` under the frozen applied force."""
        x, v = advance_body(state[0], state[1], mass, damping, force_n, dt, st)
        state[0], state[1] = x, v

    def deflection_m(self, state: list[float]) -> float:
        return 0.0

    # --- forces resolved through the linkage (evaluated once per controller period) ---------
    def pose_angles(self, x: float) -> tuple[float, float]:
        """Crank angle theta1 and coupler angle thetaA [rad] at stroke ``x`` (scalar maths)."""
        return lm.crank_and_coupler_rad(self._g, x)

    #: "lagrange" (every force through dtheta1/dx) or "thesis-eq-3.18"; wind model (0
    #: physical, 1 thesis) and the wind's lever: set by the engine from the profile/effects
    moment_arm = "lagrange"
    wind_mode = 0
    wind_lever_m = 0.0

    def external_force_n(
        self, x: float, gravity: str, load_kg: float, lever_m: float, wind_n: float
    ) -> float:
        """Gravity, added load and wind (``wind_n`` = q V|V|) on the actuator at stroke ``x``
        (one pose solution)."""
        if gravity == "constant":
            f = -self.p.mass_kg * self.p.gravity_corr_m_s2
        elif gravity == "off":
            f = 0.0
        else:
            f = None
        if f is not None and load_kg == 0.0 and wind_n == 0.0:
            return f
        th1, tha = self.pose_angles(x)
        p, g = self.p, self._g
        if f is None:
            f = self._gravity_linkage(x, th1, tha)
        if load_kg:
            elev = th1 + g.point_angle_rad + g.crank_reflector_angle_rad - math.pi
            f += load_kg * G_M_S2 * lever_m * math.cos(elev) / (p.crank_m * math.sin(th1 - tha))
        if wind_n:
            if self.wind_mode == 0:
                # torque lever q V|V| cos(el)|cos(el)| through the arm dtheta1/dx
                elev = th1 + g.point_angle_rad + g.crank_reflector_angle_rad - math.pi
                c = math.cos(elev)
                share = self.wind_lever_m * c * abs(c) / (p.crank_m * math.sin(th1 - tha))
            else:
                share = math.cos(math.pi / 2 - th1 - tha)
            f += wind_n * share
        return f

    def _gravity_linkage(self, x: float, th1: float, tha: float) -> float:
        p = self.p
        if self.moment_arm == "lagrange":
            # -dU/dx, U = g (Ma Ra cos theta_b - Mm L1 sin theta1), through dtheta1/dx
            return (
                G_M_S2
                * (
                    (p.antenna_mass_kg * p.antenna_radius_m) * math.sin(th1 - self._crank_ref)
                    + (p.moving_mass_kg * p.crank_m) * math.cos(th1)
                )
                / (p.crank_m * math.sin(th1 - tha))
            )
        tb = th1 - self._crank_ref
        lever = p.moving_mass_kg * p.crank_m - p.antenna_mass_kg * p.antenna_radius_m
        return -lever * G_M_S2 * math.sin(tb) / (p.crank_m * math.cos(tha + tb))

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
