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

from .._jit import njit
from ..errors import ConfigError, is_number
from .fixedpoint import round_half_even, to_grid

StopRule = Literal["thesis", "exact"]
#: the kernel's trajectory codes (0: none, the target is the set point; the trapezoid by its
#: stop rule; 3: the jerk-limited S-curve of control.scurve)
TRAJECTORY_CODES = {None: 0, "exact": 1, "thesis": 2, "scurve": 3}
SHAPES = ("trapezoid", "scurve")


def trajectory_code(spec: TrajectorySpec | None) -> int:
    """The kernel's code of a trajectory spec (:data:`TRAJECTORY_CODES`)."""
    if spec is None:
        return TRAJECTORY_CODES[None]
    return TRAJECTORY_CODES["scurve" if spec.shape == "scurve" else spec.stop_rule]


@njit
def trapezoid_step(
    position, velocity, done, target, vmax, accel, decel, exact, thesis_stop, dt, fixed=False
):
    """One period of the trapezoid (eqs 4.14-4.15): returns (position, velocity,
    acceleration, done).  ``exact``: brake within V^2/(2D) (+ half a step); otherwise within
    the constant ``thesis_stop`` distance.  ``fixed``: on the firmware's integer grid
    (:func:`trapezoid_step_grid`)."""
    if fixed:
        return trapezoid_step_grid(
            position, velocity, done, target, vmax, accel, decel, exact, thesis_stop, dt
        )
    if done:
        return position, 0.0, 0.0, True
    remaining = target - position
    direction = 1.0 if remaining > 0 else -1.0
    dist = abs(remaining)
    speed = velocity * direction  # >= 0 along the move
    if exact:
        braking = dist <= speed * speed / (2.0 * decel) + 0.5 * speed * dt
    else:
        braking = dist <= thesis_stop
    if braking:
        new_speed = max(speed - decel * dt, decel * dt)  # creep the last step in
        acc = -decel
    else:
        new_speed = min(speed + accel * dt, vmax)
        acc = accel if new_speed > speed else 0.0
    step = new_speed * dt
    if step >= dist:
        return target, 0.0, 0.0, True
    return position + direction * step, direction * new_speed, direction * acc, False


@njit
def grid_limits(vmax, accel, decel, dt):
    """The fixed-point trapezoid's limits as whole steps of the grid q = 1/rate^2 count per
    period (speed), and per period per period (acceleration, deceleration), each at least 1
    (at 100 Hz: Vmax x 100, A and D in whole counts/s^2 -- the firmware's integers)."""
    rate = round_half_even(1.0 / dt)
    q = rate * rate
    v = max(1, int(round_half_even(vmax * dt * q)))
    a = max(1, int(round_half_even(accel * dt * dt * q)))
    d = max(1, int(round_half_even(decel * dt * dt * q)))
    return v, a, d, int(q)


@njit
def trapezoid_step_grid(position, velocity, done, target, vmax, accel, decel, exact,
                        thesis_stop, dt):  # fmt: skip
    """The trapezoid in the firmware's integers: position and target on the grid q = 1/rate^2
    count, the speed a whole number of q per period, the decisions exact integer comparisons
    (``exact``: 2 D dist <= V^2 + D V; thesis: dist <= ``thesis_stop``, a whole number of q
    from :func:`thesis_stop_bits` in fixed point).  Positions, velocity and acceleration are
    returned in BITS, BITS/s and BITS/s^2 (exact values on the grid)."""
    if done:
        return position, 0.0, 0.0, True
    v_max, a_q, d_q, q = grid_limits(vmax, accel, decel, dt)
    per_s = q * dt  # q per period -> BITS/s
    pos, tgt = to_grid(position, q), to_grid(target, q)
    remaining = tgt - pos
    direction = 1 if remaining > 0 else -1
    dist = remaining * direction
    speed = to_grid(velocity, per_s) * direction
    if exact:
        braking = 2 * d_q * dist <= speed * speed + d_q * speed
    else:
        braking = dist <= to_grid(thesis_stop, q)
    if braking:
        nxt = max(speed - d_q, d_q)  # creep the last step in
        acc = -d_q
    else:
        nxt = min(speed + a_q, v_max)
        acc = a_q if nxt > speed else 0
    if nxt >= dist:
        return tgt / q, 0.0, 0.0, True
    pos += direction * nxt
    return pos / q, direction * nxt / per_s, direction * acc / (per_s * dt), False


def thesis_stop_bits(spec: TrajectorySpec, start_bits, target_bits, grid_period_s=None):
    """The thesis rule's stop distance for a move: P_stop, or half the move when it is too
    short to reach Vmax (scalars or arrays).  ``grid_period_s`` (fixed point at that
    period): decided and rounded down to whole q on the firmware's grid, exactly as the C
    (short: 2 A D dist0 < V^2 (A + D); stop distance dist0/2 or V^2/(2 D))."""
    if grid_period_s is not None:
        return _thesis_stop_grid(spec, start_bits, target_bits, float(grid_period_s))
    dist = np.abs(np.asarray(target_bits, float) - np.asarray(start_bits, float))
    full = spec.vmax_bits_s**2 / (2 * spec.accel_bits_s2) + spec.stop_distance_bits
    out = np.where(dist >= full, spec.stop_distance_bits, dist / 2.0)
    return float(out) if out.ndim == 0 else out


def _thesis_stop_grid(spec, start_bits, target_bits, dt):
    v, a, d, q = grid_limits(spec.vmax_bits_s, spec.accel_bits_s2, spec.decel, dt)
    s, t = np.broadcast_arrays(np.asarray(start_bits, float), np.asarray(target_bits, float))
    out = []
    for x0, x1 in zip(s.ravel().tolist(), t.ravel().tolist(), strict=True):
        dist0 = abs(int(to_grid(x1, q)) - int(to_grid(x0, q)))  # Python ints: no overflow
        short = 2 * a * d * dist0 < v * v * (a + d)
        out.append((dist0 // 2 if short else (v * v) // (2 * d)) / q)
    arr = np.array(out, dtype=float).reshape(s.shape)
    return float(arr) if arr.ndim == 0 else arr


def check_limits(spec, names, upper: str) -> None:
    """Each of ``spec``'s fields ``names`` that is set (not None) must be a number within
    0..``upper`` (exclusive of 0); ``upper`` as the message writes it, e.g. ``"1e5"``."""
    bound = float(upper)
    for name in names:
        v = getattr(spec, name)
        if v is not None and not (is_number(v) and 0 < v <= bound):
            raise ConfigError(f"{name} must be within 0..{upper} (exclusive of 0), got {v!r}")


@dataclass(frozen=True)
class TrajectorySpec:
    """The reference trajectory of a move: a trapezoidal velocity profile (thesis eqs
    4.14-4.15) or a jerk-limited S-curve.

    Positions are potentiometer BITS; the thesis tested V = A = 350; A = 200 or 400 with
    D = 200; V 500, A 400, D 200.

    Parameters
    ----------
    vmax_bits_s : float, optional
        Top speed V [BITS/s] (0..1e5, exclusive of 0; default 350).
    accel_bits_s2 : float, optional
        Acceleration A [BITS/s^2] (0..1e5, exclusive of 0; default 350); an S-curve brakes
        with it too.
    decel_bits_s2 : float, optional
        Deceleration D [BITS/s^2] of the trapezoid (0..1e5, exclusive of 0).  Default None:
        symmetric, D = A.  Not with an S-curve.
    stop_rule : {"exact", "thesis"}, optional
        When the trapezoid brakes: "exact" (default) when the remaining distance is within
        V^2 / (2 D); "thesis" at the constant P_stop = Vmax^2 / (2 D) (the midpoint of a move
        too short to reach Vmax).  An S-curve takes "exact" only.
    shape : {"trapezoid", "scurve"}, optional
        The profile (default "trapezoid"); "scurve" is :mod:`vsatctl.control.scurve`.
    jerk_bits_s3 : float, optional
        The S-curve's jerk J [BITS/s^3] (0..1e7, exclusive of 0).  Default None: 10 A.
        S-curve only.
    vmax_down_bits_s : float, optional
        The S-curve's top speed moving down [BITS/s] (0..1e5, exclusive of 0).  Default None:
        ``vmax_bits_s``.  S-curve only.
    governor_bits : float, optional
        The S-curve's following-error governor: while the reference leads the reading by more
        than this [BITS] (0..8191, exclusive of 0) the plan slows.  Default None: off.
    governor_decel_bits_s2 : float, optional
        How fast the governor slows the plan [BITS/s^2] (0..1e5, exclusive of 0; needs
        ``governor_bits``).  Default None: 200 when the governor is on.
    speed_margin : float, optional
        Plan below the actuator's top speed along the travel: the S-curve's speed is capped
        each period at (1 - margin) x the identified model's steady speed at full drive at
        the reading, c (u_max - |dead zone there|) (:meth:`~vsatctl.control.feedforward.
        FeedForwardSpec.top_speed_bits_s`), within 0..0.9.  Default None: off (the
        ``vmax`` limits alone).  S-curve only.

    Raises
    ------
    ConfigError
        A value out of its range, or an S-curve setting on a trapezoid (and the trapezoid's
        ``decel_bits_s2`` / ``stop_rule="thesis"`` on an S-curve).
    """

    vmax_bits_s: float = 350.0
    accel_bits_s2: float = 350.0
    decel_bits_s2: float | None = None
    stop_rule: StopRule = "exact"
    #: issue 14: "scurve" is the jerk-limited profile of control.scurve (accel, jerk, and
    #: optionally a different top speed moving down)
    shape: str = "trapezoid"
    jerk_bits_s3: float | None = None
    vmax_down_bits_s: float | None = None
    #: the S-curve's following-error governor (control.scurve.governed_speeds); None: off
    governor_bits: float | None = None
    governor_decel_bits_s2: float | None = None
    #: plan (1 - speed_margin) below the actuator's top speed at the reading; None: off
    speed_margin: float | None = None

    def __post_init__(self):
        check_limits(
            self, ("vmax_bits_s", "accel_bits_s2", "decel_bits_s2", "vmax_down_bits_s"), "1e5"
        )
        if self.stop_rule not in ("thesis", "exact"):
            raise ConfigError(f"stop_rule must be thesis or exact, got {self.stop_rule!r}")
        if self.shape not in SHAPES:
            raise ConfigError(f"trajectory must be none, trapezoid or scurve, got {self.shape!r}")
        if self.shape == "scurve":
            j = self.jerk_bits_s3
            if j is None:
                object.__setattr__(self, "jerk_bits_s3", j := 10.0 * self.accel_bits_s2)
            if not (is_number(j) and 0 < j <= 1e7):
                raise ConfigError(
                    f"jerk must be within 0..1e7 BITS/s^3 (exclusive of 0), got {j!r}"
                )
            if self.decel_bits_s2 is not None or self.stop_rule != "exact":
                raise ConfigError(
                    "an S-curve is symmetric (its accel brakes too): --decel and --stop-rule "
                    "apply to the trapezoid"
                )
            from .scurve import GOVERNOR_DECEL_DEFAULT, check_governor

            check_governor(self.governor_bits, self.governor_decel_bits_s2)
            m = self.speed_margin
            if m is not None and not (is_number(m) and 0 <= m <= 0.9):
                raise ConfigError(f"speed_margin must be within 0..0.9, got {m!r}")
            if self.governor_bits is not None and self.governor_decel_bits_s2 is None:
                object.__setattr__(self, "governor_decel_bits_s2", GOVERNOR_DECEL_DEFAULT)
        elif self.jerk_bits_s3 is not None or self.vmax_down_bits_s is not None:
            raise ConfigError("--jerk and --vmax-down need --trajectory scurve")
        elif self.governor_bits is not None or self.governor_decel_bits_s2 is not None:
            raise ConfigError("--governor-bits and --governor-decel need --trajectory scurve")
        elif self.speed_margin is not None:
            raise ConfigError("--speed-margin needs --trajectory scurve")

    def scurve(self, fixed_point: bool = False):
        """The S-curve generator's spec of an S-curve trajectory.

        Parameters
        ----------
        fixed_point : bool, optional
            Run the generator on the firmware's integer grid (default False).

        Returns
        -------
        vsatctl.control.scurve.SCurveSpec
        """
        from .scurve import SCurveSpec

        return SCurveSpec(self.vmax_bits_s, self.accel_bits_s2, self.jerk_bits_s3, fixed_point,
                          self.vmax_down_bits_s, self.governor_bits,
                          self.governor_decel_bits_s2)  # fmt: skip

    @property
    def decel(self) -> float:
        """The trapezoid's deceleration D [BITS/s^2] (``decel_bits_s2``, else the acceleration)."""
        return self.accel_bits_s2 if self.decel_bits_s2 is None else self.decel_bits_s2

    @property
    def stop_distance_bits(self) -> float:
        """P_stop = Vmax^2 / (2 D) [BITS] (eq. 4.15)."""
        return self.vmax_bits_s**2 / (2.0 * self.decel)

    def label(self) -> str:
        """The trajectory in one line: 'trapezoid V 350 BITS/s, A 350 BITS/s^2[, D 100 BITS/s^2]'
        or 'S-curve V 500 (540 down) BITS/s, A 2000 BITS/s^2, J 8000 BITS/s^3[, governor 40 BITS
        at 200 BITS/s^2]'.

        Returns
        -------
        str
        """
        if self.shape == "scurve":
            text = f"S-curve V {self.vmax_bits_s:g}"
            down = self.vmax_down_bits_s
            if down is not None and down != self.vmax_bits_s:
                text += f" ({down:g} down)"
            text += f" BITS/s, A {self.accel_bits_s2:g} BITS/s^2, J {self.jerk_bits_s3:g} BITS/s^3"
            if self.speed_margin is not None:
                text += f", {100 * self.speed_margin:g} % below the top speed"
            if self.governor_bits is not None:
                text += (f", governor {self.governor_bits:g} BITS at "
                         f"{self.governor_decel_bits_s2:g} BITS/s^2")  # fmt: skip
            return text
        text = f"trapezoid V {self.vmax_bits_s:g} BITS/s, A {self.accel_bits_s2:g} BITS/s^2"
        return text + (f", D {self.decel:g} BITS/s^2" if self.decel != self.accel_bits_s2 else "")

    def to_dict(self) -> dict:
        """The fields; the S-curve's only on an S-curve (a trapezoid's dict is unchanged).

        Returns
        -------
        dict
        """
        d = asdict(self)
        for k in ("jerk_bits_s3", "vmax_down_bits_s", "governor_bits", "governor_decel_bits_s2",
                  "speed_margin"):
            if d[k] is None:
                d.pop(k)
        if self.shape == "trapezoid":
            d.pop("shape")
        return d


@dataclass(frozen=True)
class TrajectorySamples:
    time_s: np.ndarray
    position_bits: np.ndarray
    velocity_bits_s: np.ndarray
    acceleration_bits_s2: np.ndarray

    def to_dict(self) -> dict:
        return {k: v.tolist() for k, v in asdict(self).items()}


def sample_until_done(gen, n_max: int | None) -> TrajectorySamples:
    """Step a generator just reset (``step()``, then its ``position``, ``velocity``,
    ``acceleration`` and ``done``) until it is done or ``n_max`` periods (None: no limit)
    have passed, from the sample at rest at time 0."""
    t, p, v, a = [0.0], [gen.position], [0.0], [0.0]
    k = 0
    while n_max is None or k < n_max:
        k += 1
        p.append(gen.step())
        v.append(gen.velocity)
        a.append(gen.acceleration)
        t.append(k * gen.dt_s)
        if gen.done:
            break
    return TrajectorySamples(np.array(t), np.array(p), np.array(v), np.array(a))


class TrapezoidTrajectory:
    """Stateful trajectory generator: ``reset(start, target)``, then ``step() -> P_desired``
    once per controller period."""

    def __init__(self, spec: TrajectorySpec, dt_s: float = 0.01, *, fixed_point: bool = False):
        self.spec, self.dt_s, self.fixed_point = spec, float(dt_s), bool(fixed_point)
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
        grid = self.dt_s if self.fixed_point else None
        self._thesis_stop = thesis_stop_bits(self.spec, start_bits, target_bits, grid)
        self.done = abs(self.target - self.position) == 0.0

    def step(self) -> float:
        """Advance one period; returns the desired position [BITS]."""
        s = self.spec
        self.position, self.velocity, self.acceleration, self.done = trapezoid_step(
            self.position, self.velocity, self.done, self.target, s.vmax_bits_s,
            s.accel_bits_s2, s.decel, s.stop_rule == "exact", self._thesis_stop, self.dt_s,
            self.fixed_point,
        )  # fmt: skip
        return self.position

    def sample(
        self, start_bits: float, target_bits: float, *, max_time_s: float | None = 3600.0
    ) -> TrajectorySamples:
        """The profile from ``start_bits`` to ``target_bits`` (for plots), cut at
        ``max_time_s`` (then ``self.done`` is False and the samples stop short of the target).
        ``max_time_s=None``: the whole move, however long -- it ends, as each period advances
        at least min(A, D) T^2 (a move the thesis rule brakes early for, D > A, creeps in at
        D T: 0.13 BITS/s at D = 13, for up to hours)."""
        self.reset(start_bits, target_bits)
        return sample_until_done(self, None if max_time_s is None else int(max_time_s / self.dt_s))

    def duration_s(self, start_bits: float, target_bits: float) -> float:
        return float(self.sample(start_bits, target_bits).time_s[-1])
