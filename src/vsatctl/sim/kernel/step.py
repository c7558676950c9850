"""The closed-loop step of the elevation axis, defined once, compiled with numba.

:func:`step_period` advances one row (one scenario: parameters ``f``, state ``s``, columns
of :mod:`.schema`) by one controller period, calling the scalar blocks in the firmware's
order: read the potentiometer, the trajectory generator, the control law and the notch, the
drive chain (stall stop, integer PWM, saturation, delay, current limit), the forces (drive,
gravity, load, wind, an external force series; the self-locking jack's band under them) and
the plant steps over T (the Lagrange plant's -1/2 M' v^2 at each plant step).  :func:`run_rows`
loops over rows and periods with the state held per row, so a run can be resumed one period
at a time (:class:`~vsatctl.sim.run.engine.ClosedLoop`, the daemon) or run whole (``Simulator.run``,
``simulate_batch``, ``run_montecarlo``).  The step metrics are accumulated on line.

Exact shortcuts (bit-identical results):

* the pose (and the nonlinear mass) is reused while the stroke has not changed; the pose
  itself takes no trigonometry (``plant.body.pose``: cos/sin of theta1 and thetaA from one
  square root, the angle differences by their identities), and the force geometry built on
  it (gravity, the load's cos(elevation) and arm, the wind's share) is computed once per
  pose, where a model uses it;
* the body's decay exp(-(B + viscous)/M h) is reused while its inputs repeat;
* a row that reaches an exact fixed point (every state that decides the future repeats
  bit for bit and no input depends on time any more) repeats its last sample to the end of
  the run without stepping the physics; without series (the Monte-Carlo sweep) the rest of
  the call is folded into the metrics at once (``metrics_kernel.metric_fill``).

One detail keeps the compiled step equal to plain Python on the same IEEE doubles: Python's
``round`` (halves to even, exact beyond 2^63) is ``control.fixedpoint.round_half_even``.  The
functions release the GIL: threads run chunks of rows in parallel.  Inside the loop the arrays
are unmanaged views (:func:`unmanaged`): the blocks take rows without atomic reference counts.
"""

from __future__ import annotations

import math

import numpy as np

from ..._jit import HAVE_NUMBA, njit
from ...control.antiwindup import integrator_update
from ...control.feedforward import DZ_TABLE_N, deadzone_at, feedforward_step, speed_caps
from ...control.filters import biquad_step
from ...control.fixedpoint import fixed_format
from ...control.pid import lead_step, p_step, pi_step, pid_step
from ...control.scurve import STATE_HEAD, governed_speeds, scurve_reset, scurve_step
from ...control.shaper import shaper_step
from ...control.trajectory import trapezoid_step
from ...plant.body import (
    advance_body,
    beam_bits,
    crank_rates,
    end_stops,
    feedhorn_substep,
    lagrange_gravity,
    lagrange_mass_damping,
    linkage_force,
    linkage_gravity,
    load_cos_elevation,
    load_inertia,
    lock_band,
    nonlinear_mass_damping,
    pose,
    pose_arms,
    spectral_gust,
    wind_cosine,
    wind_pressure,
    wind_share,
    wind_speed,
)
from .drive import drive_chain, read_sensor, stall_update
from .fixed_point import at_fixed_point
from .metrics import metric_fill, metric_finish, metric_reset, metric_update
from .schema import N_DYNAMIC, NS, NSIG, SIG, P, S

__all__ = [
    "HAVE_NUMBA",
    "begin_period",
    "drive_chain",
    "end_period",
    "init_rows",
    "metric_finish",
    "metric_reset",
    "metric_update",
    "plant_decay",
    "plant_substeps",
    "read_sensor",
    "reference_reset",
    "run_rows",
    "stall_update",
    "step_external",
    "step_period",
]


# --- unmanaged views ------------------------------------------------------------------------
def unmanaged(a):
    """``a`` itself (plain Python).  Compiled: the same C-contiguous array without a
    reference count, so that passing its rows to the blocks of the step costs no atomic
    reference counting (the caller keeps ``a`` alive)."""
    return a


if HAVE_NUMBA:  # pragma: no branch
    from numba import carray, types
    from numba.extending import intrinsic, overload

    @intrinsic
    def _data_ptr(typingctx, a):
        def codegen(context, builder, signature, args):
            return context.make_array(signature.args[0])(context, builder, args[0]).data

        return types.CPointer(a.dtype)(a), codegen

    @overload(unmanaged)
    def _unmanaged(a):
        if not (isinstance(a, types.Array) and a.layout == "C"):
            return None

        def impl(a):
            return carray(_data_ptr(a), a.shape)

        return impl


# --- the step (the loop's own blocks: .drive_kernel; its metrics: .metrics_kernel) ----------
@njit(inline="always")
def _pose_cached(f, s, x):
    """The pose at ``x`` (plant.body.pose) and its angle differences (plant.body.pose_arms),
    reused while ``x`` is unchanged; True if computed afresh (the force geometry cached with
    it is then recomputed where it is used)."""
    if s[S.POSE_X] == x:
        return False
    ct, st, ca, sa = pose(
        x, f[P.CHASSIS_M], f[P.CRANK_M], f[P.L0_M], f[P.COS_T0], f[P.SIN_T0], f[P.C1_M],
        f[P.C2_M],
    )  # fmt: skip
    s[S.POSE_X], s[S.POSE_CT], s[S.POSE_ST], s[S.POSE_CA], s[S.POSE_SA] = x, ct, st, ca, sa
    s[S.POSE_SPHI], s[S.POSE_CPHI], s[S.POSE_STB], s[S.POSE_CAB] = pose_arms(
        ct, st, ca, sa, f[P.COS_REF], f[P.SIN_REF]
    )
    s[S.POSE_GRAV_N] = s[S.POSE_LOAD_COS] = s[S.POSE_LOAD_DEN] = s[S.POSE_WIND_COS] = math.nan
    return True


@njit(inline="always")
def _external_force(f, s, x, t):
    """Gravity, load and wind on the actuator at stroke ``x`` and time ``t`` (updates the
    stroke-dependent mass of the nonlinear plant).  ``arm_mode`` 0: every force through the
    virtual-work arm dtheta1/dx (Lagrange); 1: the thesis's eq. 3.18 as printed."""
    plant = f[P.PLANT]
    gravity = f[P.GRAVITY]
    lagrange = f[P.ARM_MODE] == 0
    acting = t >= f[P.ONSET_S]
    load = f[P.LOAD_KG] if acting else 0.0
    have_pose = False
    if plant == 2:
        have_pose = True
        if _pose_cached(f, s, x) or s[S.MASS_LOAD_KG] != load:
            s[S.MASS_LOAD_KG] = load
            if lagrange:  # the added load's inertia m lever^2 swings with Ma Ra^2 + Mm L1^2
                i_sum = f[P.I_SUM_KG_M2] + load_inertia(load, f[P.LEVER_M])
                d1, d2 = crank_rates(
                    s[S.POSE_SPHI], s[S.POSE_CPHI], f[P.CHASSIS_M] + x, f[P.CRANK_M]
                )
                s[S.MASS], s[S.DAMPING], s[S.DMASS] = lagrange_mass_damping(
                    d1, d2, f[P.JEQ_KG], f[P.BEQ_N_S_PER_M], i_sum, f[P.MM_KG], f[P.BA_REST],
                )  # fmt: skip
            else:  # the thesis's eq. 3.18 as printed: no added inertia
                s[S.MASS], s[S.DAMPING] = nonlinear_mass_damping(
                    s[S.POSE_CAB], f[P.CRANK2_M2], f[P.JEQ_KG], f[P.BEQ_N_S_PER_M],
                    f[P.MA_RA2], f[P.BA_REST],
                )  # fmt: skip
    wind_n = 0.0
    if f[P.WIND_ON] != 0 and acting:
        n_g = int(f[P.GUST_N])
        if n_g > 0:  # the Kaimal spectrum's gusts about the mean wind
            spd = f[P.WIND_M_S] + spectral_gust(
                t, f[P.GS_AMP0 : P.GS_AMP0 + n_g], f[P.GS_W0 : P.GS_W0 + n_g],
                f[P.GS_PH0 : P.GS_PH0 + n_g], n_g,
            )  # fmt: skip
        else:
            spd = wind_speed(t, f[P.WIND_M_S], f[P.GUST_M_S], f[P.GUST_PERIOD_S])
        wind_n = wind_pressure(f[P.WIND_Q], spd)
    if gravity != 2 and load == 0.0 and wind_n == 0.0:
        return f[P.G_CONST_N] if gravity == 1 else 0.0
    if not have_pose:
        _pose_cached(f, s, x)
    linearized = plant == 1
    if gravity == 2 and not linearized and s[S.POSE_GRAV_N] != s[S.POSE_GRAV_N]:
        if lagrange:
            s[S.POSE_GRAV_N] = lagrange_gravity(
                s[S.POSE_STB], s[S.POSE_CT], f[P.CRANK_M] * s[S.POSE_SPHI], f[P.MA_RA_KG_M],
                f[P.MM_L1_KG_M],
            )  # fmt: skip
        else:
            s[S.POSE_GRAV_N] = linkage_gravity(
                s[S.POSE_STB], s[S.POSE_CAB], f[P.GRAV_LEVER], f[P.CRANK_M]
            )
    if (load != 0.0 or wind_n != 0.0) and s[S.POSE_LOAD_COS] != s[S.POSE_LOAD_COS]:
        s[S.POSE_LOAD_COS] = load_cos_elevation(
            s[S.POSE_CT], s[S.POSE_ST], f[P.COS_OFF], f[P.SIN_OFF]
        )
        s[S.POSE_LOAD_DEN] = f[P.CRANK_M] * s[S.POSE_SPHI]
    if wind_n != 0.0 and s[S.POSE_WIND_COS] != s[S.POSE_WIND_COS]:
        mode = f[P.WIND_MODE]  # the thesis's (1) is the only one that uses wind_cosine
        thesis_cos = (
            wind_cosine(s[S.POSE_CT], s[S.POSE_ST], s[S.POSE_CA], s[S.POSE_SA])
            if mode != 0 else 0.0
        )  # fmt: skip
        s[S.POSE_WIND_COS] = wind_share(
            mode, f[P.WIND_LEVER_M], s[S.POSE_LOAD_COS], s[S.POSE_LOAD_DEN], thesis_cos
        )
    return linkage_force(
        gravity, linearized, x, load, f[P.LEVER_M], wind_n, f[P.G_CONST_N], f[P.K3_N_PER_M],
        f[P.XM0_M], s[S.POSE_GRAV_N], s[S.POSE_LOAD_COS], s[S.POSE_LOAD_DEN],
        s[S.POSE_WIND_COS],
    )  # fmt: skip


@njit(inline="always")
def _lock(f, s, external):
    """This period's stiction band under the frozen ``external`` force (the jack's lock)."""
    s[S.BAND_UP_N], s[S.BAND_DOWN_N], s[S.KIN_UP_N], s[S.KIN_DOWN_N] = lock_band(
        external, f[P.ST_UP_N], f[P.ST_DOWN_N], f[P.ST_CUP_N], f[P.ST_CDOWN_N], f[P.HOLDING_N],
        f[P.SELF_LOCKING] != 0,
    )  # fmt: skip


@njit(inline="always")
def _control(f, s, e, tc):
    """The control law and the notch after it; returns the controller output."""
    law = f[P.LAW]
    fx = fixed_format(f[P.FIXED], tc)  # (scale, rate); scale 0: floating point
    if law == 0:
        u = p_step(f[P.KP], fx, e)
    elif law == 1:
        u, s[S.ACC] = pi_step(f[P.KP], f[P.KIT], f[P.ACC_LIMIT], fx, e, s[S.ACC])
    elif law == 2:
        lpf = (f[P.LPF_B0], f[P.LPF_B1], f[P.LPF_B2], f[P.LPF_A1], f[P.LPF_A2])
        (u, s[S.ACC], s[S.XD], s[S.DERIV], s[S.LPF_R1], s[S.LPF_R2], s[S.LPF_Y1],
         s[S.LPF_Y2]) = pid_step(
            f[P.KP], f[P.KIT], f[P.KD], f[P.ACC_LIMIT], fx, tc, e, s[S.ACC], s[S.XD],
            f[P.HAS_LPF] != 0, lpf, s[S.LPF_R1], s[S.LPF_R2], s[S.LPF_Y1], s[S.LPF_Y2],
        )  # fmt: skip
    elif law == 3:
        u, s[S.LEAD_E1], s[S.LEAD_E2], s[S.LEAD_U1], s[S.LEAD_U2] = lead_step(
            f[P.LEAD_B0], f[P.LEAD_B1], f[P.LEAD_B2], f[P.LEAD_A1], f[P.LEAD_A2], fx, e,
            s[S.LEAD_E1], s[S.LEAD_E2], s[S.LEAD_U1], s[S.LEAD_U2],
        )  # fmt: skip
    else:
        u = e
    if f[P.HAS_NOTCH] != 0:
        u, s[S.NOTCH_R1], s[S.NOTCH_R2], s[S.NOTCH_Y1], s[S.NOTCH_Y2] = biquad_step(
            f[P.NOTCH_B0], f[P.NOTCH_B1], f[P.NOTCH_B2], f[P.NOTCH_A1], f[P.NOTCH_A2], fx, u,
            s[S.NOTCH_R1], s[S.NOTCH_R2], s[S.NOTCH_Y1], s[S.NOTCH_Y2],
        )  # fmt: skip
    return u


@njit(inline="always")
def _scurve_state(f, s):
    """The S-curve generator's memory (control.scurve's layout) in the row's state tail."""
    a = NS + int(f[P.SC_OFF])
    return s[a : a + STATE_HEAD + int(f[P.SC_N])]


@njit(inline="always")
def _shaper_state(f, s, i):
    """History ``i`` (0: position, 1: velocity, 2: acceleration) of the input shaper."""
    n = int(f[P.SH_LEN])
    a = NS + int(f[P.SH_OFF]) + i * n
    return s[a : a + n]


@njit
def reference_reset(f, s, start, target):
    """The trajectory's and the shaper's memory at rest at ``start``, heading for ``target``
    (the S-curve's and the shaper's part; the trapezoid's is state columns)."""
    fixed = f[P.FIXED] != 0
    if f[P.TRAJECTORY] == 3:
        sc = _scurve_state(f, s)
        sc[:] = 0.0
        sc[11] = f[P.SC_N]
        scurve_reset(sc, start, target, fixed)
        s[S.REF_PREV] = sc[7]  # the reference sits at the start: no lead yet
        s[S.TRAJ_POS], s[S.TRAJ_VEL], s[S.TRAJ_ACC] = sc[7], 0.0, 0.0
        s[S.TRAJ_DONE] = 1.0 if sc[10] >= sc[11] else 0.0
    if f[P.SH_ON] != 0:
        for i in range(3):
            h = _shaper_state(f, s, i)
            h[:] = start if i == 0 else 0.0
            h[0] = 0.0
        # at rest on its target the shaped reference is constant already (settled)
        s[S.REF_AFTER] = f[P.SH_LEN] + 1.0 if start == target else 0.0


@njit(inline="always")
def _deadzones(f, meas, fx):
    """The feed-forward's dead zone (up, down) [bits] at the reading: the table's, or the
    measured constants."""
    if f[P.FF_DZT_ON] != 0:
        return (deadzone_at(meas, f[P.FF_DZT_UP0 : P.FF_DZT_UP0 + DZ_TABLE_N], fx),
                deadzone_at(meas, f[P.FF_DZT_DN0 : P.FF_DZT_DN0 + DZ_TABLE_N], fx))  # fmt: skip
    return f[P.FF_DZ_UP], f[P.FF_DZ_DOWN]


@njit(inline="always")
def _capped_speeds(f, meas, up, down, tc):
    """The S-curve's speed limits capped at (1 - margin) x the model's top speed at the
    reading (control.feedforward.speed_caps), never below A T."""
    fx = fixed_format(f[P.FIXED], tc)
    dz_up, dz_down = _deadzones(f, meas, fx)
    amax = f[P.ACCEL_BITS_S2]
    low = amax * tc if fx[0] == 0.0 else max(1.0, math.floor(amax * tc * 100.0 + 1e-9)) / 100.0
    cap_up, cap_down = speed_caps(f[P.SC_CAP_K], f[P.U_MAX_BITS], dz_up, dz_down, low, fx)
    return min(up, cap_up), min(down, cap_down)


@njit(inline="always")
def _reference(f, s, target, tc, meas):
    """The trajectory generator and the input shaper: (p, v, a) of the reference (``meas``,
    this period's reading, feeds the S-curve's following-error governor)."""
    traj = f[P.TRAJECTORY]
    fixed = f[P.FIXED] != 0
    if traj == 0:
        desired, vel, acc, done = target, 0.0, 0.0, True
    elif traj == 3:
        sc = _scurve_state(f, s)
        up, down = f[P.VMAX_BITS_S], f[P.SC_VMAX_DOWN]
        if f[P.SC_CAP_K] != 0:  # planned below the actuator's top speed at the reading
            up, down = _capped_speeds(f, meas, up, down, tc)
        up, down = governed_speeds(sc, up, down, f[P.ACCEL_BITS_S2], tc, s[S.REF_PREV] - meas,
                                   f[P.SC_GOV_BITS], f[P.SC_GOV_DECEL], fixed)  # fmt: skip
        desired = scurve_step(sc, up, down, f[P.ACCEL_BITS_S2], tc, fixed)
        vel, acc, done = sc[8], sc[9], sc[10] >= sc[11]
        s[S.TRAJ_POS], s[S.TRAJ_VEL], s[S.TRAJ_ACC] = desired, vel, acc
        s[S.TRAJ_DONE] = 1.0 if done else 0.0
    else:
        desired, vel, acc, done = trapezoid_step(
            s[S.TRAJ_POS], s[S.TRAJ_VEL], s[S.TRAJ_DONE] != 0, target, f[P.VMAX_BITS_S],
            f[P.ACCEL_BITS_S2], f[P.DECEL_BITS_S2], traj == 1, f[P.THESIS_STOP_BITS], tc,
            fixed,
        )  # fmt: skip
        s[S.TRAJ_POS], s[S.TRAJ_VEL], s[S.TRAJ_ACC] = desired, vel, acc
        s[S.TRAJ_DONE] = 1.0 if done else 0.0
    if f[P.SH_ON] != 0:
        if not done:
            s[S.REF_AFTER] = 0.0
        elif s[S.REF_AFTER] < f[P.SH_LEN] + 1.0:
            s[S.REF_AFTER] += 1.0
        n = int(f[P.SH_N_TAPS])
        taps = f[P.SH_TAP0 : P.SH_TAP0 + n]
        amps = f[P.SH_AMP0 : P.SH_AMP0 + n]
        fx = fixed_format(f[P.FIXED], tc)
        desired = shaper_step(_shaper_state(f, s, 0), desired, taps, amps, fx)
        vel = shaper_step(_shaper_state(f, s, 1), vel, taps, amps, fx)
        acc = shaper_step(_shaper_state(f, s, 2), acc, taps, amps, fx)
    s[S.REF_PREV] = desired
    return desired, vel, acc


@njit(inline="always")
def _beyond(f, s, acc0, e, u, vel, acc_d, tc, meas):
    """Feed-forward of the reference's velocity and acceleration added to the controller
    output, then the anti-windup update of the accumulated error (conditional integration
    or back-calculation against the saturation the controller knows)."""
    fx = fixed_format(f[P.FIXED], tc)  # (scale, rate); scale 0: floating point
    if f[P.FF_GAIN] != 0:
        dz_up, dz_down = _deadzones(f, meas, fx)  # along the travel, at the reading
        u += feedforward_step(vel, acc_d, f[P.FF_INV_C], f[P.FF_INV_CA], dz_up, dz_down,
                              f[P.FF_GAIN], fx)  # fmt: skip
    mode = f[P.AW_MODE]
    if mode >= 2:
        u_sat = u
        if f[P.SATURATION] != 0:
            u_max = f[P.U_MAX_BITS]
            u_sat = u_max if u > u_max else (-u_max if u < -u_max else u)
        s[S.ACC] = integrator_update(acc0, e, u, u_sat, int(mode), f[P.AW_LIMIT],
                                     f[P.AW_KT_KI], fx)  # fmt: skip
    return u


@njit(inline="always")
def plant_decay(f, s):
    """exp(-(B + viscous) / M h): the body's decay over one plant step of this period (mass
    and damping are frozen over the period); reused while B, viscous, M and h repeat."""
    mass, damping, visc, h = s[S.MASS], s[S.DAMPING], f[P.ST_VISC_N_S_PER_M], f[P.PLANT_DT_S]
    if (
        mass == s[S.DECAY_MASS] and damping == s[S.DECAY_DAMPING] and visc == s[S.DECAY_VISC]
        and h == s[S.DECAY_H]
    ):  # fmt: skip
        return s[S.DECAY_FACTOR]
    decay = math.exp(-((damping + visc) / mass) * h)
    s[S.DECAY_MASS], s[S.DECAY_DAMPING], s[S.DECAY_VISC], s[S.DECAY_H] = mass, damping, visc, h
    s[S.DECAY_FACTOR] = decay
    return decay


@njit(inline="always")
def plant_substeps(f, s, force, decay_h, n):
    """``n`` plant steps of h under the frozen ``force``, each followed by the end stops."""
    x, v, q, qd = s[S.X], s[S.V], s[S.Q], s[S.QD]
    mass, damping = s[S.MASS], s[S.DAMPING]
    h = f[P.PLANT_DT_S]
    bu, bd, cu, visc, cd = (
        s[S.BAND_UP_N], s[S.BAND_DOWN_N], s[S.KIN_UP_N], f[P.ST_VISC_N_S_PER_M], s[S.KIN_DOWN_N]
    )  # fmt: skip
    half_dm = 0.5 * s[S.DMASS]  # Lagrange: the force -1/2 M'(x) v^2 at each plant step
    sticky = f[P.STICKY] != 0
    x_lo, x_hi = f[P.X_LO_M], f[P.X_HI_M]
    if f[P.PLANT] == 3:
        phi_m = (f[P.PHI_M0], f[P.PHI_M1], f[P.PHI_M2], f[P.PHI_M3])
        phi_r = (f[P.PHI_R0], f[P.PHI_R1], f[P.PHI_R2], f[P.PHI_R3])
        ka, ba_m, ba_r, wn2 = f[P.KA_N_PER_M], f[P.BA_MOTION], f[P.BA_REST], f[P.WN2]
        for _ in range(n):
            x, v, q, qd = feedhorn_substep(
                x, v, q, qd, mass, damping, force, h, bu, bd, cu, visc, cd, sticky, decay_h,
                ka, ba_m, ba_r, wn2, phi_m, phi_r,
            )  # fmt: skip
            x, v = end_stops(x, v, x_lo, x_hi)
    else:
        for _ in range(n):
            x0, v0 = x, v
            fk = force - half_dm * v * v if half_dm != 0.0 else force
            x, v = advance_body(x, v, mass, damping, fk, h, bu, bd, cu, visc, cd, sticky,
                                decay_h)  # fmt: skip
            x, v = end_stops(x, v, x_lo, x_hi)
            if v == 0.0 and v0 == 0.0 and x == x0:
                break  # at rest under a frozen force: every later plant step is this one
    s[S.X], s[S.V], s[S.Q], s[S.QD] = x, v, q, qd


@njit(inline="always")
def begin_period(f, s, fext, sig, u_external=math.nan):
    """The controller's half of period k: read, trajectory, control law, drive chain and the
    force for the plant (returned); this period's signals go to ``sig`` (all but the
    deflection, which :func:`end_period` adds).  A finite ``u_external`` is the controller
    output instead of the control law's (an external controller, e.g. the firmware on an
    emulated MCU: the drive chain and the plant act on it as on the law's)."""
    k = int(s[S.K])
    tc = f[P.PERIOD_S]
    t = k * tc
    target = f[P.TARGET_BITS]
    x = s[S.X]
    v_now = s[S.V]
    meas = read_sensor(x, f[P.BITS_PER_M], f[P.INTEGER_BITS] != 0, f[P.ADC_MAX_BITS],
                       f[P.NOISE_BITS], f[P.NOISE_SEED], k)  # fmt: skip
    desired, vel_d, acc_d = _reference(f, s, target, tc, meas)
    e = desired - meas
    acc0 = s[S.ACC]
    if u_external != u_external:
        u_calc = _control(f, s, e, tc)
        u_calc = _beyond(f, s, acc0, e, u_calc, vel_d, acc_d, tc, meas)
    else:
        u_calc = u_external  # an external controller's output
    s[S.LAST_MEAS], s[S.LAST_CHANGE_S], s[S.STALLED_AT_S] = stall_update(
        meas, t, s[S.LAST_MEAS], s[S.LAST_CHANGE_S], s[S.STALLED_AT_S], f[P.STALL_STOP_S], target
    )
    stalled = s[S.STALLED_AT_S] == s[S.STALLED_AT_S]
    u_apply, u_i, s[S.U_PREV] = drive_chain(
        u_calc, stalled, f[P.INTEGER_PWM] != 0, f[P.SATURATION] != 0, f[P.U_MAX_BITS],
        f[P.DELAY] != 0, s[S.U_PREV], f[P.CURRENT_LIMIT] != 0, f[P.I_LIM_BITS],
        f[P.EMF_BITS_S_PER_M] * v_now,
    )  # fmt: skip
    force = f[P.F_BIT_N] * u_i + f[P.F_STATIC_N]
    external = f[P.F_STATIC_N]  # everything but the drive (for the jack's lock)
    if f[P.X_DEP] != 0:
        fe = _external_force(f, s, x, t)
        force += fe
        external += fe
    n_f = int(f[P.FEXT_LEN])
    if n_f > 0:
        fe = fext[int(f[P.FEXT_OFF]) + k] if k < n_f else 0.0
        force += fe
        external += fe
    _lock(f, s, external)
    sig[SIG.TIME_S] = t
    sig[SIG.DESIRED_BITS] = desired
    sig[SIG.POSITION_BITS] = meas
    sig[SIG.ERROR_BITS] = e
    sig[SIG.ACCUMULATED_ERROR_BITS] = s[S.ACC]
    sig[SIG.U_CALCULATED_BITS] = u_calc
    sig[SIG.U_APPLIED_BITS] = u_apply
    sig[SIG.VELOCITY_BITS_S] = v_now * f[P.BITS_PER_M]
    sig[SIG.STROKE_M] = x
    sig[SIG.SATURATED] = 1.0 if abs(u_calc) > f[P.U_MAX_BITS] else 0.0
    sig[SIG.STALLED] = 1.0 if stalled else 0.0
    sig[SIG.CURRENT_A] = (u_i - f[P.EMF_BITS_S_PER_M] * v_now) * f[P.AMPS_PER_BIT]
    return force


@njit(inline="always")
def end_period(f, s, sig):
    """Close period k: the deflection it ended with and where the beam then points; the next
    period is k + 1."""
    sig[SIG.FEEDHORN_DEFLECTION_MM] = s[S.Q] * 1000.0
    sig[SIG.BEAM_BITS] = beam_bits(s[S.X], s[S.Q], f[P.BITS_PER_M])
    s[S.K] += 1.0


@njit(inline="always")
def step_period(f, s, fext, sig):
    """Advance one row by one controller period; this period's signals go to ``sig``."""
    force = begin_period(f, s, fext, sig)
    plant_substeps(f, s, force, plant_decay(f, s), int(f[P.N_SUB]))
    end_period(f, s, sig)


@njit
def step_external(F, S_, fext, series, u_bits):
    """One period of row 0 with the controller output ``u_bits`` supplied from outside (the
    external-controller entry point: :meth:`~vsatctl.sim.run.engine.ClosedLoop.step` with
    ``u_bits``); the signals go to ``series[0, :, 0]``."""
    f, s = F[0], S_[0]
    sig = series[0, :, 0]
    k = int(s[S.K])
    force = begin_period(f, s, fext, sig, u_bits)
    plant_substeps(f, s, force, plant_decay(f, s), int(f[P.N_SUB]))
    end_period(f, s, sig)
    metric_update(f, s, k, sig)


# --- rows ----------------------------------------------------------------------------------
@njit
def init_rows(F, S_):
    """The state of every row at the start of its run (at rest at its start position)."""
    for r in range(F.shape[0]):
        f, s = F[r], S_[r]
        s[:] = 0.0
        s[S.X] = f[P.START_BITS] / f[P.BITS_PER_M]
        s[S.MASS], s[S.DAMPING] = f[P.MASS0_KG], f[P.DAMP0_N_S_PER_M]
        s[S.BAND_UP_N], s[S.BAND_DOWN_N] = f[P.ST_UP_N], f[P.ST_DOWN_N]
        s[S.KIN_UP_N], s[S.KIN_DOWN_N] = f[P.ST_CUP_N], f[P.ST_CDOWN_N]
        s[S.LAST_MEAS] = s[S.STALLED_AT_S] = s[S.POSE_X] = s[S.DECAY_MASS] = math.nan
        s[S.MASS_LOAD_KG] = math.nan
        s[S.TRAJ_POS] = f[P.START_BITS]
        s[S.TRAJ_DONE] = 1.0 if abs(f[P.TARGET_BITS] - f[P.START_BITS]) == 0.0 else 0.0
        reference_reset(f, s, f[P.START_BITS], f[P.TARGET_BITS])
        metric_reset(s)


@njit
def run_rows(F, S_, fext, out, series, n_periods, want_series, shortcut):
    """Advance every row by up to ``n_periods`` periods (never past its ``n_steps``).

    ``series[r, :, j]`` receives the signals of the j-th period of this call (if
    ``want_series``); a row that completes its run gets its metrics in ``out[r]``.
    ``shortcut`` enables the exact early exit at a fixed point.
    """
    scratch = np.empty(NSIG + N_DYNAMIC)  # owned here: kept alive to the end (see below)
    sig, prev = unmanaged(scratch[:NSIG]), unmanaged(scratch[NSIG:])
    F, S_, fext, out, series = (unmanaged(F), unmanaged(S_), unmanaged(fext), unmanaged(out),
                                unmanaged(series))  # fmt: skip
    for r in range(F.shape[0]):
        f, s = F[r], S_[r]
        n_steps = int(f[P.N_STEPS])
        j = 0
        fixed = False
        acc_seen = math.nan  # the accumulated error at the start of the last resting period
        while j < n_periods and s[S.K] < n_steps:
            k = int(s[S.K])
            if fixed and not want_series:  # the rest of this call at once
                k_end = min(n_steps, k + (n_periods - j))
                metric_fill(f, s, k, k_end, sig)
                s[S.K] = k_end
                break
            if fixed:
                sig[SIG.TIME_S] = k * f[P.PERIOD_S]
                s[S.K] = k + 1
            else:
                check = shortcut and s[S.V] == 0.0
                if check:
                    # an integrator winding up against stiction changes every period: test
                    # (and copy the state) only once it has held for a period (a fixed point
                    # is then found one period later, which changes nothing)
                    acc = s[S.ACC]
                    check = acc == acc_seen
                    acc_seen = acc
                if check:
                    for i in range(1, N_DYNAMIC):
                        prev[i] = s[i]
                step_period(f, s, fext, sig)
                if check and s[S.V] == 0.0:
                    fixed = at_fixed_point(f, s, prev, k, sig[SIG.POSITION_BITS])
            metric_update(f, s, k, sig)
            if want_series:
                for i in range(NSIG):
                    series[r, i, j] = sig[i]
            j += 1
        if s[S.K] >= n_steps:
            metric_finish(f, s, out[r])
    scratch[0] = 0.0  # the unmanaged views above point into it: its last use is here
