"""Scenarios packed for the kernel: one row of parameters (columns of :mod:`.schema`) per
scenario, plus the buffer of external force series.

:func:`pack_scenarios` packs a list of :class:`~vsatctl.sim.run.scenario.Scenario` (each may
differ in everything); :func:`pack_columns` packs ``n`` variants of one scenario straight from
columns (start, target, loads, wind, plant parameters) without a Python object per scenario
(the Monte-Carlo sweep).  Every column is computed with the operations (and in the order) of
the model it comes from: AxisParams, the stiction of the effects, the plant models, the
controller objects (``control.pid.kernel_columns``) and the trajectory generator.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from ...control.pid import kernel_columns
from ...control.scurve import scurve_planned_s
from ...control.shaper import ShaperSpec
from ...control.trajectory import thesis_stop_bits, trajectory_code
from ...errors import ConfigError
from ...kinematics import ElevationLinkage
from ...plant import lagrange as LG
from ...plant.body import GRAVITY_CODES, oscillator_transition, pose
from ...plant.lagrange import NonlinearDynamics
from ...plant.params import AxisParams
from ...plant.wind import THESIS_COEFF_N_S2_M2, half_rho_cd_area
from ...profile import Profile, load_profile
from ..run.scenario import Scenario
from . import step as K
from .columns import beyond_columns, moment_arm, param_columns, set_column
from .schema import NP, NS, PLANT_CODES, P

SUBSTEP_S = 0.001  # default plant step of the nonlinear and flexible models
#: the most controller periods one run may have (its series: 12 signals x 8 bytes each, so
#: at most ~100 MB); a longer duration at the profile's period is refused, not allocated
MAX_SAMPLES = 1_000_000

#: Plant parameters that may differ per scenario: name -> (profile section, field).
PARAM_FIELDS: dict[str, tuple[str, str]] = {
    "moving_mass_kg": ("antenna", "moving_mass_kg"),
    "antenna_radius_m": ("antenna", "radius_m"),
    "antenna_mass_kg": ("antenna", "mass_kg"),
    "coulomb_n": ("friction", "coulomb_n"),
    "viscous_n_s_per_m": ("friction", "viscous_n_s_per_m"),
    "deadzone_up_bits": ("friction", "deadzone_up_bits"),
    "deadzone_down_bits": ("friction", "deadzone_down_bits"),
    "model_gain_c": ("actuator", "model_gain_c"),
    "model_pole_a_per_s": ("actuator", "model_pole_a_per_s"),
    "effective_mass_kg": ("actuator", "effective_mass_kg"),
    "effective_damping_n_s_per_m": ("actuator", "effective_damping_n_s_per_m"),
    "thrust_constant_n_per_a": ("actuator", "thrust_constant_n_per_a"),
    "noise_counts_sigma": ("sensor", "noise_counts_sigma"),
}


def profile_with(profile: Profile, params: Mapping[str, float] | None) -> Profile:
    """The profile with some :data:`PARAM_FIELDS` replaced (validated like any profile): a
    batch scenario with its own plant parameters, as one profile."""
    if not params:
        return profile
    sections: dict[str, dict[str, float]] = {}
    for name, value in params.items():
        if name not in PARAM_FIELDS:
            raise ConfigError(f"unknown plant parameter {name!r}; valid: {', '.join(PARAM_FIELDS)}")
        sec, fld = PARAM_FIELDS[name]
        sections.setdefault(sec, {})[fld] = float(value)
    return profile.replace(**sections)


def nominal_params(profile: Profile) -> dict[str, float]:
    """The profile's values of :data:`PARAM_FIELDS`."""
    d = profile.to_dict()
    return {name: float(d[sec][fld]) for name, (sec, fld) in PARAM_FIELDS.items()}


def n_substeps(plant: str, plant_dt_s: float | None, period_s: float) -> int:
    """Plant steps per controller period: exact (one) for the actuator and linearised plants,
    1 ms for the nonlinear and flexible ones, unless ``plant_dt_s`` says otherwise."""
    if plant_dt_s is not None:
        return max(1, int(round(period_s / plant_dt_s)))
    return 1 if plant in ("actuator", "linearized") else int(round(period_s / SUBSTEP_S))


class Context:
    """Per-profile constants (linkage, axis parameters, pose constants, templates)."""

    def __init__(self, profile: Profile):
        self.profile = profile
        self.linkage = lk = ElevationLinkage(profile)
        self.p: AxisParams = AxisParams.from_profile(profile, lk)
        g = lk.geometry
        self.dynamics = dyn = NonlinearDynamics(profile)
        ax = dyn.params  # the pose's constants, as plant.lagrange derives them (one source)
        self.pose = {
            "c1_m": float(g.c1),
            "c2_m": float(g.c2),
            "crank_m": float(g.crank_m),
            "chassis_m": float(g.actuator_chassis_m),
            "crank2_m2": g.crank_m**2,
            "l0_m": float(ax[LG.L0]),
            "cos_t0": float(ax[LG.COS_T0]),
            "sin_t0": float(ax[LG.SIN_T0]),
            "cos_ref": float(ax[LG.COS_REF]),
            "sin_ref": float(ax[LG.SIN_REF]),
            "cos_off": float(ax[LG.COS_OFF]),
            "sin_off": float(ax[LG.SIN_OFF]),
        }
        d = profile.disturbance
        self.wind = {
            "wind_mode": 0.0 if d.wind_model == "physical" else 1.0,
            "wind_q": half_rho_cd_area(profile) if d.wind_model == "physical"
            else THESIS_COEFF_N_S2_M2,
            "wind_lever_m": d.wind_lever_m,
        }  # fmt: skip
        self.feedhorn_m = abs(d.feedhorn_load_lever_m)  # the feedhorn from the elevation axis
        self.x_dz = profile.dynamics.deadzone_position_bits / self.p.bits_per_m
        self.pose_dz = pose(
            self.x_dz, *(self.pose[k] for k in ("chassis_m", "crank_m", "l0_m", "cos_t0",
                                                 "sin_t0", "c1_m", "c2_m"))
        )  # fmt: skip
        self.levers = {"reflector": d.reflector_load_lever_m, "feedhorn": d.feedhorn_load_lever_m}
        self.T = profile.controller.period_s
        self.scale = profile.controller.fixed_point_scale
        lo, hi = lk.operating_stroke_range_m
        self.bits_range = (lo * self.p.bits_per_m, hi * self.p.bits_per_m)
        self.nominal = nominal_params(profile)
        self.templates: dict[tuple, np.ndarray] = {}


_contexts: dict[int, tuple[Profile, Context]] = {}
_contexts_lock = threading.Lock()


def context_for(profile: Profile | None) -> Context:
    """The (cached) constants of ``profile`` (default: the built-in one)."""
    key = 0 if profile is None else id(profile)
    hit = _contexts.get(key)
    if hit is not None and (profile is None or hit[0] is profile):
        return hit[1]
    with _contexts_lock:
        ctx = Context(profile or load_profile())
        if len(_contexts) > 32:
            _contexts.clear()
        _contexts[key] = (profile, ctx)  # the reference keeps id(profile) unique
        return ctx


@dataclass
class BatchTable:
    """Scenarios packed for the kernel: parameter rows ``F`` (n x schema.NP), the buffer of
    external force samples ``fext`` (one per period, rows point into it by ``fext_off`` and
    ``fext_len``), and the state rows ``S`` (n x schema.NS) at the start of the runs."""

    F: np.ndarray
    fext: np.ndarray = field(default_factory=lambda: np.zeros(1))
    S: np.ndarray | None = None

    def __post_init__(self):
        if self.S is None:
            tail = int(self.F[:, P.TAIL_LEN].max()) if self.F.shape[0] else 0
            self.S = np.zeros((self.F.shape[0], NS + tail))
            K.init_rows(self.F, self.S)

    def __len__(self) -> int:
        return self.F.shape[0]

    @property
    def n_steps(self) -> np.ndarray:
        return self.F[:, P.N_STEPS].astype(np.int64)


def _broadcast(value, n: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        return np.full(n, arr, dtype=float)
    if arr.shape != (n,):
        raise ConfigError(f"per-scenario columns must have length {n}, got shape {arr.shape}")
    return arr


def pack_columns(
    base: Scenario,
    n: int,
    *,
    profile: Profile | None = None,
    start_bits=None,
    target_bits=None,
    duration_s=None,
    load_kg=None,
    load_at=None,
    wind_m_s=None,
    gust_m_s=None,
    onset_s=None,
    params: Mapping[str, np.ndarray | float] | None = None,
    check: bool = True,
    gust_seed=None,
) -> BatchTable:
    """Pack ``n`` variants of ``base``: each keyword is a scalar or an array of length ``n``
    replacing that field (``load_at``: "reflector"/"feedhorn" strings); ``params`` replaces
    :data:`PARAM_FIELDS` of the profile per scenario.  Everything else (controller,
    trajectory, plant, effects, gust period, plant step, force series) comes from ``base``."""
    ctx = context_for(profile)
    dist = base.disturbances
    start = _broadcast(base.start_bits if start_bits is None else start_bits, n)
    target = _broadcast(base.target_bits if target_bits is None else target_bits, n)
    if check:
        lo, hi = ctx.bits_range
        for name, arr in (("start_bits", start), ("target_bits", target)):
            bad = ~((arr >= lo - 1e-9) & (arr <= hi + 1e-9))
            if bad.any():
                raise ConfigError(
                    f"{name} must be within {lo:.1f}..{hi:.1f} BITS (operating range of "
                    f"profile {ctx.profile.name}), got {arr[bad][0]:g}"
                )
    dur = _broadcast(base.duration_s if duration_s is None else duration_s, n)
    if not np.all(np.isfinite(dur) & (dur > 0) & (dur <= 3600)):
        raise ConfigError("duration_s must be within 0..3600 s (exclusive of 0)")
    load = _broadcast(dist.load_kg if load_kg is None else load_kg, n)
    if load_at is None:
        lever = np.full(n, ctx.levers[dist.load_at])
    elif isinstance(load_at, str):
        lever = np.full(n, ctx.levers[load_at])
    else:
        names = np.asarray(load_at)
        lever = np.where(names == "feedhorn", ctx.levers["feedhorn"], ctx.levers["reflector"])
    wind = _broadcast(dist.wind_m_s if wind_m_s is None else wind_m_s, n)
    gust = _broadcast(dist.gust_m_s if gust_m_s is None else gust_m_s, n)
    onset = _broadcast(dist.onset_s if onset_s is None else onset_s, n)
    given = {}
    for name, value in (params or {}).items():
        if name not in PARAM_FIELDS:
            raise ConfigError(f"unknown plant parameter {name!r}; valid: {', '.join(PARAM_FIELDS)}")
        given[name] = _broadcast(value, n)
    key = (base.controller, base.trajectory, base.plant, base.effects, base.plant_dt_s,
           dist.gust_period_s, base.shaper)  # fmt: skip
    F0 = _template(ctx, key)
    F = np.repeat(F0[None, :], n, axis=0)
    if given:
        prm = {k: given.get(k, np.full(n, v)) for k, v in ctx.nominal.items()}
        param_columns(ctx, F, base.effects, base.plant, prm)
    T = ctx.T
    set_column(F, "start_bits", start)
    set_column(F, "target_bits", target)
    n_steps = [int(round(d / T)) + 1 for d in dur.tolist()]
    if max(n_steps, default=0) > MAX_SAMPLES:
        d = float(dur[int(np.argmax(n_steps))])
        raise ConfigError(
            f"duration_s {d:g} s at the controller period {T:g} s is {max(n_steps)} samples; "
            f"at most {MAX_SAMPLES} (duration_s <= {(MAX_SAMPLES - 1) * T:g} s at this period)"
        )
    set_column(F, "n_steps", n_steps)
    if base.trajectory is not None:
        grid = T if base.controller.fixed_point else None  # the firmware's integer grid
        set_column(F, "thesis_stop_bits", thesis_stop_bits(base.trajectory, start, target, grid))
    for name, v in metric_geometry(ctx, target).items():
        set_column(F, name, v)
    set_column(F, "plan_end_s", planned_move_s(base.trajectory, start, target, T, base.shaper,
                                               planning_top_speed(ctx, base)))  # fmt: skip
    set_column(F, "load_kg", load)
    set_column(F, "lever_m", lever)
    set_column(F, "wind_m_s", wind)
    set_column(F, "gust_m_s", gust)
    if dist.gust_model == "kaimal":
        seeds = _broadcast(dist.gust_seed if gust_seed is None else gust_seed, n)
        _spectral_gusts(F, gust, wind, seeds)
    set_column(F, "onset_s", onset)
    # what the force depends on
    grav = F0[P.GRAVITY]
    wind_on = (wind != 0) | (gust > 0)  # signed: from the front (> 0) or behind (< 0)
    x_dep = (grav == 2) | (load > 0) | wind_on | (F0[P.PLANT] == PLANT_CODES["nonlinear"])
    set_column(F, "wind_on", wind_on)
    set_column(F, "x_dep", x_dep)
    set_column(F, "f_static_n", np.where(x_dep, 0.0, F[:, P.G_CONST_N] if grav == 1 else 0.0))
    fext = np.zeros(1)
    if dist.force_n:
        samples = force_samples(dist, T, F[:, P.N_STEPS].max())
        fext = samples
        set_column(F, "fext_len", samples.size)
    return BatchTable(F, fext)


def _spectral_gusts(F, sigma, wind, seeds) -> None:
    """Each row's Kaimal gust components (plant/gusts.py) from its sigma, mean wind and seed."""
    from ...plant.gusts import N_COMPONENTS, gust_components

    a0, w0, p0 = P.GS_AMP0, P.GS_W0, P.GS_PH0
    for r in range(F.shape[0]):
        amp, w, ph = gust_components(float(sigma[r]), float(wind[r]), int(seeds[r]))
        F[r, a0 : a0 + N_COMPONENTS], F[r, w0 : w0 + N_COMPONENTS] = amp, w
        F[r, p0 : p0 + N_COMPONENTS] = ph
        F[r, P.GUST_N] = N_COMPONENTS if sigma[r] > 0 else 0


def metric_geometry(ctx: Context, target_bits) -> dict[str, np.ndarray]:
    """Per-row factors of the physical metrics at the target: elevation per BIT
    (dtheta1/dx / bits_per_m, in degrees), and per mm of feedhorn deflection (stroke) the
    boresight error [deg] and the tip deflection [mm] at the feedhorn (|feedhorn lever| from
    the elevation axis), and the profile's ``transmit_inhibit_deg`` in BITS at the target."""
    lo, hi = ctx.linkage.mechanical_stroke_range_m
    x = np.clip(np.asarray(target_bits, float) / ctx.p.bits_per_m, lo, hi)
    d1 = np.atleast_1d(ctx.dynamics.crank_rate_per_stroke_rad_per_m(x))
    deg = np.degrees(d1)
    deg_per_bit = deg / ctx.p.bits_per_m
    return {
        "deg_per_bit": deg_per_bit,
        "inhibit_abs_bits": ctx.profile.specs.transmit_inhibit_deg / deg_per_bit,
        "fh_deg_per_mm": deg / 1000.0,
        "fh_mm_per_mm": d1 * ctx.feedhorn_m,
    }


def planned_move_s(
    trajectory, start_bits, target_bits, dt_s=0.01, shaper=None, top_speed=None
) -> np.ndarray:
    """Duration of the planned move [s] per row, the input shaper's length added: the
    trapezoid's D/V + V/2A + V/2D (the triangle when V is not reached); the S-curve's
    closed form (control.scurve.planned_s, within 2 periods of the generator), at a speed
    capped along the travel (``speed_margin``; ``top_speed`` the model's top speed at
    positions, FeedForwardSpec.top_speed_bits_s) the harmonic mean of the capped speed over
    the move; 0 without a trajectory (the step is commanded at once, only the shaper spreads
    it)."""
    dist = np.abs(np.asarray(target_bits, float) - np.asarray(start_bits, float))
    extra = 0.0
    if shaper is not None:
        taps, _ = ShaperSpec(shaper.kind, shaper.freq_hz, shaper.zeta).discrete(dt_s)
        extra = float(taps[-1]) * dt_s
    if trajectory is None:
        return np.where(dist > 0, extra, 0.0)
    if trajectory.shape == "scurve":
        sc = trajectory.scurve()
        up = np.asarray(target_bits, float) >= np.asarray(start_bits, float)
        v = np.where(up, sc.vmax_bits_s, sc.vmax_down)
        if trajectory.speed_margin is not None and top_speed is not None:
            v = _capped_mean_speed(v, start_bits, target_bits, up, trajectory.speed_margin,
                                   top_speed)  # fmt: skip
        return scurve_planned_s(dist, v, sc.accel_bits_s2, sc.window(dt_s) * dt_s) + extra
    v, a, d = trajectory.vmax_bits_s, trajectory.accel_bits_s2, trajectory.decel
    full = dist >= v * v / (2 * a) + v * v / (2 * d)
    vp = np.sqrt(2 * dist * a * d / (a + d))
    return np.where(full, dist / v + v / (2 * a) + v / (2 * d), vp / a + vp / d) + extra


def _capped_mean_speed(vmax, start_bits, target_bits, up, margin, top_speed, n=33):
    """The harmonic mean over each move of min(vmax, (1 - margin) x the top speed) [BITS/s]:
    the constant speed that covers the move in the capped plan's cruising time."""
    start = np.atleast_1d(np.asarray(start_bits, float))
    target = np.atleast_1d(np.asarray(target_bits, float))
    s = np.linspace(0.0, 1.0, n)
    pos = start[:, None] + (target - start)[:, None] * s[None, :]
    t_up, t_down = top_speed(pos)
    up = np.broadcast_to(np.atleast_1d(up), start.shape)[:, None]
    cap = (1.0 - margin) * np.where(up, t_up, -t_down)
    v = np.minimum(np.broadcast_to(np.atleast_1d(vmax), start.shape)[:, None], cap)
    inv = 1.0 / np.maximum(v, 1e-9)
    mean_inv = 0.5 * (inv[:, 1:] + inv[:, :-1]).mean(axis=1)  # the trapezoidal rule
    out = 1.0 / mean_inv
    return out if np.ndim(start_bits) or np.ndim(target_bits) else out[0]


def force_samples(dist, period_s: float, n_max: float) -> np.ndarray:
    """The external force series (Disturbances.force_time_s/force_n) at the controller
    periods k T, k = 0.. (linear interpolation, zero outside), up to the series' end."""
    t = np.asarray(dist.force_time_s, float)
    n = int(min(n_max, max(1.0, math.floor(t[-1] / period_s) + 2))) if t[-1] >= 0 else 1
    tk = np.arange(n) * period_s
    vals = np.interp(tk, t, np.asarray(dist.force_n, float))
    return np.where((tk < t[0]) | (tk > t[-1]), 0.0, vals)


def planning_top_speed(ctx: Context, base):
    """The model's top speed along the travel the loop plans below (None: no speed cap)."""
    tr = base.trajectory
    if tr is None or tr.speed_margin is None:
        return None
    from ...control.feedforward import FeedForwardSpec

    fx = base.effects
    ff = FeedForwardSpec.from_profile(ctx.profile, correction=fx.correction, gravity=fx.gravity,
                                      deadzone_compensation=fx.deadzone)  # fmt: skip
    return ff.top_speed_bits_s


def _template(ctx: Context, key: tuple) -> np.ndarray:
    """The columns one configuration (controller, trajectory, plant, effects, plant step, gust
    period) fixes, with the profile's plant parameters; cached per profile context."""
    hit = ctx.templates.get(key)
    if hit is not None:
        return hit
    controller, tr, plant, fx, plant_dt_s, gust_period_s, shaper = key
    p, T = ctx.p, ctx.T
    F = np.zeros((1, NP))
    for name, v in kernel_columns(controller, T, ctx.scale).items():
        set_column(F, name, v)
    for name, v in ctx.pose.items():
        set_column(F, name, v)
    n_sub = n_substeps(plant, plant_dt_s, T)
    h = T / n_sub
    cols = {
        "period_s": T,
        "plant_dt_s": h,
        "n_sub": n_sub,
        "plant": PLANT_CODES[plant],
        "trajectory": trajectory_code(tr),
        "bits_per_m": p.bits_per_m,
        "adc_max_bits": p.adc_max_bits,
        "x_lo_m": p.stroke_min_m,
        "x_hi_m": p.stroke_max_m,
        "u_max_bits": p.u_max_bits,
        "i_lim_bits": p.current_max_a / p.amps_per_bit,
        "amps_per_bit": p.amps_per_bit,
        "noise_seed": float(fx.noise_seed),
        "th_decay": math.exp(-T / p.thermal_time_constant_s),
        "th_gain": -p.thermal_resistance_c_per_w * p.ohm
        * math.expm1(-T / p.thermal_time_constant_s),  # fmt: skip
        "saturation": fx.saturation,
        "current_limit": fx.current_limit,
        "integer_pwm": fx.integer_pwm,
        "integer_bits": fx.integer_bits,
        "delay": fx.delay,
        "gravity": GRAVITY_CODES[fx.gravity],
        "stall_stop_s": math.nan if fx.stall_stop_s is None else fx.stall_stop_s,
        "xm0_m": p.lumped_mass_stroke_m,
        "gust_period_s": gust_period_s,
        **ctx.wind,
        "arm_mode": float(moment_arm(ctx, fx) == "thesis-eq-3.18"),
        "holding_n": ctx.profile.dynamics.holding_force_n,
        "band_pct": 2.0,
        "rise_lo": 0.1,
        "rise_hi": 0.9,
        "residual_window_s": 2.0,
    }
    if tr is not None:
        cols |= {"vmax_bits_s": tr.vmax_bits_s, "accel_bits_s2": tr.accel_bits_s2,
                 "decel_bits_s2": tr.decel}  # fmt: skip
    wn = p.feedhorn_wn_rad_s
    for tag, zeta in (("m", p.feedhorn_zeta_motion), ("r", p.feedhorn_zeta)):
        for i, v in enumerate(oscillator_transition(wn, zeta, h)):
            cols[f"phi_{tag}{i}"] = v
    cols["wn2"] = wn * wn
    cols |= beyond_columns(ctx, controller, tr, fx, shaper)
    for name, v in cols.items():
        set_column(F, name, v)
    param_columns(ctx, F, fx, plant, {k: np.full(1, v) for k, v in ctx.nominal.items()})
    out = F[0].copy()
    if len(ctx.templates) > 256:
        ctx.templates.clear()
    ctx.templates[key] = out
    return out


def pack_scenarios(
    scenarios: Sequence[Scenario],
    profile: Profile | None = None,
    params: Sequence[Mapping[str, float] | None] | None = None,
) -> BatchTable:
    """Pack a list of scenarios (each may differ in every field); ``params[i]`` replaces
    :data:`PARAM_FIELDS` for scenario ``i`` (None or absent: the scenario's own
    ``plant_params``)."""
    ctx = context_for(profile)
    n = len(scenarios)
    if params is not None and len(params) != n:
        raise ConfigError(f"params must have one entry per scenario ({n}), got {len(params)}")
    params = [
        (params[i] if params is not None else None) or dict(sc.plant_params)
        for i, sc in enumerate(scenarios)
    ]
    F = np.zeros((n, NP))
    # scenarios that differ only in the move, loads, wind and plant parameters pack together
    groups: dict[tuple, list[int]] = {}
    for i, sc in enumerate(scenarios):
        sc.check_range(ctx.linkage)
        prm = params[i]
        unknown = set(prm) - set(PARAM_FIELDS)
        if unknown:
            raise ConfigError(
                f"unknown plant parameter(s) {', '.join(sorted(unknown))}; "
                f"valid: {', '.join(PARAM_FIELDS)}"
            )
        d = sc.disturbances
        key = (sc.controller, sc.trajectory, sc.plant, sc.effects, sc.plant_dt_s,
               d.gust_period_s, (d.force_time_s, d.force_n) if d.force_n else None,
               sc.shaper, d.gust_model)  # fmt: skip
        groups.setdefault(key, []).append(i)
    buffers, offset = [np.zeros(1)], 1
    for idx in groups.values():
        scs = [scenarios[i] for i in idx]
        cols: dict[str, list] = {}
        given = [params[i] for i in idx]
        for name in {k for g in given for k in g}:
            cols[name] = [float(g.get(name, ctx.nominal[name])) for g in given]
        t = pack_columns(
            scs[0],
            len(idx),
            profile=ctx.profile if profile is not None else None,
            start_bits=[s.start_bits for s in scs],
            target_bits=[s.target_bits for s in scs],
            duration_s=[s.duration_s for s in scs],
            load_kg=[s.disturbances.load_kg for s in scs],
            load_at=[s.disturbances.load_at for s in scs],
            wind_m_s=[s.disturbances.wind_m_s for s in scs],
            gust_m_s=[s.disturbances.gust_m_s for s in scs],
            onset_s=[s.disturbances.onset_s for s in scs],
            params=cols,
            check=False,
            gust_seed=[s.disturbances.gust_seed for s in scs],
        )
        if t.F[0, P.FEXT_LEN] > 0:
            t.F[:, P.FEXT_OFF] = offset
            buffers.append(t.fext)
            offset += t.fext.size
        F[idx] = t.F
    return BatchTable(F, np.concatenate(buffers))


__all__ = [
    "MAX_SAMPLES",
    "PARAM_FIELDS",
    "SUBSTEP_S",
    "BatchTable",
    "Context",
    "context_for",
    "force_samples",
    "metric_geometry",
    "planned_move_s",
    "n_substeps",
    "nominal_params",
    "pack_columns",
    "pack_scenarios",
    "profile_with",
]
