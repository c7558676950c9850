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
        self._crank_ref = float(lm.crank_angle_rad(g, params.lumped_mass_stroke_m))
        # the pose's constants: L0 = |(C1, C2)|, theta0 = atan2(C2, C1), and the offset from
        # theta1 to the elevation
        self._l0 = math.hypot(g.c1, g.c2)
        self._cs0 = (g.c1 / self._l0, g.c2 / self._l0)
        self._cs_ref = (math.cos(self._crank_ref), math.sin(self._crank_ref))
        off = g.point_angle_rad + g.crank_reflector_angle_rad - math.pi
        self._cs_off = (math.cos(off), math.sin(off))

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
    def pose_sc(self, x: float) -> tuple[float, float, float, float]:
        """(cos theta1, sin theta1, cos thetaA, sin thetaA) at stroke ``x``: the law of cosines
        for theta1 - theta0, the angle sum for theta1, the actuator vector for thetaA."""
        g, l0 = self._g, self._l0
        c0, s0 = self._cs0
        s = g.actuator_chassis_m + x
        u = (l0 * l0 + g.crank_m * g.crank_m - s * s) / (2.0 * g.crank_m * l0)
        u = max(-1.0, min(1.0, u))
        sb = math.sqrt(1.0 - u * u)
        ct, st = c0 * u - s0 * sb, s0 * u + c0 * sb
        return ct, st, (g.c1 - g.crank_m * ct) / s, (g.c2 - g.crank_m * st) / s

    def pose_terms(self, x: float) -> tuple[float, float, float, float, float, float]:
        """(cos theta1, sin theta1, sin phi, cos phi, sin thetaB, cos(thetaA + thetaB)),
        phi = theta1 - thetaA, thetaB = theta1 - theta1(x_m0), by the angle identities."""
        ct, st, ca, sa = self.pose_sc(x)
        cr, sr = self._cs_ref
        stb = st * cr - ct * sr
        ctb = ct * cr + st * sr
        return ct, st, st * ca - ct * sa, ct * ca + st * sa, stb, ca * ctb - sa * stb

    def crank_angle_rad(self, x: float) -> float:
        """theta1 [rad] in [0, 2 pi)."""
        ct, st, _, _ = self.pose_sc(x)
        th1 = math.atan2(st, ct)
        return th1 + 2.0 * math.pi if th1 < 0.0 else th1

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
        ct, st, sphi, _, stb, cab = self.pose_terms(x)
        p = self.p
        if f is None:
            f = self._gravity_linkage(x, ct, sphi, stb, cab)
        if load_kg or wind_n:
            co, so = self._cs_off
            cos_el = ct * co - st * so  # cos(theta1 + thetaP + theta_beta - pi)
        if load_kg:
            f += load_kg * G_M_S2 * lever_m * cos_el / (p.crank_m * sphi)
        if wind_n:
            if self.wind_mode == 0:
                # torque lever q V|V| cos(el)|cos(el)| through the arm dtheta1/dx
                share = self.wind_lever_m * cos_el * abs(cos_el) / (p.crank_m * sphi)
            else:
                _, _, ca, sa = self.pose_sc(x)
                share = st * ca + ct * sa  # cos(90 deg - theta1 - thetaA)
            f += wind_n * share
        return f

    def _gravity_linkage(self, x: float, ct: float, sphi: float, stb: float, cab: float) -> float:
        p = self.p
        if self.moment_arm == "lagrange":
            # -dU/dx, U = g (Ma Ra cos theta_b - Mm L1 sin theta1), through dtheta1/dx
            ma_ra = p.antenna_mass_kg * p.antenna_radius_m
            mm_l1 = p.moving_mass_kg * p.crank_m
            return G_M_S2 * (ma_ra * stb + mm_l1 * ct) / (p.crank_m * sphi)
        lever = p.moving_mass_kg * p.crank_m - p.antenna_mass_kg * p.antenna_radius_m
        return -lever * G_M_S2 * stb / (p.crank_m * cab)

    def gravity_force_n(self, x: float, mode: str) -> float:
        """Gravity on the actuator (positive = extending).

        "constant": -Jeq g_corr (the actuator-only model's correction, thesis Fig. 3.19).
        "linkage": -(Mm L1 - Ma Ra) g sin(theta_b) / (L1 cos(theta_a + theta_b))  (eq. 3.18).
        """
        if mode == "off":
            return 0.0
        if mode == "constant":
            return -self.p.mass_kg * self.p.gravity_corr_m_s2
        ct, _, sphi, _, stb, cab = self.pose_terms(x)
        return self._gravity_linkage(x, ct, sphi, stb, cab)
