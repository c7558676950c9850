"""Friction of the screw jack, consistent with gravity by construction (SPEC 5, issue 13).

The dead zone of the profile (+30 / -15 PWM bits) is a measurement *at a position*: a P loop
stalls where the drive no longer beats friction plus gravity, at about
``dynamics.deadzone_position_bits`` = 2100 BITS.  So the friction band of the actuator
(on the net force drive + gravity + loads, gravity removed) is

    friction_up   = deadzone_up_bits   * F_bit + G(x_dz)      (> 0)
    friction_down = deadzone_down_bits * F_bit + G(x_dz)      (< 0)

with F_bit the applied force per PWM bit (newtons per bit times the correction gain) and
G(x_dz) the gravity there in the chosen gravity mode (SF1200 Lagrange, correction 1.5:
G = -86.4 N, band +280.1 / -269.7 N: a nearly symmetric friction of about 22.5 bits, the
thesis's +30 / -15 asymmetry being gravity).  A stopped actuator breaks away when the net force
leaves the band, and a moving one feels the band's level as its kinetic friction, so the same
P-control test at x_dz reproduces +30 / -15; elsewhere the apparent dead zone is the band minus
the local gravity (:meth:`JackFriction.breakaway_forces_n`).

Self-locking (the default, an ACME screw jack): the load cannot drive the screw.  An external
force up to ``holding_force_n`` widens the band to include it in its own direction
(:func:`effective_band`): with no drive it holds, moving with it the screw's friction at least
cancels it, so only the motor moves the antenna.  ``back_drivable = true`` drops that rule.

Both rules are the kernel's own blocks, defined once in :mod:`vsatctl.plant.body`: the band
from the dead zone is :func:`~vsatctl.plant.body.deadzone_band` (sim/columns.py packs it per
row), the lock :func:`~vsatctl.plant.body.lock_band` (the step applies it each period).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._jit import njit
from ..errors import ConfigError, require_finite
from ..profile import Profile
from .body import deadzone_band, lock_band
from .lagrange import NonlinearDynamics
from .params import AxisParams


@njit(cache=True, nogil=True)
def effective_band(external_n, up_n, down_n, holding_n, self_locking):
    """The stiction band (up >= 0, down <= 0) [N] on the net force drive + external, given
    the (frozen) external force ``external_n``: the kernel's :func:`~.body.lock_band`.

    Back-drivable (or an external force beyond the holding force): the friction band itself.
    Self-locking: the band widens to include the external force, so the load alone never moves
    the jack, and a load aiding the motion is cancelled by the screw's friction."""
    up, down, _, _ = lock_band(external_n, up_n, down_n, 0.0, 0.0, holding_n, self_locking)
    return up, down


_effective_band = np.vectorize(effective_band, otypes=[float, float])


@njit(cache=True, nogil=True)
def stays_at_rest(drive_n, external_n, up_n, down_n, holding_n, self_locking):
    """Whether a stopped actuator stays stopped under ``drive_n`` and ``external_n``."""
    up, down = effective_band(external_n, up_n, down_n, holding_n, self_locking)
    net = drive_n + external_n
    return down <= net <= up


def deadzone_straddle_message(
    up_bits: float,
    down_bits: float,
    force_per_bit_n: float,
    gravity_n: float,
    position_bits: float,
    gravity_mode: str,
    correction: float,
    where: str,
) -> str:
    """Why the dead zone measured at ``position_bits`` cannot be the friction there (the
    gravity there exceeds it): ``where`` names the plant (a profile, a Monte-Carlo sample and
    its parameters), and the message the field to change and a value that would pass."""
    lift = -gravity_n / force_per_bit_n  # the drive [bits] that only holds the load there
    if up_bits <= lift:  # holding the load there takes more drive than the upward dead zone
        key, rel, fix = "deadzone_up_bits", "above", math.floor(lift) + 1
    else:  # the load pushes the jack down with less drive than the downward dead zone
        key, rel, fix = "deadzone_down_bits", "below", math.ceil(lift) - 1
    return (
        f"{where}: the dead zone {up_bits:g} / {down_bits:g} bits ({up_bits * force_per_bit_n:.1f}"
        f" / {down_bits * force_per_bit_n:.1f} N at {correction:g} x the force per bit) measured "
        f"at {position_bits:g} BITS does not straddle the gravity there ({gravity_n:.1f} N, "
        f"gravity {gravity_mode!r}, {lift:+.1f} bits of drive to hold it): the friction would be "
        f"negative; [friction] {key} must lie {rel} {lift:.1f} bits here (e.g. {fix}), or "
        "[dynamics] deadzone_position_bits name where it was measured, or the antenna's masses "
        "be lighter"
    )


@dataclass(frozen=True)
class JackFriction:
    """The jack's friction band and holding rule for one profile, one gravity mode and one
    correction gain.  Forces in newtons, positive = extending."""

    friction_up_n: float
    friction_down_n: float
    holding_force_n: float
    self_locking: bool
    force_per_bit_n: float
    deadzone_position_m: float
    gravity: str
    dynamics: NonlinearDynamics

    @classmethod
    def from_profile(
        cls,
        profile: Profile,
        *,
        gravity: str = "linkage",
        correction: float | None = None,
        back_drivable: bool | None = None,
        dynamics: NonlinearDynamics | None = None,
    ) -> JackFriction:
        """``gravity`` "linkage" | "constant" | "off" (HardwareEffects.gravity); ``correction``
        None takes the profile's ``loop.correction``; ``back_drivable`` None the profile's."""
        if gravity not in ("off", "constant", "linkage"):
            raise ConfigError(f"gravity must be off, constant or linkage; got {gravity!r}")
        corr = profile.loop.correction if correction is None else correction
        if not (isinstance(corr, int | float) and 0.1 <= corr <= 10):
            raise ConfigError(f"correction must be within 0.1..10, got {corr!r}")
        dyn = dynamics if dynamics is not None else NonlinearDynamics(profile)
        ax = AxisParams.from_profile(profile, dyn.linkage)
        f_bit = ax.newtons_per_bit * corr
        x_dz = profile.dynamics.deadzone_position_bits / ax.bits_per_m
        fr = profile.friction
        out = cls(
            0.0,
            0.0,
            profile.dynamics.holding_force_n,
            not (profile.dynamics.back_drivable if back_drivable is None else back_drivable),
            f_bit,
            x_dz,
            gravity,
            dyn,
        )
        g_dz = float(out.gravity_n(x_dz))
        up, down = deadzone_band(fr.deadzone_up_bits, fr.deadzone_down_bits, f_bit, g_dz)
        if not (up > 0 > down):
            raise ConfigError(
                deadzone_straddle_message(
                    fr.deadzone_up_bits, fr.deadzone_down_bits, f_bit, g_dz,
                    profile.dynamics.deadzone_position_bits, gravity, corr,
                    f"profile {profile.name}",
                )  # fmt: skip
            )
        object.__setattr__(out, "friction_up_n", up)
        object.__setattr__(out, "friction_down_n", down)
        return out

    def gravity_n(self, stroke_m):
        """Gravity on the actuator in this friction's gravity mode [N]."""
        if self.gravity == "linkage":
            return self.dynamics.gravity_force_n(stroke_m)
        s = self.dynamics.linkage.check_stroke(stroke_m, limits="mechanical")
        ax = self.dynamics.profile.actuator
        g = -ax.effective_mass_kg * ax.gravity_corr_m_s2 if self.gravity == "constant" else 0.0
        return float(g) if np.ndim(s) == 0 else np.full(np.shape(s), g)

    @property
    def band_n(self) -> tuple[float, float]:
        """(friction_up_n, friction_down_n): the band on the net force, gravity removed."""
        return self.friction_up_n, self.friction_down_n

    def kernel_params(self) -> tuple[float, float, float, bool]:
        """(up_n, down_n, holding_n, self_locking) for :func:`effective_band`."""
        return self.friction_up_n, self.friction_down_n, self.holding_force_n, self.self_locking

    def breakaway_forces_n(self, stroke_m):
        """Drive force [N] at which a stopped actuator starts (up > 0, down < 0) at a stroke,
        with only gravity acting: the band minus the local gravity (at the dead zone's
        position: the measured dead zone).  Self-locking under a load above the band: the
        motor needs (almost) nothing in the load's direction, the load nothing else."""
        g = np.asarray(self.gravity_n(stroke_m), float)
        up, down = self._band(g)
        return _out(up - g), _out(down - g)

    def deadzone_bits(self, stroke_m):
        """:meth:`breakaway_forces_n` in PWM bits (SF1200 at 2100 BITS: +30 / -15)."""
        up, down = self.breakaway_forces_n(stroke_m)
        return _out(np.asarray(up) / self.force_per_bit_n), _out(
            np.asarray(down) / self.force_per_bit_n
        )

    def _band(self, external):
        """:func:`effective_band` elementwise (arrays of the external force)."""
        return _effective_band(
            external, self.friction_up_n, self.friction_down_n, self.holding_force_n,
            self.self_locking,
        )  # fmt: skip

    def holds(self, static_force_n):
        """Whether the jack holds a static external force [N] with no drive.

        Self-locking: any force up to the holding force (and any within the friction band);
        back-drivable: only forces within the friction band."""
        f = require_finite("static_force_n", static_force_n)
        up, down = self._band(f)
        res = (f <= up) & (f >= down)
        return bool(res) if np.ndim(res) == 0 else res


def _out(x):
    return float(x) if np.ndim(x) == 0 else x


__all__ = ["JackFriction", "effective_band", "stays_at_rest"]
