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

The scalar functions take the flat float64 parameter array of :func:`axis_params` (layout in
the index constants below) and are numba-compiled, for the simulator's kernel;
:class:`NonlinearDynamics` wraps them with unit-named, vectorised, range-checked methods.
"""

from __future__ import annotations

import math

import numpy as np

from .. import linkage_math as lm
from .._jit import njit
from ..errors import ConfigError, is_number, require_finite
from ..kinematics import ElevationLinkage
from ..profile import Profile, load_profile
from .body import crank_angle, load_cos_elevation, pose_arms
from .body import pose as body_pose
from .params import G_M_S2, AxisParams
from .wind import (
    THESIS_COEFF_N_S2_M2,
    half_rho_cd_area,
    wind_thesis_force_scalar,
    wind_torque_scalar,
)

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
GRAV = 12  # g [m/s^2]
ARM_MODE = 13  # 0 = lagrange, 1 = thesis-eq-3.18
WIND_Q = 14  # 1/2 rho c_d A [N s^2/m^2]
WIND_LEVER = 15  # centre of pressure from the elevation axis [m]
WIND_MODE = 16  # 0 = physical, 1 = thesis-4.13
WIND_THESIS = 17  # the thesis's F / V^2 [N s^2/m^2]
REFLECTOR_LEVER = 18  # added-load lever arms [m] (profile [disturbance])
FEEDHORN_LEVER = 19
# derived constants (so that a pose needs two square roots and no trigonometry)
L0 = 20  # sqrt(C1^2 + C2^2) [m]
COS_T0 = 21  # cos, sin of atan2(C2, C1)
SIN_T0 = 22
COS_REF = 23  # cos, sin of TH1_REF
SIN_REF = 24
COS_OFF = 25  # cos, sin of EL_OFFSET
SIN_OFF = 26
N_PARAMS = 27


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
    p[GRAV] = G_M_S2
    p[ARM_MODE] = float(MOMENT_ARMS.index(arm))
    d = profile.disturbance
    p[WIND_Q], p[WIND_LEVER] = half_rho_cd_area(profile), d.wind_lever_m
    p[WIND_MODE] = 0.0 if d.wind_model == "physical" else 1.0
    p[WIND_THESIS] = THESIS_COEFF_N_S2_M2
    p[REFLECTOR_LEVER], p[FEEDHORN_LEVER] = d.reflector_load_lever_m, d.feedhorn_load_lever_m
    p[L0] = math.hypot(g.c1, g.c2)
    p[COS_T0], p[SIN_T0] = g.c1 / p[L0], g.c2 / p[L0]
    p[COS_OFF], p[SIN_OFF] = math.cos(p[EL_OFFSET]), math.sin(p[EL_OFFSET])
    ref = float(lm.crank_angle_rad(g, profile.linkage.lumped_mass_stroke_m))
    p[TH1_REF], p[COS_REF], p[SIN_REF] = ref, math.cos(ref), math.sin(ref)
    return p


# --- scalar primitives (numba) ---------------------------------------------------------------
@njit(cache=True, nogil=True)
def pose(x, prm):
    """The pose at stroke ``x`` without trigonometry: (cos theta1, sin theta1, cos thetaA,
    sin thetaA, dtheta1/dx [rad/m], d2theta1/dx2 [rad/m^2]): :func:`vsatctl.plant.body.pose`,
    the simulator's pose, and the derivatives of theta1 from it."""
    l1, s = prm[L1], prm[LR] + x
    ct, st, ca, sa = body_pose(x, prm[LR], l1, prm[L0], prm[COS_T0], prm[SIN_T0], prm[C1], prm[C2])
    sphi, cphi, _, _ = pose_arms(ct, st, ca, sa, 1.0, 0.0)  # sin phi > 0 up to the lock
    d1 = 1.0 / (l1 * sphi)
    da = -cphi / (s * sphi)  # dthetaA/dx
    d2 = -l1 * cphi * (d1 - da) * d1 * d1
    return ct, st, ca, sa, d1, d2


@njit(cache=True, nogil=True)
def crank_terms(x, prm):
    """theta1, thetaA [rad], dtheta1/dx [rad/m], d2theta1/dx2 [rad/m^2] at stroke ``x``."""
    ct, st, ca, sa, d1, d2 = pose(x, prm)
    return crank_angle(ct, st), math.atan2(sa, ca), d1, d2


@njit(cache=True, nogil=True)
def pose_terms(ct, st, ca, sa, d1, d2, prm):
    """The terms of the moment-arm mode from one :func:`pose`:
    (M [kg], dM/dx [kg/m], gravity [N], arm [rad/m], darm/dx [rad/m^2], B [N s/m])."""
    ma, ra, mm, l1, g = prm[MA], prm[RA], prm[MM], prm[L1], prm[GRAV]
    stb = st * prm[COS_REF] - ct * prm[SIN_REF]  # sin(theta_b)
    if prm[ARM_MODE] == 0.0:
        i_sum = ma * ra * ra + mm * l1 * l1
        mass = prm[JEQ] + i_sum * d1 * d1 - mm
        dmass = 2.0 * i_sum * d1 * d2
        grav = g * (ma * ra * stb + mm * l1 * ct) * d1
        damp = prm[BEQ] + prm[BA] * d1 * d1
        return mass, dmass, grav, d1, d2, damp
    ctb = ct * prm[COS_REF] + st * prm[SIN_REF]
    den = ca * ctb - sa * stb  # cos(theta_a + theta_b): thesis eq. 3.18, as printed
    mass = prm[JEQ] + ma * ra * ra / (l1 * l1 * den)
    grav = -(mm * l1 - ma * ra) * g * stb / (l1 * den)
    damp = prm[BEQ] + prm[BA] / (l1 * l1 * den)
    return mass, 0.0, grav, 1.0 / (l1 * den), 0.0, damp


@njit(cache=True, nogil=True)
def cos_elevation(ct, st, prm):
    """cos(elevation) = cos(theta1 + EL_OFFSET) from cos/sin theta1."""
    return load_cos_elevation(ct, st, prm[COS_OFF], prm[SIN_OFF])


@njit(cache=True, nogil=True)
def arm_terms(x, prm):
    """(cos elevation, sin(theta1 + thetaA), arm [rad/m], darm/dx [rad/m^2]) at ``x``; the
    arm is that of the moment-arm mode (its derivative 0 for the thesis's form)."""
    ct, st, ca, sa, d1, d2 = pose(x, prm)
    _, _, _, arm, darm, _ = pose_terms(ct, st, ca, sa, d1, d2, prm)
    return cos_elevation(ct, st, prm), st * ca + ct * sa, arm, darm


@njit(cache=True, nogil=True)
def lagrange_terms(x, prm):
    """(M [kg], dM/dx [kg/m], gravity force [N], arm dtheta1/dx [rad/m], B [N s/m]) at ``x``.

    Gravity is the generalized force of the lumped masses (positive = extending); the arm
    turns a torque about the elevation axis into a force on the actuator.
    """
    ct, st, ca, sa, d1, d2 = pose(x, prm)
    mass, dmass, grav, arm, _, damp = pose_terms(ct, st, ca, sa, d1, d2, prm)
    return mass, dmass, grav, arm, damp


@njit(cache=True, nogil=True)
def load_terms(cos_el, arm, darm, load_kg, lever_m, prm):
    """(mass [kg], dmass/dx [kg/m], force [N]) of an added point load ``load_kg`` at
    ``lever_m`` behind the reflector along the boresight (profile [disturbance] levers;
    negative = in front, e.g. on the feedhorn): height -lever sin(elevation), so its
    generalized force is m g lever cos(elevation) arm, and its inertia m lever^2 arm^2."""
    i_load = load_kg * lever_m * lever_m
    return (
        i_load * arm * arm,
        2.0 * i_load * arm * darm,
        load_kg * prm[GRAV] * lever_m * cos_el * arm,
    )


@njit(cache=True, nogil=True)
def wind_force(cos_el, sin_th1_tha, arm, wind_m_s, prm):
    """Generalized force of the wind on the actuator [N] (plant/wind.py)."""
    if wind_m_s == 0.0:
        return 0.0
    if prm[WIND_MODE] == 0.0:
        return wind_torque_scalar(cos_el, wind_m_s, prm[WIND_Q], prm[WIND_LEVER]) * arm
    return wind_thesis_force_scalar(sin_th1_tha, wind_m_s, prm[WIND_THESIS])


@njit(cache=True, nogil=True)
def axis_terms(x, prm, gravity_on, load_kg, load_lever_m, wind_m_s):
    """Everything the body advance needs at stroke ``x``, from one pose solution:
    (M [kg], dM/dx [kg/m], external force [N], B [N s/m]); the external force is gravity
    (when ``gravity_on``) + the added load + the wind, positive = extending."""
    ct, st, ca, sa, d1, d2 = pose(x, prm)
    mass, dmass, grav, arm, darm, damp = pose_terms(ct, st, ca, sa, d1, d2, prm)
    force = grav if gravity_on else 0.0
    if load_kg != 0.0 or wind_m_s != 0.0:
        cel = cos_elevation(ct, st, prm)
        if load_kg != 0.0:
            m_l, dm_l, f_l = load_terms(cel, arm, darm, load_kg, load_lever_m, prm)
            mass += m_l
            dmass += dm_l
            force += f_l
        force += wind_force(cel, st * ca + ct * sa, arm, wind_m_s, prm)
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
        cel, s_tt, arm, darm = arm_terms(xs[i], prm)
        out[i, 0] = load_terms(cel, arm, darm, load_kg, lever_m, prm)[2]
        out[i, 1] = wind_force(cel, s_tt, arm, wind_m_s, prm)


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

    def potential_energy_j(self, stroke_m):
        """U(x) [J] of the lumped masses from their positions by the forward kinematics
        (heights above the elevation axis): Ma at Ra on the crank body, vertical at x_m0;
        Mm at the actuator-crank joint (LR + x) e^(j thetaA)."""
        xs, shape = self._strokes(stroke_m)
        p, g = self.params, self.linkage.geometry
        th1 = lm.crank_angle_rad(g, xs)
        tha = lm.coupler_angle_rad(g, th1)
        ang_a = th1 + 0.5 * np.pi - p[TH1_REF]
        y_a = g.c2 + p[RA] * np.sin(ang_a)
        y_m = (g.actuator_chassis_m + xs) * np.sin(tha)
        u = p[GRAV] * (p[MA] * (y_a - g.c2) + p[MM] * (y_m - g.c2))
        return _out(u.reshape(shape))

    def load_force_n(self, stroke_m, load_kg: float, at: str = "reflector"):
        """Generalized force of an added load [N] (positive = extending)."""
        lever = self._lever(at)
        _scalar_in("load_kg", load_kg, 0.0, 200.0, "kg")
        xs, shape = self._strokes(stroke_m)
        out = np.empty((xs.size, 2))
        _forces_array(xs, self.params, float(load_kg), lever, 0.0, out)
        return _out(out[:, 0].reshape(shape))

    def wind_force_n(self, stroke_m, wind_m_s: float):
        """Generalized force of the wind on the actuator [N] (positive = extending)."""
        _scalar_in("wind_m_s", wind_m_s, -60.0, 60.0, "m/s")
        xs, shape = self._strokes(stroke_m)
        out = np.empty((xs.size, 2))
        _forces_array(xs, self.params, 0.0, 0.0, float(wind_m_s), out)
        return _out(out[:, 1].reshape(shape))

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

        def den(x):
            th1, tha, _, _ = crank_terms(float(x), self.params)
            return math.cos(tha + th1 - self.params[TH1_REF])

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
    "arm_terms",
    "axis_params",
    "axis_terms",
    "cos_elevation",
    "crank_terms",
    "lagrange_terms",
    "load_terms",
    "pose",
    "pose_terms",
    "wind_force",
]
