"""Trapezoidal trajectory generation (SPEC 7, thesis 4.3.1, eqs 4.14-4.15).

Each controller period: V <- V +/- A T (up to Vmax, or down with D), P <- P + V T.  The
generator decelerates when the remaining distance is within the stop distance.  Two rules:

* ``"thesis"``: the stop distance is the constant P_stop = Vmax^2 / (2 D); for a move too
  short to reach Vmax (distance < P_stop + Vmax^2/(2A)) the midpoint of the move is the stop
  point.
* ``"exact"``: decelerate when the remaining distance is within V^2 / (2 D) of the current
  velocity (handles short and asymmetric moves without a special case).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Literal

import numpy as np

from vsatctl.errors import ConfigError, is_number

StopRule = Literal["thesis", "exact"]


@dataclass(frozen=True)
class TrajectorySpec:
    """Trapezoid limits in BITS/s and BITS/s^2 (tested in the thesis: V = A = 350;
    A = 200 or 400 with D = 200; V 500, A 400, D 200).  ``decel`` None = symmetric (= accel)."""

    vmax_bits_s: float = 350.0
    accel_bits_s2: float = 350.0
    decel_bits_s2: float | None = None
    stop_rule: StopRule = "exact"

    def __post_init__(self):
        for name in ("vmax_bits_s", "accel_bits_s2", "decel_bits_s2"):
            v = getattr(self, name)
            if v is None:
                continue
            if not (is_number(v) and 0 < v <= 1e5):
                raise ConfigError(f"{name} must be within 0..1e5 (exclusive of 0), got {v!r}")
        if self.stop_rule not in ("thesis", "exact"):
            raise ConfigError(f"stop_rule must be thesis or exact, got {self.stop_rule!r}")

    @property
    def decel(self) -> float:
        return self.accel_bits_s2 if self.decel_bits_s2 is None else self.decel_bits_s2

    @property
    def stop_distance_bits(self) -> float:
        """P_stop = Vmax^2 / (2 D)  (eq. 4.15)."""
        return self.vmax_bits_s**2 / (2.0 * self.decel)

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class TrajectorySamples:
    time_s: np.ndarray
    position_bits: np.ndarray
    velocity_bits_s: np.ndarray
    acceleration_bits_s2: np.ndarray

    def to_dict(self) -> dict:
        return {k: v.tolist() for k, v in asdict(self).items()}


class TrapezoidTrajectory:
    """Stateful trajectory generator: ``reset(start, target)``, then ``step() -> P_desired``
    once per controller period."""

    def __init__(self, spec: TrajectorySpec, dt_s: float = 0.01, *, fixed_point: bool = False):
        self.spec, self.dt_s, self.fixed_point = spec, float(dt_s), fixed_point
        self.reset(0.0, 0.0)

    def __repr__(self):
        s = self.spec
        return (
            f"<TrapezoidTrajectory V={s.vmax_bits_s:g} A={s.accel_bits_s2:g} "
            f"D={s.decel:g} {s.stop_rule} T={self.dt_s:g} s>"
        )

    def reset(self, start_bits: float, target_bits: float) -> None:
        self.position = float(start_bits)
        self.target = float(target_bits)
        self.velocity = 0.0
        self.acceleration = 0.0
        self.start = float(start_bits)
        dist = abs(self.target - self.start)
        s = self.spec
        # distance needed to reach Vmax and stop again
        full = s.vmax_bits_s**2 / (2 * s.accel_bits_s2) + s.stop_distance_bits
        self._thesis_stop = s.stop_distance_bits if dist >= full else dist / 2.0
        self.done = dist == 0.0
        if self.fixed_point:  # the C's rule on the integer grid: a whole number of q
            v, a, d, q = self._grid()
            dist0 = abs(round(self.target * q) - round(self.start * q))
            short = 2 * a * d * dist0 < v * v * (a + d)
            self._thesis_stop = (dist0 // 2 if short else (v * v) // (2 * d)) / q

    def _grid(self):
        """(Vmax, A, D) in whole q per period (per period), each >= 1, and q."""
        t, s = self.dt_s, self.spec
        rate = round(1.0 / t)
        q = rate * rate
        lim = [max(1, round(x * t * q)) for x in (s.vmax_bits_s,)]
        lim += [max(1, round(x * t * t * q)) for x in (s.accel_bits_s2, s.decel)]
        return (*lim, q)

    def _step_grid(self) -> float:
        v_max, a, d, q = self._grid()
        per_s = q * self.dt_s
        pos, tgt = round(self.position * q), round(self.target * q)
        direction = 1 if tgt - pos > 0 else -1
        dist = abs(tgt - pos)
        speed = round(self.velocity * per_s) * direction
        if self.spec.stop_rule == "exact":
            braking = 2 * d * dist <= speed * speed + d * speed
        else:
            braking = dist <= round(self._thesis_stop * q)
        if braking:
            nxt, acc = max(speed - d, d), -d
        else:
            nxt = min(speed + a, v_max)
            acc = a if nxt > speed else 0
        if nxt >= dist:
            self.position, self.velocity, self.acceleration = tgt / q, 0.0, 0.0
            self.done = True
            return self.position
        self.position = (pos + direction * nxt) / q
        self.velocity = direction * nxt / per_s
        self.acceleration = direction * acc / (per_s * self.dt_s)
        return self.position

    def step(self) -> float:
        """Advance one period; returns the desired position [BITS]."""
        if self.done:
            self.velocity = self.acceleration = 0.0
            return self.position
        if self.fixed_point:
            return self._step_grid()
        s, t = self.spec, self.dt_s
        remaining = self.target - self.position
        direction = 1.0 if remaining > 0 else -1.0
        dist = abs(remaining)
        speed = self.velocity * direction  # >= 0 along the move
        if s.stop_rule == "exact":
            braking = dist <= speed * speed / (2.0 * s.decel) + 0.5 * speed * t
        else:
            braking = dist <= self._thesis_stop
        if braking:
            new_speed = max(speed - s.decel * t, s.decel * t)  # creep the last step in
            acc = -s.decel
        else:
            new_speed = min(speed + s.accel_bits_s2 * t, s.vmax_bits_s)
            acc = s.accel_bits_s2 if new_speed > speed else 0.0
        step = new_speed * t
        if step >= dist:
            self.position = self.target
            self.velocity = 0.0
            self.acceleration = 0.0
            self.done = True
            return self.position
        self.position += direction * step
        self.velocity = direction * new_speed
        self.acceleration = direction * acc
        return self.position

    def sample(
        self, start_bits: float, target_bits: float, *, max_time_s: float = 3600.0
    ) -> TrajectorySamples:
        """The whole profile from ``start_bits`` to ``target_bits`` (for plots)."""
        self.reset(start_bits, target_bits)
        t, p, v, a = [0.0], [self.position], [0.0], [0.0]
        n_max = int(max_time_s / self.dt_s)
        for k in range(1, n_max + 1):
            p.append(self.step())
            v.append(self.velocity)
            a.append(self.acceleration)
            t.append(k * self.dt_s)
            if self.done:
                break
        return TrajectorySamples(np.array(t), np.array(p), np.array(v), np.array(a))

    def duration_s(self, start_bits: float, target_bits: float) -> float:
        return float(self.sample(start_bits, target_bits).time_s[-1])


# --- issue 14: the S-curve and the input shaper (F's object wrappers) ------------------------
class SCurveGenerator:
    """The jerk-limited trajectory (control.scurve.SCurveTrajectory) with the interface the
    engine uses of a trajectory: position, velocity, acceleration, done, target, spec."""

    def __init__(self, spec: TrajectorySpec, dt_s: float, fixed_point: bool):
        from vsatctl.control.scurve import SCurveTrajectory

        self.spec = spec
        self._gen = SCurveTrajectory(spec.scurve(fixed_point), dt_s)
        self._target = 0.0

    def reset(self, start_bits: float, target_bits: float) -> None:
        self._gen.reset(start_bits, target_bits)
        self._target = float(target_bits)

    @property
    def target(self) -> float:
        return self._target

    @target.setter
    def target(self, value: float) -> None:  # a stop: the motion continues to the new target
        self._gen.retarget(value)
        self._target = float(value)

    def step(self, lag_bits: float = 0.0) -> float:
        return self._gen.step(lag_bits)

    def stop_target(self) -> float:
        return self._gen.stop_target()

    position = property(lambda self: self._gen.position)
    velocity = property(lambda self: self._gen.velocity)
    acceleration = property(lambda self: self._gen.acceleration)
    done = property(lambda self: self._gen.done)


class ReferenceShaper:
    """The input shaper on the position, velocity and acceleration of the reference; settled
    once the raw reference has been done for longer than the shaper's history."""

    def __init__(self, spec, dt_s: float, fixed_point: bool):
        from vsatctl.control.shaper import InputShaper, ShaperSpec

        sp = ShaperSpec(spec.kind, spec.freq_hz, spec.zeta, fixed_point)
        self.filters = [InputShaper(sp, dt_s) for _ in range(3)]
        self.history = int(self.filters[0].taps[-1]) + 2
        self.after = 0

    def reset(self, start_bits: float, target_bits: float) -> None:
        for f, r0 in zip(self.filters, (start_bits, 0.0, 0.0), strict=True):
            f.reset(r0)
        self.after = self.history + 1 if start_bits == target_bits else 0  # at rest: settled

    def step(self, p: float, v: float, a: float, raw_done: bool) -> tuple[float, float, float]:
        self.after = self.after + 1 if raw_done else 0
        return tuple(f.step(x) for f, x in zip(self.filters, (p, v, a), strict=True))

    @property
    def settled(self) -> bool:
        return self.after >= self.history + 1
