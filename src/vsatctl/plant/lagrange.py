"""Rigid-body dynamics of the elevation axis by Lagrange in the stroke x = LS (SPEC 5.3).

Derivation (one coordinate x; every angle a function of it through the kinematics of SPEC 3).

* Crank: theta1(x) on the feasible branch, thetaA(x) the coupler angle, phi = theta1 - thetaA
  (the transmission angle is mu = 180 deg - phi).  Differentiating the vector loop:
      theta1'  = 1 / (L1 sin phi)                       (the virtual-work arm, rad/m)
      thetaA'  = -1 / ((LR + x) tan phi)
      theta1'' = -L1 cos phi (theta1' - thetaA') theta1'^2
  Singular only where sin phi = 0: the lock, LR + x = L0 + L1 (0.2017 m for SF1200).
* Masses.  The identified actuator mass Jeq carries every axial motion of the actuator (its
  motor and screw reflected, and its moving mass Mm along its axis).  The lumped reflector +
  feedhorn mass Ma sits at Ra from the elevation axis on the crank body, vertical at x_m0
  (angle theta_b = theta1 - theta1(x_m0) from the vertical).  Mm is lumped at the
  actuator-crank joint (the thesis's free body: its weight reaches the crank there), so it
  also swings with the actuator: its speed is L1 theta1' x', of which x' is axial (in Jeq)
  and x' cot(phi) transverse.  Kinetic energy T = 1/2 M(x) x'^2 with
      M(x) = Jeq + Ma Ra^2 theta1'^2 + Mm (L1^2 theta1'^2 - 1)      [= ... + Mm cot^2 phi]
      M'(x) = 2 (Ma Ra^2 + Mm L1^2) theta1' theta1''
* Potential energy (heights from the forward kinematics, relative to the elevation axis):
      U(x) = g (Ma Ra cos theta_b - Mm L1 sin theta1)
  gravity's generalized force Q_g = -dU/dx = g (Ma Ra sin theta_b + Mm L1 cos theta1) theta1'.
* Lagrange: d/dt(dT/dx') - dT/dx = Q gives
      M(x) x'' + 1/2 M'(x) x'^2 = F_drive + Q_g + Q_loads + Q_wind - B(x) x' - friction,
  with the antenna damper Ba on theta_b as Rayleigh dissipation, B(x) = Beq + Ba theta1'^2,
  and every torque tau about the elevation axis entering as Q = tau theta1' (one arm for all).
  Linearised at x_m0 this is the thesis's K1 x'' + K2 x' + K3 x = F (SPEC 5.2) but for its arc
  approximation dtheta_b/dx ~ 1/L1 in one factor (K3 differs by 1/A1 - 1 = 0.6 %).

``moment_arm = "thesis-eq-3.18"`` keeps the printed Newton-Euler form instead: arm
1/(L1 cos(theta_a + theta_b)), M = Jeq + Ma Ra^2 / (L1^2 cos(theta_a + theta_b)), no
velocity-squared term, gravity -(Mm L1 - Ma Ra) g sin(theta_b) / (L1 cos(theta_a + theta_b)).
cos(theta_a + theta_b) vanishes at stroke 0.19925 m = 8032.7 BITS (136.93 deg), inside the
mechanical travel (SF1200, lock at 0.2017 m): 3.3 BITS past it, at 8036.0 BITS (137.14 deg),
M = -253 kg and the gravity is -72.6 kN (at 8033 BITS, M = -1.3e5 kg).  Near the top of the
operating range it also overstates gravity: 791 N at 118 deg against the Lagrange 695 N.  It
exists only to reproduce the thesis's figures.

This module derives the model; it does not implement it a second time.  Every term (the pose,
dtheta1/dx and d2theta1/dx2, M, M', B, gravity as -dU/dx, an added load's inertia and force,
the wind, the thesis's eq. 3.18) is a scalar primitive of :mod:`vsatctl.plant.body`, the one
copy the simulator's kernel (sim/kernel.py) steps; the scalar functions here only apply those
primitives to the flat float64 parameter array of :func:`axis_params` (layout in the index
constants below, the lumped masses' products as the kernel's columns hold them), so the
design-time terms equal the step's bit for bit.  :class:`NonlinearDynamics` wraps them with
unit-named, vectorised, range-checked methods.  The derivation's proofs are tests, independent
of the primitives (tests/test_lagrange.py: energy conservation of a free swing, gravity and
load forces against finite differences of the potential from the forward kinematics of
linkage_math, M' against a difference of M, the linearisation against SPEC 5.2).

In the thesis's mode an added load and the physical wind still reach the actuator through
dtheta1/dx, and the load adds no inertia (the printed equation has none): as the kernel.
"""

from __future__ import annotations

import math

import numpy as np

from .. import linkage_math as lm
from .._jit import njit
from ..errors import ConfigError, is_number, require_finite
from ..kinematics import ElevationLinkage
from ..profile import Profile, load_profile
from .body import (
    crank_angle,
    crank_rates,
    lagrange_gravity,
    lagrange_mass_damping,
    linkage_force,
    linkage_gravity,
    load_cos_elevation,
    load_inertia,
    lumped_terms,
    nonlinear_mass_damping,
    pose_arms,
    wind_cosine,
    wind_pressure,
    wind_share,
)
from .body import pose as body_pose
from .params import AxisParams
from .wind import THESIS_COEFF_N_S2_M2, half_rho_cd_area

MOMENT_ARMS = ("lagrange", "thesis-eq-3.18")

# --- layout of the parameter array -----------------------------------------------------------
C1 = 0  # L0 cos(theta0) [m]
C2 = 1  # L0 sin(theta0) [m]
L1 = 2  # crank [m]
LR = 3  # actuator chassis [m]
TH1_REF = 4  # theta1(x_m0) [rad]: the lumped mass is vertical there
EL_OFFSET = 5  # elevation = theta1 + EL_OFFSET [rad] (thetaP + theta_beta - pi)
JEQ = 6  # actuator effective mass [kg]
BEQ = 7  # actuator effective damping [N s/m]
MA = 8  # lumped reflector + feedhorn mass [kg]
RA = 9  # its radius from the elevation axis [m]
MM = 10  # actuator moving mass, lumped at the actuator-crank joint [kg]
BA = 11  # antenna damper on theta_b [N m s] (2 zeta wna Ma, the thesis's K2 convention)
ARM_MODE = 12  # 0 = lagrange, 1 = thesis-eq-3.18
WIND_Q = 13  # the wind model's q [N s^2/m^2]: 1/2 rho c_d A (physical), F / V^2 (thesis)
WIND_LEVER = 14  # centre of pressure from the elevation axis [m]
WIND_MODE = 15  # 0 = physical, 1 = thesis-4.13
REFLECTOR_LEVER = 16  # added-load lever arms [m] (profile [disturbance])
FEEDHORN_LEVER = 17
# derived constants (so that a pose needs two square roots and no trigonometry)
L0 = 18  # sqrt(C1^2 + C2^2) [m]
COS_T0 = 19  # cos, sin of atan2(C2, C1)
SIN_T0 = 20
COS_REF = 21  # cos, sin of TH1_REF
SIN_REF = 22
COS_OFF = 23  # cos, sin of EL_OFFSET
SIN_OFF = 24
# the lumped masses' products (plant.body.lumped_terms, as the kernel's columns hold them)
I_SUM = 25  # Ma Ra^2 + Mm L1^2 [kg m^2]
MA_RA = 26  # Ma Ra [kg m]
MM_L1 = 27  # Mm L1 [kg m]
MA_RA2 = 28  # Ma Ra^2 [kg m^2]
GRAV_LEVER = 29  # Mm L1 - Ma Ra [kg m] (eq. 3.18)
CRANK2 = 30  # L1^2 [m^2]
N_PARAMS = 31


def axis_params(profile: Profile, *, moment_arm: str | None = None) -> np.ndarray:
    """The flat float64 parameter array of the scalar functions, from a profile."""
    arm = profile.dynamics.moment_arm if moment_arm is None else moment_arm
    if arm not in MOMENT_ARMS:
        raise ConfigError(f"moment_arm must be one of {', '.join(MOMENT_ARMS)}; got {arm!r}")
    lk = ElevationLinkage(profile)
    ax = AxisParams.from_profile(profile, lk)
    g = lk.geometry
    p = np.zeros(N_PARAMS)
    p[C1], p[C2], p[L1], p[LR] = g.c1, g.c2, g.crank_m, g.actuator_chassis_m
    p[EL_OFFSET] = g.point_angle_rad + g.crank_reflector_angle_rad - math.pi
    p[JEQ], p[BEQ] = ax.mass_kg, ax.damping_n_s_per_m
    p[MA], p[RA], p[MM] = ax.antenna_mass_kg, ax.antenna_radius_m, ax.moving_mass_kg
    p[BA] = ax.feedhorn_damping_n_s_per_m()
    p[ARM_MODE] = float(MOMENT_ARMS.index(arm))
    d = profile.disturbance
    physical = d.wind_model == "physical"
    p[WIND_Q] = half_rho_cd_area(profile) if physical else THESIS_COEFF_N_S2_M2
    p[WIND_LEVER], p[WIND_MODE] = d.wind_lever_m, 0.0 if physical else 1.0
    p[REFLECTOR_LEVER], p[FEEDHORN_LEVER] = d.reflector_load_lever_m, d.feedhorn_load_lever_m
    p[L0] = math.hypot(g.c1, g.c2)
    p[COS_T0], p[SIN_T0] = g.c1 / p[L0], g.c2 / p[L0]
    p[COS_OFF], p[SIN_OFF] = math.cos(p[EL_OFFSET]), math.sin(p[EL_OFFSET])
    ref = float(lm.crank_angle_rad(g, profile.linkage.lumped_mass_stroke_m))
    p[TH1_REF], p[COS_REF], p[SIN_REF] = ref, math.cos(ref), math.sin(ref)
    ra = ax.antenna_radius_m
    lumped = lumped_terms(ax.antenna_mass_kg, ax.moving_mass_kg, ra, ra**2, ax.crank_m)
    for i, name in ((I_SUM, "i_sum_kg_m2"), (MA_RA, "ma_ra_kg_m"), (MM_L1, "mm_l1_kg_m"),
                    (MA_RA2, "ma_ra2"), (GRAV_LEVER, "grav_lever")):  # fmt: skip
        p[i] = lumped[name]
    p[CRANK2] = g.crank_m**2
    return p


# --- the scalar functions (numba): plant.body's primitives on the parameter array ------------
@njit(cache=True, nogil=True)
def pose(x, prm):
    """The pose at stroke ``x`` as the kernel takes it (:func:`vsatctl.plant.body.pose` and
    :func:`~vsatctl.plant.body.pose_arms`): (cos theta1, sin theta1, cos thetaA, sin thetaA,
    sin phi, cos phi, sin theta_b, cos(theta_a + theta_b)), phi = theta1 - thetaA."""
    ct, st, ca, sa = body_pose(
        x, prm[LR], prm[L1], prm[L0], prm[COS_T0], prm[SIN_T0], prm[C1], prm[C2]
    )
    sphi, cphi, stb, cab = pose_arms(ct, st, ca, sa, prm[COS_REF], prm[SIN_REF])
    return ct, st, ca, sa, sphi, cphi, stb, cab


@njit(cache=True, nogil=True)
def crank_terms(x, prm):
    """theta1, thetaA [rad], dtheta1/dx [rad/m], d2theta1/dx2 [rad/m^2] at stroke ``x``."""
    ct, st, ca, sa, sphi, cphi, _, _ = pose(x, prm)
    d1, d2 = crank_rates(sphi, cphi, prm[LR] + x, prm[L1])
    return crank_angle(ct, st), math.atan2(sa, ca), d1, d2


@njit(cache=True, nogil=True)
def _rigid_terms(x, ct, sphi, cphi, stb, cab, prm, load_kg, lever_m):
    """(M [kg], dM/dx [kg/m], gravity [N], arm [rad/m], B [N s/m]) of the moment-arm mode
    from one :func:`pose`, the added load's inertia in M and M' (Lagrange; the printed eq.
    3.18 has none), as the kernel's step evaluates them."""
    if prm[ARM_MODE] == 0.0:
        d1, d2 = crank_rates(sphi, cphi, prm[LR] + x, prm[L1])
        i_sum = prm[I_SUM] + load_inertia(load_kg, lever_m)
        mass, damp, dmass = lagrange_mass_damping(
            d1, d2, prm[JEQ], prm[BEQ], i_sum, prm[MM], prm[BA]
        )
        grav = lagrange_gravity(stb, ct, prm[L1] * sphi, prm[MA_RA], prm[MM_L1])
        return mass, dmass, grav, d1, damp
    mass, damp = nonlinear_mass_damping(cab, prm[CRANK2], prm[JEQ], prm[BEQ], prm[MA_RA2],
                                        prm[BA])  # fmt: skip
    grav = linkage_gravity(stb, cab, prm[GRAV_LEVER], prm[L1])
    return mass, 0.0, grav, 1.0 / (prm[L1] * cab), damp


@njit(cache=True, nogil=True)
def _applied_forces(ct, st, ca, sa, sphi, grav, prm, gravity_on, load_kg, lever_m, wind_m_s):
    """Gravity ``grav`` (when ``gravity_on``) + an added load + the wind on the actuator [N]
    (plant.body.linkage_force on the kernel's pose geometry: in either moment-arm mode the
    load and the physical wind reach the actuator through dtheta1/dx)."""
    cel = load_cos_elevation(ct, st, prm[COS_OFF], prm[SIN_OFF])
    den = prm[L1] * sphi
    share = wind_share(prm[WIND_MODE], prm[WIND_LEVER], cel, den, wind_cosine(ct, st, ca, sa))
    return linkage_force(
        2 if gravity_on else 0, False, 0.0, load_kg, lever_m,
        wind_pressure(prm[WIND_Q], wind_m_s), 0.0, 0.0, 0.0, grav, cel, den, share,
    )  # fmt: skip


@njit(cache=True, nogil=True)
def lagrange_terms(x, prm):
    """(M [kg], dM/dx [kg/m], gravity force [N], arm dtheta1/dx [rad/m], B [N s/m]) at ``x``.

    Gravity is the generalized force of the lumped masses (positive = extending); the arm
    turns a torque about the elevation axis into a force on the actuator (the thesis's
    1/(L1 cos(theta_a + theta_b)) in its mode).
    """
    ct, _, _, _, sphi, cphi, stb, cab = pose(x, prm)
    return _rigid_terms(x, ct, sphi, cphi, stb, cab, prm, 0.0, 0.0)


@njit(cache=True, nogil=True)
def axis_terms(x, prm, gravity_on, load_kg, load_lever_m, wind_m_s):
    """Everything the body advance needs at stroke ``x``, from one pose solution:
    (M [kg], dM/dx [kg/m], external force [N], B [N s/m]); the external force is gravity
    (when ``gravity_on``) + the added load (its inertia in M, M') + the wind, positive =
    extending: the kernel's step at a stroke with the load and the wind acting."""
    ct, st, ca, sa, sphi, cphi, stb, cab = pose(x, prm)
    mass, dmass, grav, _, damp = _rigid_terms(x, ct, sphi, cphi, stb, cab, prm, load_kg,
                                              load_lever_m)  # fmt: skip
    force = _applied_forces(ct, st, ca, sa, sphi, grav, prm, gravity_on, load_kg,
                            load_lever_m, wind_m_s)  # fmt: skip
    return mass, dmass, force, damp


@njit(cache=True, nogil=True)
def acceleration(x, v, applied_n, prm, gravity_on, load_kg, load_lever_m, wind_m_s):
    """x'' = (F + Q - B x' - 1/2 M' x'^2) / M without friction (the drive ``applied_n``)."""
    mass, dmass, force, damp = axis_terms(x, prm, gravity_on, load_kg, load_lever_m, wind_m_s)
    return (applied_n + force - damp * v - 0.5 * dmass * v * v) / mass


@njit(cache=True, nogil=True)
def _terms_array(xs, prm, out):
    for i in range(xs.size):
        m, dm, q, arm, b = lagrange_terms(xs[i], prm)
        th1, tha, d1, d2 = crank_terms(xs[i], prm)
        out[i, 0], out[i, 1], out[i, 2], out[i, 3], out[i, 4] = m, dm, q, arm, b
        out[i, 5], out[i, 6], out[i, 7], out[i, 8] = th1, tha, d1, d2


@njit(cache=True, nogil=True)
def _forces_array(xs, prm, load_kg, lever_m, wind_m_s, out):
    for i in range(xs.size):
        ct, st, ca, sa, sphi, _, _, _ = pose(xs[i], prm)
        out[i] = _applied_forces(ct, st, ca, sa, sphi, 0.0, prm, False, load_kg, lever_m,
                                 wind_m_s)  # fmt: skip


def _out(x):
    return float(x) if np.ndim(x) == 0 else x


def _scalar_in(name, value, lo, hi, unit):
    if not (is_number(value) and lo <= value <= hi):
        raise ConfigError(f"{name} must be a number within {lo:g}..{hi:g} {unit}, got {value!r}")


class NonlinearDynamics:
    """The elevation axis's rigid-body dynamics for one profile, vectorised over strokes.

    Strokes must lie in the mechanical range (never the lock); scalars in give floats out.

    >>> dyn = NonlinearDynamics()
    >>> round(dyn.gravity_force_n(dyn.linkage.stroke_m(118.0)))
    695
    """

    def __init__(self, profile: Profile | None = None, *, moment_arm: str | None = None):
        self.profile = profile if profile is not None else load_profile()
        self.linkage = ElevationLinkage(self.profile)
        self.params = axis_params(self.profile, moment_arm=moment_arm)
        self.moment_arm = MOMENT_ARMS[int(self.params[ARM_MODE])]

    @classmethod
    def from_profile(cls, profile: Profile, **kw) -> NonlinearDynamics:
        return cls(profile, **kw)

    def __repr__(self) -> str:
        return f"<NonlinearDynamics {self.profile.name} moment_arm={self.moment_arm}>"

    def _strokes(self, stroke_m) -> tuple[np.ndarray, tuple]:
        s = self.linkage.check_stroke(stroke_m, limits="mechanical")
        return np.ascontiguousarray(np.atleast_1d(s), dtype=float).ravel(), np.shape(s)

    def _terms(self, stroke_m, col):
        xs, shape = self._strokes(stroke_m)
        out = np.empty((xs.size, 9))
        _terms_array(xs, self.params, out)
        return _out(out[:, col].reshape(shape))

    # --- the terms of M(x) x'' + 1/2 M'(x) x'^2 = Q ---------------------------------------
    def effective_mass_kg(self, stroke_m):
        """M(x) [kg]: Jeq plus the lumped masses reflected through the linkage."""
        return self._terms(stroke_m, 0)

    def mass_derivative_kg_per_m(self, stroke_m):
        """M'(x) [kg/m]; the velocity-squared force is -1/2 M'(x) x'^2."""
        return self._terms(stroke_m, 1)

    def gravity_force_n(self, stroke_m):
        """Gravity of the lumped masses on the actuator [N], positive = extending."""
        return self._terms(stroke_m, 2)

    def arm_rad_per_m(self, stroke_m):
        """The moment arm of the mode, torque [N m] x arm = force on the actuator [N]."""
        return self._terms(stroke_m, 3)

    def damping_n_s_per_m(self, stroke_m):
        """B(x) = Beq + Ba theta1'^2 [N s/m]."""
        return self._terms(stroke_m, 4)

    def crank_rate_per_stroke_rad_per_m(self, stroke_m):
        """dtheta1/dx = 1/(L1 sin(theta1 - thetaA)) [rad/m] (the kinematics, either mode)."""
        return self._terms(stroke_m, 7)

    def crank_curvature_rad_per_m2(self, stroke_m):
        """d2theta1/dx2 [rad/m^2]."""
        return self._terms(stroke_m, 8)

    def load_force_n(self, stroke_m, load_kg: float, at: str = "reflector"):
        """Generalized force of an added load [N] (positive = extending)."""
        lever = self._lever(at)
        _scalar_in("load_kg", load_kg, 0.0, 200.0, "kg")
        xs, shape = self._strokes(stroke_m)
        out = np.empty(xs.size)
        _forces_array(xs, self.params, float(load_kg), lever, 0.0, out)
        return _out(out.reshape(shape))

    def wind_force_n(self, stroke_m, wind_m_s: float):
        """Generalized force of the wind on the actuator [N] (positive = extending)."""
        _scalar_in("wind_m_s", wind_m_s, -60.0, 60.0, "m/s")
        xs, shape = self._strokes(stroke_m)
        out = np.empty(xs.size)
        _forces_array(xs, self.params, 0.0, 0.0, float(wind_m_s), out)
        return _out(out.reshape(shape))

    def _lever(self, at: str) -> float:
        if at not in ("reflector", "feedhorn"):
            raise ConfigError(f"load_at must be reflector or feedhorn, got {at!r}")
        return float(self.params[REFLECTOR_LEVER if at == "reflector" else FEEDHORN_LEVER])

    def acceleration_m_s2(self, stroke_m, velocity_m_s, drive_n=0.0, *, gravity=True):
        """x'' without friction under a drive force (vectorised over stroke and velocity)."""
        xs, shape = self._strokes(stroke_m)
        v = np.broadcast_to(require_finite("velocity_m_s", velocity_m_s), shape).ravel()
        f = np.broadcast_to(require_finite("drive_n", drive_n), shape).ravel()
        a = np.array(
            [
                acceleration(xs[i], v[i], f[i], self.params, gravity, 0.0, 0.0, 0.0)
                for i in range(xs.size)
            ]
        )
        return _out(a.reshape(shape))

    # --- small-signal model ------------------------------------------------------------------
    def linearize(self, stroke_m: float | None = None, *, h_m: float = 1e-6):
        """(K1 [kg], K2 [N s/m], K3 [N/m]) of K1 x'' + K2 x' + K3 (x - x0) = F about a rest
        point ``stroke_m`` (default x_m0); K3 = -dQ_g/dx by a central difference."""
        x0 = self.profile.linkage.lumped_mass_stroke_m if stroke_m is None else float(stroke_m)
        k1, _, _, _, k2 = lagrange_terms(
            float(self.linkage.check_stroke(x0, limits="mechanical")), self.params
        )
        qp = lagrange_terms(x0 + h_m, self.params)[2]
        qm = lagrange_terms(x0 - h_m, self.params)[2]
        return float(k1), float(k2), float(-(qp - qm) / (2.0 * h_m))

    def thesis_singular_stroke_m(self) -> float | None:
        """Stroke in the mechanical range where the thesis's arm cos(theta_a + theta_b)
        vanishes (SF1200: 0.19925 m, 8032.7 BITS, 136.93 deg), or None."""
        from scipy.optimize import brentq

        lo, hi = self.linkage.mechanical_stroke_range_m
        xs = np.linspace(lo, hi, 2001)

        def den(x):  # cos(theta_a + theta_b) of the pose (plant.body.pose_arms)
            return pose(float(x), self.params)[7]

        d = np.array([den(x) for x in xs])
        idx = np.flatnonzero(np.sign(d[:-1]) != np.sign(d[1:]))
        if idx.size == 0:
            return None
        i = int(idx[0])
        return float(brentq(den, xs[i], xs[i + 1], xtol=1e-14))


__all__ = [
    "MOMENT_ARMS",
    "N_PARAMS",
    "NonlinearDynamics",
    "acceleration",
    "axis_params",
    "axis_terms",
    "crank_terms",
    "lagrange_terms",
    "pose",
]
