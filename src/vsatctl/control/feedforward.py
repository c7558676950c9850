"""Trajectory feed-forward through the identified actuator model (issue 14, item 1).

The actuator model BITS(s)/bits(s) = c a / (s (s + a)) (SPEC 5.1) inverted along the desired
trajectory gives the drive that makes the model follow it exactly:

    u_ff = K [ v_d / c + a_d / (c a) + d(v_d) ],

with v_d [BITS/s], a_d [BITS/s^2] the trajectory's velocity and acceleration, c the model gain
times the simulation's correction gain (what the plant is driven with), and d(v_d) the
dead-zone (static-friction) compensation in the direction of motion: +deadzone_up while the
trajectory moves up, deadzone_down (negative) while it moves down, 0 at rest (so a held
antenna gets no push from it).  At rest before a move the direction is that of the
acceleration.  K = 0 turns the block off (u_ff = 0 exactly); K = 1 is the model inverse.

In the loop u = C(e) + u_ff is formed *before* the saturation (the anti-windup block sees the
sum), with v_d, a_d of the same period as the reference that forms e.

Fixed point (firmware x100): 1/c, 1/(c a) and K are quantised to 0.01 (integers C, CA, G x100),
the dead zone is a whole number of bits, v_d and a_d lie on the grid q = 1/rate^2 (the
trajectory's exact values), and u_ff is the exact integer quotient
G (C v_q + CA a_q + 100 dz q) / (100 100 q) rounded half away from zero -- the firmware's integer
arithmetic, no binary floating point (control.fixedpoint).  Bound against the
float form (each coefficient off by <= 0.005, one rounding):
|u_fp - u_float| <= 0.5 + (|K| + 0.005) 0.005 (|v_d| + |a_d|) + 0.005 |u_float / K| — see
:func:`fixed_point_bound`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from .._jit import njit
from ..errors import ConfigError, is_number
from .fixedpoint import coef_int, div_round, fixed_format, quantize_coefficient, to_grid

#: |G (C v_q + CA a_q + 100 dz q)| of the fixed point stays below this (the int64 headroom)
FF_HEADROOM = 2**62

#: the dead-zone table's breakpoints: every DZ_STEP_BITS counts from 0 to DZ_STEP_BITS x
#: (DZ_TABLE_N - 1) = 8192, the whole 13-bit reading (a power of two: the firmware's index is
#: a shift)
DZ_STEP_BITS = 256
DZ_TABLE_N = 33


@njit(cache=True)
def deadzone_at(position_bits: float, table, fx) -> float:
    """The dead zone [bits] at a reference position, linear between the table's breakpoints
    (every :data:`DZ_STEP_BITS` counts; outside 0..8192 the end values).  Fixed point
    (``fx[0]`` != 0): the position's whole count (floor) and the table's whole bits, the
    interpolation rounded to whole bits half away from zero -- the firmware's integers."""
    top = DZ_STEP_BITS * (DZ_TABLE_N - 1)
    r = min(max(position_bits, 0.0), float(top))
    if fx[0] != 0.0:
        rb = int(math.floor(r))
        i = min(rb // DZ_STEP_BITS, DZ_TABLE_N - 2)
        lo = int(table[i])
        return float(lo + div_round((int(table[i + 1]) - lo) * (rb - i * DZ_STEP_BITS),
                                    DZ_STEP_BITS))  # fmt: skip
    i = min(int(r // DZ_STEP_BITS), DZ_TABLE_N - 2)
    return table[i] + (table[i + 1] - table[i]) * (r - i * DZ_STEP_BITS) / DZ_STEP_BITS


def speed_cap_coefficient(c_bits_per_bit_s: float, margin: float, fixed_point: bool) -> float:
    """k = (1 - margin) c [BITS/s per bit of the drive's headroom] of :func:`speed_caps`; in
    fixed point rounded down to 0.01 (the firmware's integer k x 100)."""
    k = (1.0 - margin) * c_bits_per_bit_s
    return math.floor(k * 100.0 + 1e-9) / 100.0 if fixed_point else k


@njit(cache=True)
def speed_caps(k: float, u_max: float, dz_up: float, dz_down: float, low: float, fx):
    """The plan's speed caps (up, down) [BITS/s] at a position whose dead zone is ``dz_up`` /
    ``dz_down`` (<= 0): k (u_max - dz_up) and k (u_max + dz_down) -- the identified model's
    steady speed at full drive there, times 1 - margin (k from :func:`speed_cap_coefficient`)
    -- never below ``low`` (the S-curve's A T, so a move always finishes).  Fixed point: the
    integers k x 100 (u_max - dz) in 0.01 BITS/s, the S-curve's own speed units."""
    head_up = max(u_max - dz_up, 0.0)
    head_down = max(u_max + dz_down, 0.0)
    if fx[0] != 0.0:
        k100 = math.floor(k * 100.0 + 0.5)
        return max(k100 * head_up / 100.0, low), max(k100 * head_down / 100.0, low)
    return max(k * head_up, low), max(k * head_down, low)


@njit(cache=True)
def feedforward_step(
    v_bits_s: float,
    a_bits_s2: float,
    inv_c: float,
    inv_ca: float,
    deadzone_up_bits: float,
    deadzone_down_bits: float,
    gain: float,
    fx,
) -> float:
    """u_ff [bits] of one period.  Stateless.  Coefficients come precomputed (and quantised in
    fixed point) from :meth:`FeedForwardSpec.coefficients`; ``fx`` the fixed-point format
    (:func:`.fixedpoint.fixed_format`, scale 0: floating point)."""
    if gain == 0.0:
        return 0.0
    if v_bits_s > 0.0:
        dz = deadzone_up_bits
    elif v_bits_s < 0.0:
        dz = deadzone_down_bits
    elif a_bits_s2 > 0.0:
        dz = deadzone_up_bits
    elif a_bits_s2 < 0.0:
        dz = deadzone_down_bits
    else:
        dz = 0.0
    if fx[0] == 0.0:
        return gain * (inv_c * v_bits_s + inv_ca * a_bits_s2 + dz)
    sc = int(fx[0])
    q = int(fx[1] * fx[1])
    num = (
        coef_int(inv_c, fx[0]) * to_grid(v_bits_s, q)
        + coef_int(inv_ca, fx[0]) * to_grid(a_bits_s2, q)
        + int(dz) * sc * q
    )
    return float(div_round(coef_int(gain, fx[0]) * num, sc * sc * q))


@dataclass(frozen=True)
class FeedForwardSpec:
    """Feed-forward gain K (0 = off) and the model it inverts (c already times the correction
    gain, a, dead zone up/down in bits, down negative as in the profile)."""

    gain: float = 1.0
    c_bits_per_bit_s: float = 2.25  # SF1200: c 1.5 x correction 1.5
    a_per_s: float = 20.0
    deadzone_up_bits: float = 30.0
    deadzone_down_bits: float = -15.0
    deadzone_compensation: bool = True
    fixed_point: bool = False
    #: the dead zone along the travel (:data:`DZ_TABLE_N` values at every
    #: :data:`DZ_STEP_BITS` counts), up and down; None: the constants above everywhere
    deadzone_up_table_bits: tuple[float, ...] | None = None
    deadzone_down_table_bits: tuple[float, ...] | None = None

    def __post_init__(self):
        if not (is_number(self.gain) and 0 <= self.gain <= 10):
            raise ConfigError(f"feedforward gain must be within 0..10 (0 = off), got {self.gain!r}")
        for name in ("c_bits_per_bit_s", "a_per_s"):
            v = getattr(self, name)
            if not (is_number(v) and 0 < v <= 1e6):
                raise ConfigError(f"{name} must be within 0..1e6 (exclusive of 0), got {v!r}")
        if not (is_number(self.deadzone_up_bits) and 0 <= self.deadzone_up_bits <= 255):
            raise ConfigError(
                f"deadzone_up_bits must be within 0..255, got {self.deadzone_up_bits!r}"
            )
        if not (is_number(self.deadzone_down_bits) and -255 <= self.deadzone_down_bits <= 0):
            raise ConfigError(
                f"deadzone_down_bits must be within -255..0, got {self.deadzone_down_bits!r}"
            )
        tabs = (self.deadzone_up_table_bits, self.deadzone_down_table_bits)
        if (tabs[0] is None) != (tabs[1] is None):
            raise ConfigError("give both dead-zone tables (up and down) or neither")
        for name, tab, lo, hi in (("up", tabs[0], 0, 255), ("down", tabs[1], -255, 0)):
            if tab is None:
                continue
            vals = tuple(tab)
            if len(vals) != DZ_TABLE_N or not all(is_number(v) and lo <= v <= hi for v in vals):
                raise ConfigError(
                    f"the dead-zone table {name} must hold {DZ_TABLE_N} values within "
                    f"{lo}..{hi} bits, got {vals!r}"
                )
            object.__setattr__(self, f"deadzone_{name}_table_bits", tuple(float(v) for v in vals))

    @classmethod
    def from_profile(
        cls,
        profile,
        *,
        gain: float = 1.0,
        correction: float | None = None,
        gravity: str | None = None,
        **kw,
    ):
        """The profile's identified model; ``correction`` None = the profile's loop correction.

        ``gravity`` "linkage" (HardwareEffects.gravity): the dead zone along the travel, the
        breakaway drive of the profile's friction band under the gravity through the linkage
        at each breakpoint (:meth:`~vsatctl.plant.friction.JackFriction.deadzone_bits`: the
        measured dead zone at its position, the self-locking screw's rule where gravity aids
        the motion) -- the gravity feed-forward and the position-dependent dead-zone
        compensation in one table.  Other modes: the measured constants (gravity is then the
        same everywhere, so the measured dead zone holds everywhere)."""
        act, fr = profile.actuator, profile.friction
        corr = profile.loop.correction if correction is None else correction
        if gravity == "linkage":
            kw.setdefault("deadzone_up_table_bits", None)
            if kw["deadzone_up_table_bits"] is None:
                kw["deadzone_up_table_bits"], kw["deadzone_down_table_bits"] = deadzone_tables(
                    profile, corr
                )
        return cls(
            gain=gain,
            c_bits_per_bit_s=act.model_gain_c * corr,
            a_per_s=act.model_pole_a_per_s,
            deadzone_up_bits=fr.deadzone_up_bits,
            deadzone_down_bits=fr.deadzone_down_bits,
            **kw,
        )

    def tables(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(up, down) as :func:`deadzone_at` takes them (whole bits in fixed point; zeros
        without dead-zone compensation), or None: the constants of :meth:`coefficients`."""
        if self.deadzone_up_table_bits is None:
            return None
        up = np.asarray(self.deadzone_up_table_bits, float)
        down = np.asarray(self.deadzone_down_table_bits, float)
        if not self.deadzone_compensation:
            return np.zeros(DZ_TABLE_N), np.zeros(DZ_TABLE_N)
        if self.fixed_point:
            up, down = np.round(up), np.round(down)
        return up, down

    def deadzone_bits_at(self, position_bits: float) -> tuple[float, float]:
        """(up, down) [bits] the feed-forward compensates at a reference position."""
        tabs = self.tables()
        if tabs is None:
            c = self.coefficients()
            return c[2], c[3]
        fx = fixed_format(100 if self.fixed_point else 0, 0.01)
        return (
            float(deadzone_at(float(position_bits), tabs[0], fx)),
            float(deadzone_at(float(position_bits), tabs[1], fx)),
        )

    def coefficients(self, scale: int = 100) -> tuple[float, float, float, float, float]:
        """(inv_c, inv_ca, dz_up, dz_down, gain) as :func:`feedforward_step` takes them."""
        inv_c, inv_ca = 1.0 / self.c_bits_per_bit_s, 1.0 / (self.c_bits_per_bit_s * self.a_per_s)
        up, down = (
            (self.deadzone_up_bits, self.deadzone_down_bits)
            if self.deadzone_compensation
            else (0.0, 0.0)
        )
        g = self.gain
        if self.fixed_point:
            inv_c, inv_ca, g = (quantize_coefficient(x, scale) for x in (inv_c, inv_ca, g))
            up, down = float(round(up)), float(round(down))
        return inv_c, inv_ca, up, down, g

    def top_speed_bits_s(self, position_bits, u_max_bits: float = 255.0):
        """(up, down) [BITS/s, down < 0]: the identified model's steady speed at full drive,
        c (u_max - |dead zone|), at reference positions (vectorised; the float form's linear
        interpolation of the table) -- what a trajectory may ask of the actuator there
        (issue 24: plan below it, with a margin)."""
        pos = np.asarray(position_bits, float)
        tabs = self.tables()
        if tabs is None:
            c = self.coefficients()
            dz_up, dz_down = np.full(pos.shape, c[2]), np.full(pos.shape, c[3])
        else:
            grid = np.arange(DZ_TABLE_N) * float(DZ_STEP_BITS)
            dz_up, dz_down = (np.interp(pos, grid, t) for t in tabs)
        c = self.c_bits_per_bit_s
        up = c * np.maximum(u_max_bits - dz_up, 0.0)
        down = -c * np.maximum(u_max_bits + dz_down, 0.0)
        return (float(up), float(down)) if pos.ndim == 0 else (up, down)

    def check_headroom(
        self, vmax_bits_s: float, amax_bits_s2: float, dt_s: float, scale: int = 100
    ) -> None:
        """Refuse a fixed-point feed-forward whose integer products could overflow int64 for
        reference speeds within ``vmax_bits_s`` and accelerations within ``amax_bits_s2``."""
        rate = round(1.0 / dt_s)
        q = rate * rate
        inv_c, inv_ca, up, down, g = FeedForwardSpec(
            **{**self.to_dict(), "fixed_point": True}
        ).coefficients(scale)
        c = [round(abs(x) * scale) for x in (inv_c, inv_ca, g)]
        worst = c[2] * (c[0] * (abs(vmax_bits_s) * q + 1) + c[1] * (abs(amax_bits_s2) * q + 1)
                        + 255 * scale * q)  # fmt: skip
        if worst >= FF_HEADROOM:
            raise ConfigError(
                f"feed-forward too large for the firmware's 64-bit fixed point (worst "
                f"intermediate {worst:.3g} >= 2^62); lower the gain or the trajectory limits"
            )

    def to_dict(self) -> dict:
        return asdict(self)


def deadzone_tables(profile, correction: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The dead zone up and down [bits] at the table's breakpoints (0, 256, ..., 8192 counts)
    under the gravity through the linkage, for the profile's friction band at ``correction``;
    breakpoints outside the mechanical stroke take its end's value."""
    from ..plant.friction import JackFriction

    jf = JackFriction.from_profile(profile, gravity="linkage", correction=correction)
    lo, hi = jf.dynamics.linkage.mechanical_stroke_range_m
    bpm = jf.dynamics.linkage.units.bits_per_m
    x = np.clip(np.arange(DZ_TABLE_N) * DZ_STEP_BITS / bpm, lo, hi)
    up, down = jf.deadzone_bits(x)
    # a breakaway beyond the whole drive is compensated by the whole drive (it saturates)
    up = np.clip(np.asarray(up, float), 0.0, 255.0)
    down = np.clip(np.asarray(down, float), -255.0, 0.0)
    return tuple(up.tolist()), tuple(down.tolist())


class FeedForward:
    """``reset()``, ``step(v_bits_s, a_bits_s2) -> u_ff_bits`` (stateless, the protocol kept)."""

    def __init__(self, spec: FeedForwardSpec, *, scale: int = 100, dt_s: float = 0.01):
        self.spec = spec
        self._c = spec.coefficients(scale)
        self._fx = fixed_format(scale if spec.fixed_point else 0, dt_s)

    def __repr__(self):
        s = self.spec
        return (
            f"<FeedForward K={s.gain:g} c={s.c_bits_per_bit_s:g} a={s.a_per_s:g} "
            f"dz=+{s.deadzone_up_bits:g}/{s.deadzone_down_bits:g}"
            f"{' fixed' if s.fixed_point else ''}>"
        )

    def reset(self) -> None:
        pass

    def step(self, v_bits_s: float, a_bits_s2: float, position_bits: float | None = None) -> float:
        """u_ff [bits]; ``position_bits`` (the reading) where the spec has a dead-zone table
        along the travel (required then: the table, not the constants, is the model)."""
        c = list(self._c)
        if self.spec.deadzone_up_table_bits is not None:
            if position_bits is None:
                raise ConfigError("this feed-forward has a dead-zone table: give position_bits")
            c[2], c[3] = self.spec.deadzone_bits_at(float(position_bits))
        return float(feedforward_step(float(v_bits_s), float(a_bits_s2), *c, self._fx))


def feedforward_bits(v_bits_s, a_bits_s2, spec: FeedForwardSpec, *, dt_s: float = 0.01):
    """Vectorised u_ff over arrays of desired velocity and acceleration (fixed point: on the
    grid of the control period ``dt_s``)."""
    v, a = np.broadcast_arrays(np.asarray(v_bits_s, float), np.asarray(a_bits_s2, float))
    c = spec.coefficients()
    fx = fixed_format(100 if spec.fixed_point else 0, dt_s)
    out = np.array(
        [
            feedforward_step(float(x), float(y), *c, fx)
            for x, y in zip(v.ravel(), a.ravel(), strict=True)
        ]
    )
    out = out.reshape(v.shape)
    return float(out) if out.ndim == 0 else out


def fixed_point_bound(v_bits_s, a_bits_s2, spec: FeedForwardSpec, *, dt_s: float = 0.01):
    """The stated bound on |u_fp - u_float| (see the module docstring), plus the placing of
    v_d, a_d that are off the grid on it (half a q each)."""
    v, a = np.abs(np.asarray(v_bits_s, float)), np.abs(np.asarray(a_bits_s2, float))
    float_spec = FeedForwardSpec(**{**spec.to_dict(), "fixed_point": False})
    u = np.abs(np.asarray(feedforward_bits(v_bits_s, a_bits_s2, float_spec), float))
    k = abs(spec.gain)
    base = u / k if k else 0.0 * u
    dz = max(
        abs(spec.deadzone_up_bits - round(spec.deadzone_up_bits)),
        abs(spec.deadzone_down_bits - round(spec.deadzone_down_bits)),
    )
    c = spec.c_bits_per_bit_s
    grid = (k + 0.005) * (1.0 / c + 1.0 / (c * spec.a_per_s) + 0.01) * 0.5 / round(1 / dt_s) ** 2
    return 0.5 + (k + 0.005) * (0.005 * (v + a) + dz) + 0.005 * base + grid + 1e-9
