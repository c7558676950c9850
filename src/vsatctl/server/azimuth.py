"""The ASSUMED azimuth axis of ``vsatctl serve`` (the source covers the elevation axis only).

:class:`AzimuthServo` is an ideal rate- and acceleration-limited servo: the position follows a
time-optimal trapezoidal velocity profile on degrees, within :class:`AzimuthSpec`'s limits
(the profile's ``[azimuth]`` table), never wrapping.  :class:`~.positioner.Positioner` steps
it once per controller period beside the simulated elevation loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ConfigError, OutOfRangeError
from ..profile import Azimuth, Profile

#: the ``[azimuth]`` defaults (those of the built-in profile), the one place they are written
_AZIMUTH = Azimuth()


@dataclass(frozen=True)
class AzimuthSpec:
    """Limits of the assumed azimuth servo [deg, deg/s, deg/s^2] (defaults: the profile's
    ``[azimuth]``)."""

    min_deg: float = _AZIMUTH.min_deg
    max_deg: float = _AZIMUTH.max_deg
    max_rate_deg_s: float = _AZIMUTH.max_rate_deg_s
    accel_deg_s2: float = _AZIMUTH.accel_deg_s2
    decel_deg_s2: float = _AZIMUTH.decel_deg_s2

    @classmethod
    def from_profile(cls, profile: Profile) -> AzimuthSpec:
        return cls(**profile.azimuth.model_dump())


class AzimuthServo:
    """ASSUMED azimuth axis: the position follows a time-optimal trapezoidal profile.

    Each period T the velocity moves towards the fastest speed from which braking at the
    deceleration D still stops on target (about ``sqrt(2 D |remaining|)``, capped at vmax),
    changing by at most A T while speeding up and D T while slowing down; the position
    advances by velocity x T and lands on target in the period that reaches it.  A new target
    mid-move keeps the current velocity (no jump); a reversal first decelerates.  The
    position never leaves ``min_deg..max_deg``.
    """

    def __init__(self, spec: AzimuthSpec, position_deg: float, dt_s: float):
        self.spec, self.dt_s = spec, float(dt_s)
        self.position_deg = self._clamp(float(position_deg))
        self.target_deg = self.position_deg
        self.velocity_deg_s = 0.0
        self.rate_scale = 1.0

    def __repr__(self) -> str:
        s = self.spec
        return (
            f"<AzimuthServo {s.min_deg:g}..{s.max_deg:g} deg vmax={s.max_rate_deg_s:g} deg/s "
            f"A={s.accel_deg_s2:g} D={s.decel_deg_s2:g} deg/s^2 at {self.position_deg:.3f}>"
        )

    def _clamp(self, v: float) -> float:
        return min(max(v, self.spec.min_deg), self.spec.max_deg)

    @property
    def moving(self) -> bool:
        return self.velocity_deg_s != 0.0 or self.position_deg != self.target_deg

    def command(self, target_deg: float, rate_scale: float = 1.0) -> None:
        s = self.spec
        if not (math.isfinite(target_deg) and s.min_deg <= target_deg <= s.max_deg):
            raise OutOfRangeError(
                f"azimuth_deg must be within {s.min_deg:g}..{s.max_deg:g} deg, got {target_deg!r}"
            )
        if not 0.0 < rate_scale <= 1.0:
            raise ConfigError(f"rate_scale must be within 0..1, got {rate_scale!r}")
        self.target_deg = float(target_deg)
        self.rate_scale = float(rate_scale)

    def stop(self) -> float:
        """Decelerate to rest at D; returns where it stops."""
        v, d = self.velocity_deg_s, self.spec.decel_deg_s2
        self.target_deg = self._clamp(self.position_deg + math.copysign(v * v / (2 * d), v))
        return self.target_deg

    def _stop_speed(self, distance: float) -> float:
        """The fastest velocity w for this period from which braking by D T per period
        (w, w - DT, w - 2DT, ... while positive) covers at most ``distance``."""
        t = self.dt_s
        dt = self.spec.decel_deg_s2 * t
        if distance <= 0.0:
            return 0.0
        # covering d = T ((k + 1) w - DT k (k + 1) / 2) with k = floor(w / DT)
        m = math.sqrt(0.25 + 2.0 * distance / (dt * t)) - 0.5  # continuous estimate of w/DT
        n = int(m)
        for k in (n, n - 1, n + 1):
            if k < 0:
                continue
            w = (distance / t + dt * k * (k + 1) / 2.0) / (k + 1)
            if k * dt <= w <= (k + 1) * dt:
                return w
        return m * dt

    def step(self) -> None:
        p, v, tgt, t = self.position_deg, self.velocity_deg_s, self.target_deg, self.dt_s
        rem = tgt - p
        if rem == 0.0 and v == 0.0:
            return
        s = self.spec
        vmax = s.max_rate_deg_s * self.rate_scale
        want = math.copysign(min(vmax, self._stop_speed(abs(rem))), rem) if rem else 0.0
        speeding_up = (v == 0.0 or (v > 0) == (want > 0)) and abs(want) > abs(v)
        lim = (s.accel_deg_s2 if speeding_up else s.decel_deg_s2) * t
        w = v + min(max(want - v, -lim), lim)  # the velocity of this period
        # the ends of the axis are targets too: never faster than what D stops before them
        if w > 0.0:
            room = max(s.max_deg - p, 0.0)
            w = min(w, self._stop_speed(room), room / t)
        elif w < 0.0:
            room = max(p - s.min_deg, 0.0)
            w = max(w, -self._stop_speed(room), -room / t)
        if rem and (w * t - rem) * rem >= 0.0 and abs(w) <= s.decel_deg_s2 * t * (1 + 1e-9):
            # reaches the target in this period slowly enough to stop in the next one
            self.position_deg, self.velocity_deg_s = tgt, w
            return
        p_new = self._clamp(p + w * t)
        if abs(p_new - (p + w * t)) > 1e-9:  # never past an end (the cap above prevents it)
            w = 0.0
        self.position_deg, self.velocity_deg_s = p_new, w
