"""The plant's scalar blocks of the closed-loop step, compiled once (numba) and used by every
simulator path (the batch kernel, :class:`~vsatctl.sim.run.engine.ClosedLoop`, the daemon).

* :func:`advance_body` - the actuator body M v' + B v = F with stiction, integrated exactly;
* :func:`pose` - cos/sin of the crank angle theta1 and the coupler angle thetaA at a stroke (the
  linkage, no trigonometry), :func:`pose_arms` the angle differences the forces take,
  :func:`crank_angle` theta1 itself;
* :func:`crank_rates`, :func:`lagrange_mass_damping`, :func:`load_inertia`,
  :func:`lagrange_gravity`, :func:`load_force`, :func:`wind_pressure` - the Lagrange plant
  (derived in plant/lagrange.py, which evaluates these same functions): dtheta1/dx and
  d2theta1/dx2, M(x), B(x), M'(x) with an added load's inertia, gravity as -dU/dx, every
  force through dtheta1/dx (the default);
* :func:`nonlinear_mass_damping`, :func:`linkage_gravity` - the thesis's eq. 3.18 as printed
  (``moment_arm = "thesis-eq-3.18"``, singular near 137 deg);
* :func:`linkage_force` - gravity, added load and wind resolved on the actuator (from the
  geometry of :func:`load_cos_elevation` and :func:`wind_share`);
* :func:`deadzone_band` - the jack's friction band from the dead zone measured at a position,
  :func:`lock_band` - the self-locking screw jack's stiction band under a frozen load;
* :func:`feedhorn_substep` - one plant step of the flexible feedhorn;
* :func:`oscillator_transition` - its exact transition matrix (computed once per run).

These are the only copy of the model's terms: the design-time module (plant/lagrange.py,
plant/friction.py), the kernel (sim/kernel.py) and the column packer (sim/columns.py) call
them; the derivation's proofs (energy, -dU/dx, linearisation) are tests.

Forces are frozen over a step; the body's motion is the exponential solution, including the
instant a moving actuator stops.  Every function takes and returns plain floats.
"""

from __future__ import annotations

import math

from .._jit import njit

G_M_S2 = 9.81

#: gravity modes (HardwareEffects.gravity) as the kernel's integer codes
GRAVITY_CODES = {"off": 0, "constant": 1, "linkage": 2}


@njit(inline="always")  # inlined into the plant-step loops (its 1/rate hoisted)
def advance_body(x, v, mass, damping, force, dt, bu, bd, cu, visc, cd, sticky, decay_dt):
    """Advance position ``x`` [m] and velocity ``v`` [m/s] over ``dt`` with frozen ``force``.

    ``force`` is every force on the body except damping and friction.  Friction: a stopped
    body stays stopped while ``bd <= force <= bu`` (breakaway down/up [N]) if ``sticky``; a
    moving one feels the kinetic friction ``cu`` (moving up) or ``cd`` (down) [N] and the
    viscous term ``visc`` [N s/m], and stops exactly when its velocity reaches zero.
    ``decay_dt`` = exp(-(damping + visc) / mass * dt), the same for every step of a period.
    """
    b = damping + visc
    rate = b / mass
    if v != 0.0:  # the common step: moving, and still moving the same way at its end
        c = cu if v > 0.0 else cd
        sgn = 1.0 if v > 0.0 else -1.0
        v_inf = (force - sgn * c) / b
        v_end = v_inf + (v - v_inf) * decay_dt
        if v_end * sgn >= 0.0 or not sticky:
            return x + (v_inf * dt + (v - v_inf) * (1.0 - decay_dt) / rate), v_end
    t_left = dt
    for _ in range(4):  # at most: move, stop, break away the other way, move
        if v == 0.0:
            if sticky and bd <= force <= bu:
                return x, 0.0
            if force == 0.0:
                return x, 0.0
            sgn = 1.0 if force > 0.0 else -1.0
            if (force - sgn * (cu if sgn > 0 else cd)) * sgn <= 0.0:
                return x, 0.0  # drive does not exceed kinetic friction: stays put
        else:
            sgn = 1.0 if v > 0.0 else -1.0
        f_net = force - sgn * (cu if sgn > 0 else cd)
        v_inf = f_net / b
        decay = decay_dt if t_left == dt else math.exp(-rate * t_left)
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


@njit
def end_stops(x, v, x_lo, x_hi):
    """The mechanical end stops: the body stops at either end of its stroke."""
    if x < x_lo:
        return x_lo, max(v, 0.0)
    if x > x_hi:
        return x_hi, min(v, 0.0)
    return x, v


@njit
def pose(x, chassis, crank, l0, cos_t0, sin_t0, c1, c2):
    """The pose at stroke ``x`` [m] without trigonometry: (cos theta1, sin theta1, cos thetaA,
    sin thetaA).

    SPEC 3: theta1 = theta0 + acos(u), theta0 = atan2(C2, C1), u = (L0^2 + L1^2 - (LR + x)^2)
    / (2 L1 L0) (the law of cosines in the triangle elevation axis - crank joint - actuator
    pivot, L0 = |(C1, C2)|); so cos/sin theta1 follow from u and sqrt(1 - u^2) by the angle sum,
    and thetaA from the actuator vector (C1 - L1 cos theta1, C2 - L1 sin theta1), whose length
    is LR + x.  ``chassis`` LR, ``crank`` L1, ``l0`` L0, ``cos_t0``/``sin_t0`` = C1/L0, C2/L0.
    One square root and three divisions (the angle form takes an acos, an atan2 and a sincos).
    """
    s = chassis + x
    u = (l0 * l0 + crank * crank - s * s) / (2.0 * crank * l0)
    u = max(-1.0, min(1.0, u))
    sb = math.sqrt(1.0 - u * u)
    ct = cos_t0 * u - sin_t0 * sb
    st = sin_t0 * u + cos_t0 * sb
    return ct, st, (c1 - crank * ct) / s, (c2 - crank * st) / s


@njit
def crank_angle(ct, st):
    """theta1 [rad] in [0, 2 pi) from its cosine and sine (the crank reaches 182 deg at the
    mechanical top of SF1200's travel, past atan2's branch cut)."""
    th1 = math.atan2(st, ct)
    return th1 + 2.0 * math.pi if th1 < 0.0 else th1


@njit
def nonlinear_mass_damping(c_ab, crank2, jeq, beq, ma_ra2, ba_rest):
    """Effective mass and damping of eq. 3.18 on the actuator, given cos(thetaA + thetaB)."""
    den = crank2 * c_ab
    return jeq + ma_ra2 / den, beq + ba_rest / den


@njit
def crank_rates(sphi, cphi, s, crank):
    """dtheta1/dx [rad/m] and d2theta1/dx2 [rad/m^2] from the pose (``sphi``, ``cphi``: sin and
    cos of phi = theta1 - thetaA; ``s`` = LR + x, ``crank`` L1), by differentiating the vector
    loop: theta1' = 1/(L1 sin phi) (the virtual-work arm every torque about the elevation axis
    reaches the actuator through), thetaA' = -cos phi/((LR + x) sin phi),
    theta1'' = -L1 cos phi (theta1' - thetaA') theta1'^2."""
    d1 = 1.0 / (crank * sphi)
    da = -cphi / (s * sphi)
    return d1, -crank * cphi * (d1 - da) * d1 * d1


@njit
def load_inertia(load_kg, lever_m):
    """Moment of inertia [kg m^2] of an added point load at ``lever_m`` from the elevation
    axis: it swings with the lumped masses, so it joins their Ma Ra^2 + Mm L1^2."""
    return load_kg * lever_m * lever_m


@njit
def lagrange_mass_damping(d1, d2, jeq, beq, i_sum, mm, ba_rest):
    """Mass M(x), damping B(x) and dM/dx of the Lagrange plant (plant/lagrange.py) from
    :func:`crank_rates` (``d1`` = theta1', ``d2`` = theta1''): with ``i_sum`` = Ma Ra^2 +
    Mm L1^2 (+ :func:`load_inertia`), M = Jeq + i_sum theta1'^2 - Mm,
    M' = 2 i_sum theta1' theta1'', B = Beq + Ba theta1'^2."""
    return jeq + i_sum * d1 * d1 - mm, beq + ba_rest * d1 * d1, 2.0 * i_sum * d1 * d2


@njit
def lagrange_gravity(sin_b, cos1, arm, ma_ra, mm_l1):
    """Gravity of the lumped masses on the actuator by virtual work [N]: -dU/dx with
    U = g (Ma Ra cos theta_b - Mm L1 sin theta1), i.e.
    g (Ma Ra sin theta_b + Mm L1 cos theta1) / (L1 sin(theta1 - thetaA)), from the pose's
    terms: ``sin_b`` = sin(theta1 - crank_ref), ``cos1`` = cos theta1 (:func:`pose`) and
    ``arm`` = L1 sin(theta1 - thetaA) (each computed once per pose)."""
    return G_M_S2 * (ma_ra * sin_b + mm_l1 * cos1) / arm


def lumped_terms(ma, mm, ra, ra2, crank):
    """The lumped masses' products the terms take, by name (the kernel's columns): Ma Ra^2 +
    Mm L1^2, Ma Ra, Mm L1, Ma Ra^2 and eq. 3.18's Mm L1 - Ma Ra, from Ma, Mm, Ra, ``ra2`` =
    Ra**2 and L1 ``crank`` (floats for one profile, arrays for sampled rows: the same
    operations either way)."""
    return {
        "i_sum_kg_m2": ma * ra2 + mm * crank**2,
        "ma_ra_kg_m": ma * ra,
        "mm_l1_kg_m": mm * crank,
        "ma_ra2": ma * ra2,
        "grav_lever": mm * crank - ma * ra,
    }


@njit
def load_force(load_kg, lever_m, cos_elev, load_den):
    """Generalized force [N] of an added point load ``load_kg`` at ``lever_m`` behind the
    reflector along the boresight (negative: in front, e.g. on the feedhorn): its height is
    -lever sin(elevation), so -dU/dx = m g lever cos(elevation) dtheta1/dx, with ``cos_elev``
    from :func:`load_cos_elevation` and ``load_den`` = L1 sin(theta1 - thetaA)."""
    return load_kg * G_M_S2 * lever_m * cos_elev / load_den


@njit
def wind_pressure(q, speed_m_s):
    """q V|V| [N]: ``q`` = 1/2 rho c_d A (physical) or the thesis's F / V^2 (plant/wind.py),
    times :func:`wind_share` the wind's force on the actuator."""
    return q * speed_m_s * abs(speed_m_s)


@njit
def wind_share(wind_mode, wind_lever, cos_elev, load_den, wind_cos):
    """The factor from q V|V| to the wind's force on the actuator: physical (mode 0) the
    torque's lever times cos(el)|cos(el)| (projected area and normal force) over the arm
    L1 sin(theta1 - thetaA); thesis (mode 1) cos(90 deg - theta1 - thetaA)."""
    if wind_mode == 0:
        return wind_lever * cos_elev * abs(cos_elev) / load_den
    return wind_cos


@njit
def deadzone_band(up_bits, down_bits, force_per_bit, gravity_dz):
    """The jack's friction band (up > 0, down < 0) [N] on the net force (drive + gravity +
    loads) from the dead zone measured at a position: the breakaway drive there (``up_bits`` /
    ``down_bits`` x ``force_per_bit``) plus the gravity there ``gravity_dz``, so that gravity is
    not counted twice (plant/friction.py; elementwise on arrays as plain Python)."""
    return up_bits * force_per_bit + gravity_dz, down_bits * force_per_bit + gravity_dz


@njit
def lock_band(external, bu, bd, cu, cd, holding, self_locking):
    """The stiction band and kinetic friction levels under a frozen ``external`` force (all
    but the drive): a self-locking jack widens its band to include any external force up to
    ``holding`` (it holds it with no drive; moving with it the screw's friction cancels it)."""
    if self_locking and abs(external) <= holding:
        if external > bu:
            bu = external
        if external > cu:
            cu = external
        if external < bd:
            bd = external
        if -external > cd:
            cd = -external
    return bu, bd, cu, cd


@njit
def linkage_gravity(sin_b, c_ab, grav_lever, crank):
    """Gravity of the lumped masses through the linkage (eq. 3.18) on the actuator [N]:
    -(Mm L1 - Ma Ra) g sin(thetaB) / (L1 cos(thetaA + thetaB)), thetaB = theta1 - theta1(x_m0),
    given ``sin_b`` = sin(thetaB) and ``c_ab`` = cos(thetaA + thetaB) (:func:`pose_arms`)."""
    return -grav_lever * G_M_S2 * sin_b / (crank * c_ab)


@njit
def load_cos_elevation(ct, st, cos_off, sin_off):
    """cos(elevation) = cos(theta1 + offset) from cos/sin theta1 (elevation = theta1 + thetaP +
    theta_beta - pi; ``cos_off``/``sin_off`` of that offset): with the arm L1 sin(theta1 -
    thetaA) the lever geometry of an added load."""
    return ct * cos_off - st * sin_off


@njit
def wind_cosine(ct, st, ca, sa):
    """cos(theta') = sin(theta1 + thetaA), theta' = 90 deg - theta1 - thetaA: the thesis's
    share of the wind force on the actuator."""
    return st * ca + ct * sa


@njit
def pose_arms(ct, st, ca, sa, cos_ref, sin_ref):
    """The pose's angle differences by the angle-difference identities: (sin phi, cos phi,
    sin thetaB, cos(thetaA + thetaB)) with phi = theta1 - thetaA (the arm L1 sin phi of
    dtheta1/dx) and thetaB = theta1 - theta1(x_m0) (``cos_ref``/``sin_ref`` of theta1(x_m0))."""
    sphi = st * ca - ct * sa
    cphi = ct * ca + st * sa
    stb = st * cos_ref - ct * sin_ref
    ctb = ct * cos_ref + st * sin_ref
    return sphi, cphi, stb, ca * ctb - sa * stb


@njit
def linkage_force(
    gravity, linearized, x, load_kg, lever_m, wind_n, g_const, k3, xm0, grav_n, cos_elev,
    load_den, share,
):  # fmt: skip
    """Gravity (``gravity`` 0 off, 1 constant ``g_const``, 2 through the linkage: ``grav_n``
    from :func:`linkage_gravity`, or the linearised stiffness -K3 (x - x_m0) if
    ``linearized``), an added load at ``lever_m`` (geometry from :func:`load_cos_elevation`) and
    the wind ``wind_n`` = q V|V| (times :func:`wind_share`) on the actuator [N]."""
    fe = g_const if gravity == 1 else 0.0
    if gravity == 2:
        fe = -k3 * (x - xm0) if linearized else grav_n
    if load_kg:
        fe += load_force(load_kg, lever_m, cos_elev, load_den)
    if wind_n:
        fe += wind_n * share
    return fe


@njit
def wind_speed(t, wind, gust, gust_period):
    """V(t) = wind + gust sin(2 pi t / period) [m/s]."""
    if gust == 0:
        return wind
    return wind + gust * math.sin(2 * math.pi * t / gust_period)


@njit
def feedhorn_substep(
    x, v, q, qd, mass, damping, force, h, bu, bd, cu, visc, cd, sticky, decay_h,
    ka, ba_motion, ba_rest, wn2, phi_m, phi_r,
):  # fmt: skip
    """One plant step of the flexible feedhorn: the body under the applied force plus the
    feedhorn's pull Ka q + Ba q', then q'' + 2 zeta wn q' + wn^2 q = -x'' exactly for the
    step's mean acceleration (``phi_m``/``phi_r``: transitions in motion/at rest)."""
    moving = v != 0.0
    ba = ba_motion if moving else ba_rest
    p = phi_m if moving else phi_r
    coupling = ka * q + ba * qd
    v0 = v
    x, v = advance_body(x, v, mass, damping, force + coupling, h, bu, bd, cu, visc, cd, sticky,
                        decay_h)  # fmt: skip
    accel_b = (v - v0) / h
    q_eq = -accel_b / wn2
    dq = q - q_eq
    q_new = q_eq + p[0] * dq + p[1] * qd
    qd = p[2] * dq + p[3] * qd
    return x, v, q_new, qd


@njit
def spectral_gust(t, amps, omegas, phases, n):
    """The spectral gust [m/s] at ``t``: the sum of ``n`` cosines amp cos(w t + phase)
    (plant/gusts.py, the Kaimal spectrum's representation)."""
    g = 0.0
    for i in range(n):
        g += amps[i] * math.cos(omegas[i] * t + phases[i])
    return g


@njit
def beam_bits(x, q, bits_per_m):
    """Where the beam points, as the reading [BITS] of a rigid dish that points there: the
    stroke ``x`` [m] plus the feedhorn deflection ``q`` [m, stroke coordinate; the antenna
    mass stands at x + q] (0 on a rigid plant).  The beam's elevation is theta1 there, to
    first order theta1(x) + q dtheta1/dx; the **boresight error** is the target's elevation
    minus the beam's (positive: the beam short of the target on the upward side, i.e. below
    it).  The one conversion of the deflection into pointing: the kernel's boresight metrics
    and :meth:`vsatctl.sim.SimResult.boresight_error_deg` both go through it."""
    return (x + q) * bits_per_m


def oscillator_transition(wn: float, zeta: float, dt: float) -> tuple[float, float, float, float]:
    """Exact transition matrix (row-major) of q'' + 2 zeta wn q' + wn^2 q = 0 over ``dt``
    (underdamped)."""
    wd = wn * math.sqrt(1.0 - zeta * zeta)
    e = math.exp(-zeta * wn * dt)
    c, s = math.cos(wd * dt), math.sin(wd * dt)
    k = zeta * wn / wd
    return (e * (c + k * s), e * s / wd, -e * wn * wn * s / wd, e * (c - k * s))


__all__ = [
    "GRAVITY_CODES",
    "advance_body",
    "beam_bits",
    "end_stops",
    "feedhorn_substep",
    "crank_rates",
    "deadzone_band",
    "lagrange_gravity",
    "lagrange_mass_damping",
    "linkage_force",
    "linkage_gravity",
    "load_force",
    "load_inertia",
    "lock_band",
    "load_cos_elevation",
    "lumped_terms",
    "nonlinear_mass_damping",
    "oscillator_transition",
    "crank_angle",
    "pose",
    "pose_arms",
    "wind_cosine",
    "wind_pressure",
    "wind_share",
    "wind_speed",
    "spectral_gust",
]
