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

from dataclasses import asdict, dataclass

import numpy as np

from .._jit import njit
from ..errors import ConfigError, is_number
from .fixedpoint import coef_int, div_round, fixed_format, quantize_coefficient, to_grid

#: |G (C v_q + CA a_q + 100 dz q)| of the fixed point stays below this (the int64 headroom)
FF_HEADROOM = 2**62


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

    @classmethod
    def from_profile(cls, profile, *, gain: float = 1.0, correction: float | None = None, **kw):
        """The profile's identified model; ``correction`` None = the profile's loop correction."""
        act, fr = profile.actuator, profile.friction
        corr = profile.loop.correction if correction is None else correction
        return cls(
            gain=gain,
            c_bits_per_bit_s=act.model_gain_c * corr,
            a_per_s=act.model_pole_a_per_s,
            deadzone_up_bits=fr.deadzone_up_bits,
            deadzone_down_bits=fr.deadzone_down_bits,
            **kw,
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

    def step(self, v_bits_s: float, a_bits_s2: float) -> float:
        return float(feedforward_step(float(v_bits_s), float(a_bits_s2), *self._c, self._fx))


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
