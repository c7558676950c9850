"""The kernel's parameter columns that a loop configuration and the plant parameters fix:
the issue-14 blocks (:func:`beyond_columns`: feed-forward, anti-windup, the S-curve's window,
the shaper's taps and their memory in the row's state tail) and the columns that follow from
the plant parameters (:func:`param_columns`: the actuator, the friction of the effects, the
antenna), each computed with the operations (and in the order) of the model it comes from.
Used by :mod:`.table` to pack rows."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ...control.antiwindup import AntiWindupSpec
from ...control.feedforward import FeedForwardSpec, speed_cap_coefficient
from ...control.scurve import STATE_HEAD
from ...control.shaper import ShaperSpec
from ...errors import ConfigError
from ...plant.body import (
    G_M_S2,
    deadzone_band,
    lagrange_gravity,
    linkage_gravity,
    lumped_terms,
    pose_arms,
)
from ...plant.friction import deadzone_straddle_message
from .schema import P

if TYPE_CHECKING:  # pragma: no cover
    from .table import Context

__all__ = ["beyond_columns", "moment_arm", "param_columns", "set_column"]


def _py_square(values: np.ndarray) -> np.ndarray:
    """``v ** 2`` as CPython computes it (libm pow, not v * v: they differ in the last bit)."""
    return np.array([v**2 for v in np.asarray(values, float).tolist()], dtype=float)


def set_column(F: np.ndarray, name: str, value) -> None:
    F[:, P[name.upper()]] = value


def beyond_columns(ctx: Context, controller, tr, fx, shaper) -> dict[str, float]:
    """The columns of the issue-14 blocks: feed-forward through the profile's identified
    model (the correction and the dead zone of the effects), anti-windup, the S-curve's window
    and the shaper's taps, with the offsets of their memory in the row's state tail."""
    T, fixed, cols = ctx.T, bool(controller.fixed_point), {}
    margin = tr.speed_margin if tr is not None and tr.shape == "scurve" else None
    if controller.feedforward or margin is not None:
        ff = FeedForwardSpec.from_profile(
            ctx.profile, gain=controller.feedforward, correction=fx.correction,
            gravity=fx.gravity, deadzone_compensation=fx.deadzone, fixed_point=fixed,
        )  # fmt: skip
        if fixed and tr is not None and controller.feedforward:  # the int64 products
            vmax = max(tr.vmax_bits_s, tr.vmax_down_bits_s or 0.0)
            ff.check_headroom(vmax, max(tr.accel_bits_s2, tr.decel), T, ctx.scale)
        names = ("ff_inv_c", "ff_inv_ca", "ff_dz_up", "ff_dz_down", "ff_gain")
        cols |= dict(zip(names, ff.coefficients(ctx.scale), strict=True))
        if margin is not None:  # the plan's cap per bit of the drive's headroom
            cols["sc_cap_k"] = speed_cap_coefficient(ff.c_bits_per_bit_s, margin, fixed)
        tabs = ff.tables()
        if tabs is not None:
            cols["ff_dzt_on"] = 1.0
            for i, (up, down) in enumerate(zip(*tabs, strict=True)):
                cols[f"ff_dzt_up{i}"], cols[f"ff_dzt_dn{i}"] = float(up), float(down)
    aw = controller.anti_windup
    cols["aw_limit"] = math.inf
    if aw in ("conditional", "back-calculation"):
        mode, limit, kt_ki = AntiWindupSpec(aw, kt_per_s=controller.kt).parameters(
            controller.kp, controller.ki, T, ctx.p.u_max_bits, fixed_point=fixed,
            scale=ctx.scale,
        )  # fmt: skip
        cols |= {"aw_mode": mode, "aw_limit": limit, "aw_kt_ki": kt_ki}
    tail = 0
    if tr is not None and tr.shape == "scurve":
        sc = tr.scurve(fixed)
        n = sc.window(T)
        cols |= {"sc_vmax_down": sc.vmax_down, "sc_n": n, "sc_off": tail,
                 "decel_bits_s2": tr.accel_bits_s2, "sc_gov_bits": sc.governor_bits or 0.0,
                 "sc_gov_decel": sc.governor_decel_bits_s2 or 0.0}  # fmt: skip
        tail += STATE_HEAD + n
    if shaper is not None:
        taps, amps = ShaperSpec(shaper.kind, shaper.freq_hz, shaper.zeta, fixed).discrete(T)
        if taps.size > 8:  # pragma: no cover - two taps per impulse, at most 4 impulses
            raise ConfigError(f"shaper {shaper.kind} has {taps.size} taps, more than 8")
        size = int(taps[-1]) + 2
        cols |= {"sh_on": 1.0, "sh_n_taps": taps.size, "sh_len": size, "sh_off": tail}
        for i, (n_i, a_i) in enumerate(zip(taps.tolist(), amps.tolist(), strict=True)):
            cols[f"sh_tap{i}"], cols[f"sh_amp{i}"] = n_i, a_i
        tail += 3 * size
    cols["tail_len"] = tail
    return cols


def param_columns(ctx: Context, F, fx, plant: str, prm: dict) -> None:
    """The columns that follow from the plant parameters (:data:`PARAM_FIELDS`), computed
    with the operations of AxisParams, the effects' stiction and the plant models."""
    p = ctx.p
    n = F.shape[0]
    # actuator (AxisParams.from_profile): the armature's thrust per bit and the total damping;
    # a row whose identified c, a differ from the profile's is a plant whose c a and a differ
    # by those factors (its mass Jeq the same): thrust x (c a) / (c0 a0), damping x a / a0
    act = ctx.profile.actuator
    jeq = prm["effective_mass_kg"]
    km = prm["thrust_constant_n_per_a"]
    ca = prm["model_gain_c"] * prm["model_pole_a_per_s"]
    npb = km * p.volts_per_bit / p.ohm * (ca / (act.model_gain_c * act.model_pole_a_per_s))
    beq = prm["effective_damping_n_s_per_m"] * (
        prm["model_pole_a_per_s"] / act.model_pole_a_per_s
    )
    f_bit = npb * fx.correction
    set_column(F, "f_bit_n", f_bit)
    set_column(F, "jeq_kg", jeq)
    set_column(F, "beq_n_s_per_m", beq)
    set_column(F, "emf_bits_s_per_m", km / p.volts_per_bit)  # Ke = KM (SI)
    set_column(F, "g_const_n", -jeq * p.gravity_corr_m_s2)
    set_column(F, "noise_bits", prm["noise_counts_sigma"] if fx.noise else np.zeros(n))
    # friction of the actuator body for the effects switched on: the dead zone is the
    # breakaway band (and the kinetic floor in its direction), the coulomb force the floor
    coulomb = prm["coulomb_n"] if fx.friction else np.zeros(n)
    viscous = prm["viscous_n_s_per_m"] if fx.friction else np.zeros(n)
    ma, mm, ra = prm["antenna_mass_kg"], prm["moving_mass_kg"], prm["antenna_radius_m"]
    g = ctx.linkage.geometry
    a1 = g.c1 / (g.actuator_chassis_m + p.lumped_mass_stroke_m)
    kk = 1.0 / (a1 * p.crank_m**2)
    k3 = G_M_S2 / (p.crank_m * a1) * mm - G_M_S2 * kk * ma * ra
    if fx.deadzone:
        # the dead zone was measured at a position: friction = dead zone minus the gravity
        # there (in this gravity mode), so gravity is not counted twice (SPEC 5)
        g_dz = _gravity_at_deadzone(ctx, fx, plant, ma, mm, ra, k3, jeq)
        up, down = _py(deadzone_band)(
            prm["deadzone_up_bits"], prm["deadzone_down_bits"], f_bit, g_dz
        )
        bad = ~((up > 0) & (down < 0))
        if bad.any():
            raise ConfigError(_straddle_message(ctx, fx, prm, f_bit, g_dz, bad))
        cup = np.where(up >= coulomb, up, coulomb)
        cdown = np.where(-down >= coulomb, -down, coulomb)
        sticky = (up > 0) | (down < 0) | (cup > 0) | (cdown != 0)
    else:
        up, down, cup, cdown = coulomb, -coulomb, coulomb, coulomb
        sticky = (up > 0) | (down < 0) | (cup > 0)
    for name, v in (
        ("st_up_n", up),
        ("st_down_n", down),
        ("st_cup_n", cup),
        ("st_visc_n_s_per_m", viscous),
        ("st_cdown_n", cdown),
        ("sticky", sticky),
        # the screw jack's lock is its friction: only where friction is modelled
        ("self_locking", sticky & (not _back_drivable(ctx, fx))),
    ):
        set_column(F, name, v)  # fmt: skip
    # antenna (Mm, Ra, Ma): nonlinear mass, gravity lever, linearised K1..K3, feedhorn
    ra2 = _py_square(ra)
    wn = p.feedhorn_wn_rad_s
    ba_rest = 2.0 * p.feedhorn_zeta * wn * ma
    for name, v in lumped_terms(ma, mm, ra, ra2, p.crank_m).items():
        set_column(F, name, v)  # i_sum, Ma Ra, Mm L1, Ma Ra^2, the eq.-3.18 lever
    set_column(F, "ba_rest", ba_rest)
    set_column(F, "ba_motion", 2.0 * p.feedhorn_zeta_motion * wn * ma)
    set_column(F, "k3_n_per_m", k3)
    set_column(F, "mm_kg", mm)
    if plant == "linearized":
        set_column(F, "mass0_kg", jeq + kk * ma * ra2)
        set_column(F, "damp0_n_s_per_m", beq + kk * ba_rest)
    else:
        set_column(F, "mass0_kg", jeq)
        set_column(F, "damp0_n_s_per_m", beq)
    set_column(F, "ka_n_per_m", ma * wn**2)


def moment_arm(ctx: Context, fx) -> str:
    return ctx.profile.dynamics.moment_arm if fx.moment_arm is None else fx.moment_arm


def _back_drivable(ctx: Context, fx) -> bool:
    return ctx.profile.dynamics.back_drivable if fx.back_drivable is None else fx.back_drivable


#: the sampled parameters a dead zone's straddle depends on (named in its message)
_STRADDLE_KEYS = ("deadzone_up_bits", "deadzone_down_bits", "antenna_mass_kg", "moving_mass_kg",
                  "antenna_radius_m", "thrust_constant_n_per_a", "model_gain_c",
                  "model_pole_a_per_s")  # fmt: skip


def _straddle_message(ctx: Context, fx, prm: dict, f_bit, g_dz, bad) -> str:
    """The first sample whose dead zone does not straddle the gravity, with its parameters."""
    i = int(np.argmax(bad))
    n = bad.size

    def at(v) -> float:
        return float(np.broadcast_to(np.asarray(v, dtype=float), (n,))[i])

    values = ", ".join(f"{k} {at(prm[k]):.4g}" for k in _STRADDLE_KEYS if k in prm)
    return deadzone_straddle_message(
        at(prm["deadzone_up_bits"]), at(prm["deadzone_down_bits"]), at(f_bit), at(g_dz),
        ctx.profile.dynamics.deadzone_position_bits, fx.gravity, fx.correction,
        f"sample {i} of {n} ({values})" if n > 1 else f"profile {ctx.profile.name} ({values})",
    )  # fmt: skip


def _gravity_at_deadzone(ctx: Context, fx, plant: str, ma, mm, ra, k3, jeq):
    """Gravity on the actuator at the dead zone's position in the gravity mode of ``fx`` (the
    kernel's expressions: plant.body.lagrange_gravity / linkage_gravity, or -K3 (x - x_m0))."""
    p = ctx.p
    if fx.gravity == "off":
        return 0.0
    if fx.gravity == "constant":
        return -jeq * p.gravity_corr_m_s2
    if plant == "linearized":
        return -k3 * (ctx.x_dz - p.lumped_mass_stroke_m)
    # the kernel's blocks themselves, elementwise on the sampled masses (numpy, same doubles)
    sphi, _, s_b, c_ab = _py(pose_arms)(*ctx.pose_dz, ctx.pose["cos_ref"], ctx.pose["sin_ref"])
    crank = p.crank_m
    if moment_arm(ctx, fx) == "lagrange":
        return _py(lagrange_gravity)(s_b, ctx.pose_dz[0], crank * sphi, ma * ra, mm * crank)
    return _py(linkage_gravity)(s_b, c_ab, mm * crank - ma * ra, crank)


def _py(fn):
    """The plain-Python body of a compiled block (to apply it to numpy arrays)."""
    return getattr(fn, "py_func", fn)
