"""The integer parameters of the generated firmware, derived from a profile and a loop.

The Python fixed-point blocks (``vsatctl.control``) are the definition: every coefficient here
is theirs, quantised by the same ``quantize_coefficient`` and multiplied by the scale, so the C
computes with exactly the numbers the simulator uses.  Units: counts (potentiometer BITS), q =
1/rate^2 of a count (the trajectory's exact step), speeds in 1/rate counts/s.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from ..control import ControllerSpec, TrajectorySpec
from ..control.coefficients import CtrlParams, coefficient_int
from ..control.feedforward import DZ_TABLE_N
from ..control.fixedpoint import ACC_GUARD_Q, INT64_HEADROOM  # the blocks' own guards
from ..control.fixedpoint import round_half_away as round_fw
from ..control.shaper import ShaperSpec
from ..errors import ConfigError
from ..kinematics import ElevationLinkage
from ..loop import ResolvedLoop, resolve_loop
from ..plant.effects import HardwareEffects
from ..profile import Profile

PRESCALERS = (1, 8, 64, 256, 1024)  # Timer3 clock select 1..5
SPI_DIVIDERS = {2: (0, 1), 4: (0, 0), 8: (1, 1), 16: (1, 0), 32: (2, 1), 64: (2, 0), 128: (3, 0)}


@dataclass(frozen=True)
class TrajParams:
    vmax: int  # Vmax x rate
    accel: int
    decel: int
    thesis_rule: bool

    def flat(self) -> list[int]:
        return [self.vmax, self.accel, self.decel, int(self.thesis_rule)]


def traj_params(spec: TrajectorySpec, rate_hz: int) -> TrajParams:
    """The integer trapezoid; the firmware needs whole counts/s and counts/s^2."""
    vals = {"vmax_bits_s": spec.vmax_bits_s, "accel_bits_s2": spec.accel_bits_s2}
    vals["decel_bits_s2"] = spec.decel
    for name, v in vals.items():
        if v != int(v):
            raise ConfigError(f"{name} must be a whole number of BITS for the firmware, got {v:g}")
    tp = TrajParams(
        int(spec.vmax_bits_s) * rate_hz,
        int(vals["accel_bits_s2"]),
        int(spec.decel),
        spec.stop_rule == "thesis",
    )
    if tp.vmax**2 * (tp.accel + tp.decel) >= INT64_HEADROOM:
        raise ConfigError("trajectory limits too large for the firmware's 64-bit arithmetic")
    return tp


@dataclass(frozen=True)
class SCurveParams:
    """The C ``vsat_scurve_params_t`` and the S-curve's generated constants: the simulator's own
    whole-unit limits (``control.scurve.fixed_limits``: 0.01 counts/s, rounded down) and the
    rationals of its velocity and acceleration outputs, reduced."""

    vmax_up: int  # 0.01 counts/s
    vmax_down: int
    at: int  # speed change per period, 0.01 counts/s
    n: int  # window, periods
    step: int  # position units (1e-4 count) a period per 0.01 counts/s: 100 / rate
    v_num: int  # velocity on the grid 1/q: dS v_num / v_den
    v_den: int
    a_num: int  # acceleration: ddS a_num / a_den
    a_den: int
    sum_bits: int  # 32 or 64: the type of the window sum
    source: dict = field(default_factory=dict)
    gov_lead_x100: int = 0  # the following-error governor: its lead limit, 0.01 count (0: off)
    gov_step: int = 0  # and its speed step, 0.01 counts/s a period
    #: the plan's speed cap per bit of the drive's headroom, (1 - margin) c x 100
    #: (control.feedforward.speed_caps; 0: off)
    cap_k: int = 0

    @property
    def vmax(self) -> int:
        return max(self.vmax_up, self.vmax_down)

    def flat(self) -> list[int]:
        return [self.vmax_up, self.vmax_down, self.at, self.gov_lead_x100, self.gov_step,
                self.cap_k]


def scurve_params(spec: TrajectorySpec, rate_hz: int, dt_s: float, adc_bits: int) -> SCurveParams:
    """The integer S-curve of ``spec`` (an S-curve :class:`TrajectorySpec`) at ``rate_hz``."""
    from ..control.scurve import P_UNITS, fixed_limits

    if 100 % rate_hz or (rate_hz * rate_hz) % 100:
        raise ConfigError(
            "the firmware's S-curve needs a control rate that divides 100 Hz and whose square is "
            f"a multiple of 100 (10, 20, 50 or 100 Hz), got {rate_hz} Hz"
        )
    sc = spec.scurve(fixed_point=True)
    n = sc.window(dt_s)
    vu, vd, at, rate = fixed_limits(sc.vmax_bits_s, sc.vmax_down, sc.accel_bits_s2, dt_s)
    vm = max(vu, vd)
    # every intermediate of the generator in 32 bits: G(v) = periods v + E(v) up to Vmax,
    # the closed form's b^2 + 4 w and k (k + b)
    g_max = (n + 1) * vm + vm * (vm // at + 1)
    q = rate * rate
    if (g_max >= 2**30 or (2 * n + 1) ** 2 + 8 * g_max // at >= 2**31
            or vm * (100 // rate) >= 2**31 or vm * q // 100 >= 2**31
            or at * rate * q // 100 >= 2**31):  # fmt: skip
        raise ConfigError(
            "S-curve limits too large for the firmware's 32-bit generator: lower vmax_bits_s "
            "or raise accel_bits_s2"
        )
    r2 = rate * rate
    units = int(P_UNITS)
    # the governor as control.scurve.governed_speeds quantises it: a whole 0.01 count of lead,
    # its speed step rounded down to 0.01 count/s
    gov_lead = gov_step = 0
    if sc.governor_bits is not None:
        gov_lead = int(round_fw(sc.governor_bits * 100.0))
        gov_step = int(math.floor(sc.governor_decel_bits_s2 * dt_s * 100.0 + 1e-9))
    gv, ga = math.gcd(rate * r2, units * n), math.gcd(r2 * r2, units * n)
    pos_max = (2**adc_bits) * units
    return SCurveParams(
        vmax_up=vu, vmax_down=vd, at=at, n=n, step=100 // rate,
        v_num=rate * r2 // gv, v_den=units * n // gv, a_num=r2 * r2 // ga, a_den=units * n // ga,
        sum_bits=32 if n * pos_max < 2**31 else 64,
        source={"vmax": sc.vmax_bits_s, "vmax_down": sc.vmax_down, "accel": sc.accel_bits_s2,
                "jerk": sc.jerk_bits_s3, "governor": sc.governor_bits,
                "governor_decel": sc.governor_decel_bits_s2},
        gov_lead_x100=gov_lead, gov_step=gov_step,
    )  # fmt: skip


@dataclass(frozen=True)
class BeyondParams:
    """The C ``vsat_ff_params_t`` and ``vsat_aw_params_t``: the feed-forward through the
    profile's identified model and the anti-windup of the accumulated error."""

    ff_gain: int = 0  # K x scale (0: off)
    ff_inv_c: int = 0  # 1/c x scale
    ff_inv_ca: int = 0  # 1/(c a) x scale
    ff_dz_up: int = 0
    ff_dz_down: int = 0
    aw_mode: int = 0  # control.antiwindup code; 0 here also for clamp-sum (the PI's limit)
    aw_limit_q: int = ACC_GUARD_Q
    aw_kt_ki: int = 0  # Kt/Ki x scale
    #: the dead zone along the travel (control.feedforward.deadzone_at), whole bits; empty:
    #: the constants ff_dz_up / ff_dz_down everywhere
    ff_dz_up_table: tuple[int, ...] = ()
    ff_dz_down_table: tuple[int, ...] = ()
    source: dict = field(default_factory=dict)

    def flat(self) -> list[int]:
        """As sil_shim.c's beyond_params_from reads it: the feed-forward, the anti-windup,
        then the table flag and the two tables (zeros without one)."""
        n = DZ_TABLE_N
        up = list(self.ff_dz_up_table) or [0] * n
        down = list(self.ff_dz_down_table) or [0] * n
        return [self.ff_gain, self.ff_inv_c, self.ff_inv_ca, self.ff_dz_up, self.ff_dz_down,
                self.aw_mode, self.aw_limit_q, self.aw_kt_ki,
                1 if self.ff_dz_up_table else 0, *up, *down]  # fmt: skip


def beyond_params(profile: Profile, fx: HardwareEffects, spec: ControllerSpec,
                  traj: TrajectorySpec | None, dt_s: float, scale: int,
                  q: int) -> BeyondParams:  # fmt: skip
    """The integer feed-forward and anti-windup of ``spec``: the simulator's own coefficients
    (``FeedForwardSpec.coefficients``, ``AntiWindupSpec.parameters`` in fixed point), with the
    correction gain and dead-zone compensation of the loop's effects ``fx``."""
    from ..control.antiwindup import AntiWindupSpec
    from ..control.feedforward import FeedForwardSpec

    kw: dict = {"source": {}}
    capped = traj is not None and traj.shape == "scurve" and traj.speed_margin is not None
    if spec.feedforward or capped:  # the S-curve's speed cap reads the dead-zone table too
        ff = FeedForwardSpec.from_profile(
            profile, gain=spec.feedforward, correction=fx.correction, gravity=fx.gravity,
            deadzone_compensation=fx.deadzone, fixed_point=True,
        )  # fmt: skip
        if traj is not None and spec.feedforward:
            ff.check_headroom(traj.vmax_bits_s, max(traj.accel_bits_s2, traj.decel), dt_s, scale)
        inv_c, inv_ca, up, down, g = ff.coefficients(scale)
        kw |= {
            "ff_gain": coefficient_int(g, scale),
            "ff_inv_c": coefficient_int(inv_c, scale),
            "ff_inv_ca": coefficient_int(inv_ca, scale),
            "ff_dz_up": int(up),
            "ff_dz_down": int(down),
        }
        tabs = ff.tables()
        if tabs is not None:
            kw["ff_dz_up_table"] = tuple(int(v) for v in tabs[0])
            kw["ff_dz_down_table"] = tuple(int(v) for v in tabs[1])
        kw["source"]["feed-forward"] = (
            f"K = {spec.feedforward:g}, c = {ff.c_bits_per_bit_s:g} (model c x correction "
            f"{fx.correction:g}), a = {ff.a_per_s:g} 1/s, dead zone "
            + (f"+{up:g}/{down:g}" if fx.deadzone else "off")
            + (" at its measured position; along the travel from the profile's friction band "
               "and the gravity through the linkage" if tabs is not None and fx.deadzone else "")
        )  # fmt: skip
    if spec.anti_windup in ("conditional", "back-calculation"):
        mode, limit, kt_ki = AntiWindupSpec(spec.anti_windup, kt_per_s=spec.kt).parameters(
            spec.kp, spec.ki, dt_s, profile.limits.u_max_bits, fixed_point=True, scale=scale
        )
        lim_q = ACC_GUARD_Q if (math.isinf(limit) or limit * q >= ACC_GUARD_Q) else int(limit) * q
        kw |= {"aw_mode": mode, "aw_limit_q": lim_q, "aw_kt_ki": coefficient_int(kt_ki, scale)}
        kw["source"]["anti-windup"] = (
            f"{spec.anti_windup}, |x| <= u_max / (Ki T) = {limit:g} counts"
            + (f", Kt/Ki = {kt_ki:g} s" if mode == 3 else "")
        )
    return BeyondParams(**kw)


@dataclass(frozen=True)
class FirmwareLoop:
    """Everything the generated firmware needs, in integers, with the sources beside."""

    profile: Profile
    loop: ResolvedLoop  # the loop it runs (its coefficients are ``ctrl``)
    controller: ControllerSpec
    trajectory: TrajectorySpec | None
    rate_hz: int
    scale: int
    q: int
    clock_hz: int
    adc_bits: int
    u_max: int
    limit_lo: int
    limit_hi: int
    limit_lo_deg: float
    limit_hi_deg: float
    stall_periods: int
    timer3_prescaler: int
    timer3_top: int
    spi_divider: int
    ctrl: CtrlParams
    traj: TrajParams | None
    beyond: BeyondParams = field(default_factory=BeyondParams)
    shaper: object = None  # the ShaperSpec of [loop] (fixed point), or None
    shaper_taps: tuple[int, ...] = ()  # delays n_i, periods
    shaper_amps: tuple[int, ...] = ()  # A_i x scale, summing to scale
    scurve: SCurveParams | None = None  # the S-curve of [loop] (then traj is None)

    @property
    def traj_kind(self) -> int:
        """The C ``has_traj``: 0 none, 1 trapezoid, 2 S-curve."""
        return 2 if self.scurve is not None else (1 if self.traj is not None else 0)

    @property
    def period_s(self) -> float:
        return 1.0 / self.rate_hz

    @property
    def cycles_per_period(self) -> int:
        return self.clock_hz // self.rate_hz


def firmware_loop(profile: Profile, loop: ResolvedLoop | None = None) -> FirmwareLoop:
    """The integer firmware of ``loop`` (default: the profile's resolved ``[loop]``,
    :func:`vsatctl.loop.resolve_loop`) on ``profile``'s board: every key of the loop reaches
    the C through it (the controller, in fixed point; the trajectory and its stop rule; the
    shaper; the feed-forward's correction and dead zone; the stall stop)."""
    loop = resolve_loop(profile) if loop is None else loop
    spec, traj = loop.controller, loop.trajectory
    c = profile.controller
    if (loop.period_s, loop.scale) != (c.period_s, c.fixed_point_scale):
        raise ConfigError(
            f"the loop's period {loop.period_s:g} s and scale x{loop.scale} are not the "
            f"profile's ({c.period_s:g} s, x{c.fixed_point_scale}): resolve it from this profile"
        )
    if c.mcu.lower() != "atmega64":
        raise ConfigError(
            f"[controller] mcu = {c.mcu!r}: the generated firmware is for the ATmega64 only "
            '(avr-gcc -mmcu=atmega64); set mcu = "ATmega64"'
        )
    rate = round(1.0 / c.period_s)
    if abs(rate * c.period_s - 1.0) > 1e-9 or not 1 <= rate <= 500:
        raise ConfigError(
            f"the firmware needs a whole control rate of 1..500 Hz, got period {c.period_s:g} s"
        )
    clock = int(c.clock_hz)
    if clock != c.clock_hz or not 1e6 <= clock <= 20e6:
        raise ConfigError(
            f"clock_hz must be a whole 1..20 MHz for the ATmega64, got {c.clock_hz:g}"
        )
    timer = [(ps, clock // (ps * rate)) for ps in PRESCALERS if clock % (ps * rate) == 0]
    timer = [(ps, n) for ps, n in timer if n <= 65536]
    if not timer:
        raise ConfigError(f"no Timer3 prescaler gives exactly {rate} Hz from {clock} Hz")
    spi_hz = profile.firmware.sensor_spi_clock_hz
    spi = [d for d in sorted(SPI_DIVIDERS) if clock / d <= spi_hz]
    if not spi:
        raise ConfigError(f"sensor_spi_clock_hz {spi_hz:g} is below F_CPU/128")
    if profile.sensor.adc_resolution_bits > 15:
        raise ConfigError("the firmware reads the sensor in one 16-bit frame: at most 15 bits")
    lk = ElevationLinkage(profile)
    lo_b, hi_b = (s * lk.units.bits_per_m for s in lk.operating_stroke_range_m)
    lo, hi = math.ceil(lo_b - 1e-9), math.floor(hi_b + 1e-9)
    q = rate * rate
    if (2**profile.sensor.adc_resolution_bits) * q >= 2**31:
        raise ConfigError(
            f"a {rate} Hz control rate puts the sensor range beyond the firmware's 32-bit "
            "positions (1/rate^2 of a count); use a rate of at most 500 Hz with a 13-bit sensor"
        )
    stall_s = loop.effects.stall_stop_s or 0.0
    stall = math.ceil(stall_s * rate - 1e-9) if stall_s > 0 else 0
    if stall > 65535:
        raise ConfigError(f"stall_stop_s must be below {65535 / rate:g} s at {rate} Hz")
    fspec = ControllerSpec(**{**spec.to_dict(), "fixed_point": True})
    shaper, taps, amps = _shaper(loop.shaper, c.period_s, c.fixed_point_scale, q)
    if shaper is not None and fspec.feedforward and traj is not None:
        _check_shaped_reference(traj, rate, c.fixed_point_scale, q)
    return FirmwareLoop(
        profile=profile,
        loop=loop,
        controller=fspec,
        trajectory=traj,
        rate_hz=rate,
        scale=c.fixed_point_scale,
        q=q,
        clock_hz=clock,
        adc_bits=profile.sensor.adc_resolution_bits,
        u_max=int(profile.limits.u_max_bits),
        limit_lo=lo,
        limit_hi=hi,
        limit_lo_deg=float(lk.operating_range_deg[0]),
        limit_hi_deg=float(lk.operating_range_deg[1]),
        stall_periods=stall,
        timer3_prescaler=timer[0][0],
        timer3_top=timer[0][1] - 1,
        spi_divider=spi[0],
        ctrl=loop.coefficients,
        traj=None if traj is None or traj.shape == "scurve" else traj_params(traj, rate),
        scurve=(_speed_capped(scurve_params(traj, rate, c.period_s,
                                            profile.sensor.adc_resolution_bits),
                              profile, loop.effects, traj)
                if traj is not None and traj.shape == "scurve" else None),  # fmt: skip
        beyond=beyond_params(profile, loop.effects, fspec, traj, c.period_s, c.fixed_point_scale,
                             q),  # fmt: skip
        shaper=shaper,
        shaper_taps=taps,
        shaper_amps=amps,
    )


def _speed_capped(sc: SCurveParams, profile: Profile, fx: HardwareEffects,
                  traj: TrajectorySpec) -> SCurveParams:  # fmt: skip
    """The S-curve's speed cap along the travel (``speed_margin``): k = (1 - margin) c x 100,
    c the identified model's gain times the correction, as the simulator computes it."""
    if traj.speed_margin is None:
        return sc
    from ..control.feedforward import speed_cap_coefficient

    c = profile.actuator.model_gain_c * fx.correction
    k = speed_cap_coefficient(c, traj.speed_margin, True)
    src = {**sc.source, "speed_margin": traj.speed_margin, "cap_c": c}
    return dataclasses.replace(sc, cap_k=int(round(k * 100.0)), source=src)


def _check_shaped_reference(traj: TrajectorySpec, rate: int, scale: int, q: int) -> None:
    """The shaped velocity and acceleration are summed in 32 bits (the amplitudes x scale sum to
    scale): scale x the largest |v| and |a| of the trajectory, in q, must stay below 2^31."""
    v = max(traj.vmax_bits_s, traj.vmax_down_bits_s or 0.0)
    a = max(traj.accel_bits_s2, traj.decel)
    if scale * v * q >= 2**31 or scale * a * q >= 2**31:
        raise ConfigError(
            "trajectory limits too large for the firmware's 32-bit shaped feed-forward "
            f"(x{scale} x {v:g} BITS/s or {a:g} BITS/s^2 in 1/{q} BIT >= 2^31): lower them"
        )


#: the shaper's history in RAM: at most this many periods (int32 each; three histories with
#: the feed-forward: position, velocity, acceleration)
SHAPER_MAX_HISTORY = 128


def _shaper(sp: ShaperSpec | None, dt_s: float, scale: int, q: int):
    """The loop's shaper's integer taps (the simulator's ``ShaperSpec.discrete`` in fixed
    point): (spec, delays, amplitudes x scale), or (None, (), ())."""
    if sp is None:
        return None, (), ()
    sp = dataclasses.replace(sp, fixed_point=True)
    taps, amps = sp.discrete(dt_s)
    if q % scale:
        raise ConfigError(
            f"the firmware's shaper needs 1/rate^2 to divide 1/{scale}: a control rate that "
            f"is a multiple of 10 Hz, got {round(1 / dt_s)} Hz"
        )
    if taps[-1] + 1 > SHAPER_MAX_HISTORY:
        raise ConfigError(
            f"shaper {sp.kind} at {sp.freq_hz:g} Hz needs {int(taps[-1]) + 1} periods of "
            f"history, more than the firmware's {SHAPER_MAX_HISTORY}; raise shaper_freq_hz"
        )
    ints = tuple(int(round(a * scale)) for a in amps.tolist())
    return sp, tuple(int(t) for t in taps.tolist()), ints
