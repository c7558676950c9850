"""Jerk-limited (S-curve) trajectory, one controller period at a time (issue 14, item 3).

Construction (so the limits hold by design, not by tuning):

1. An inner velocity-level generator moves toward the target with |V| <= Vmax and
   |dV| <= A T per period.  It brakes when coasting one more period would leave less than
   the shortest discrete stopping distance D(V) = T (m V - A T m (m + 1)/2), m = floor(V/(A T)),
   and while braking takes the largest speed in [V - A T, V] it can still stop from, so it
   lands on the target with every speed step <= A T.  Two extra rules: (a) it never
   accelerates to a speed it could not stop from after coasting N periods
   ((N + 1) V T + D(V) <= remaining, which also sizes short moves that reach neither Vmax
   nor A), and (b) its acceleration never changes sign without N periods of zero
   acceleration in between (a retarget that reverses the move waits those N periods too).
2. The output is the moving average of the inner position over the last N periods,
   N = ceil(A / (J T)).  The average of |V| <= Vmax is <= Vmax, of |A| <= A is <= A, and the
   output's jerk is (a[k] - a[k-N]) / (N T), which by rule (b) never takes opposite signs, so
   |jerk| <= A / (N T) <= J.  Averaging a monotone path keeps it monotone, and once the inner
   generator has been on the target for N periods the output *is* the target (exact arrival).

For a move that reaches A and Vmax the duration is D/V + V/A + N T, i.e. the time-optimal
S-curve D/V + V/A + A/J rounded up to whole periods (the trapezoid filtered by a box of A/J).

State (a float array of ``STATE_HEAD + N``, :func:`scurve_state`):
  0 P (inner position)  1 V (inner velocity)  2 sign of the last non-zero inner acceleration
  3 periods since it  4 running sum of the window  5 window head  6 target (in P's units)
  7 output P [BITS]  8 output V [BITS/s]  9 output A [BITS/s^2]  10 periods the inner
  generator has sat on target  11 N  12 spare (fixed point: the last S_k - S_k-1)
  13 the unrounded average (P's units; fixed point: the last window sum S_k-1)  14..15 spare;
  then the window of N inner positions.  P's units: BITS, or 1e-4 BIT in fixed point
  (V: 0.01 BIT/s).

Fixed point (firmware x100): the integer arithmetic of :mod:`.scurve_fixed`, the definition
the generated firmware computes bit for bit (``vsatctl firmware``); its output stays within
:data:`FIXED_POINT_BOUND_BITS` of the float form and arrives on the target exactly.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from .._jit import njit
from ..errors import ConfigError, is_number
from ._state import state_view
from .fixedpoint import round_half_away as round_fw
from .scurve_fixed import (
    FIXED_POINT_BOUND_BITS,
    MAX_WINDOW,
    P_UNITS,
    STATE_HEAD,
    V_UNITS,
    allowed,
    fixed_limits,
    isqrt,
    largest_speed,
    step_fixed,
    stop_units,
)
from .trajectory import TrajectorySamples, check_limits, sample_until_done

__all__ = [
    "FIXED_POINT_BOUND_BITS",
    "GOVERNOR_DECEL_DEFAULT",
    "MAX_WINDOW",
    "P_UNITS",
    "STATE_HEAD",
    "V_UNITS",
    "SCurveSpec",
    "SCurveTrajectory",
    "check_governor",
    "fixed_limits",
    "governed_speeds",
    "isqrt",
    "largest_speed",
    "scurve_planned_s",
    "scurve_reset",
    "scurve_retarget",
    "scurve_state",
    "scurve_step",
    "scurve_stop_target",
    "stop_units",
    "window_periods",
]


@njit(cache=True)
def scurve_reset(state, start_bits: float, target_bits: float, fixed_point: bool) -> None:
    """At rest at ``start_bits``, heading for ``target_bits``."""
    n = int(state[11])
    p = round_fw(start_bits * P_UNITS) if fixed_point else start_bits
    state[0] = p
    state[1] = 0.0
    state[2] = 0.0
    state[3] = 0.0
    for i in range(n):
        state[STATE_HEAD + i] = p
    state[4] = p * n
    state[5] = 0.0
    state[6] = round_fw(target_bits * P_UNITS) if fixed_point else target_bits
    state[7] = round_fw(start_bits * 100.0) / 100.0 if fixed_point else start_bits
    state[8] = 0.0
    state[9] = 0.0
    # at rest on its target it is done already (it has sat there for ever)
    state[10] = float(n) if state[6] == p else 0.0
    state[12] = 0.0  # fixed point: S_k - S_k-1 (at rest)
    state[13] = p * n if fixed_point else p  # fixed point: the last window sum


@njit(cache=True)
def scurve_retarget(state, target_bits: float, fixed_point: bool) -> None:
    """A new target mid-move: the motion continues from the present state (no jump)."""
    state[6] = round_fw(target_bits * P_UNITS) if fixed_point else target_bits
    state[10] = 0.0


@njit(cache=True)
def _dmin(v: float, at: float, dt_s: float) -> float:
    """Shortest distance to stop from speed v decelerating by at a period (speeds v - at,
    v - 2 at, ... > 0, then 0)."""
    if v <= at:
        return 0.0
    m = math.floor(v / at)
    if m * at >= v:
        m -= 1.0
    return dt_s * (m * v - at * m * (m + 1.0) / 2.0)


@njit(cache=True)
def _largest(lo: float, hi: float, periods: float, dist: float, at: float, dt_s: float) -> float:
    """The largest v in [lo, hi] with periods v T + dmin(v) <= dist (lo if none): floating
    point, in closed form (fixed point: :func:`largest_speed`).  f(v) = periods v T + dmin(v)
    is continuous and increasing, linear on each (k A T, (k + 1) A T] where dmin(v) =
    T (k v - A T k (k + 1) / 2): the segment is the largest k with f(k A T) <= dist (a
    quadratic in k), and on it v = (dist / T + A T k (k + 1) / 2) / (periods + k)."""
    if periods * hi * dt_s + _dmin(hi, at, dt_s) <= dist:
        return hi
    if periods * lo * dt_s + _dmin(lo, at, dt_s) > dist:
        return lo
    g = dist / dt_s
    c = periods - 0.5
    k = max(0.0, math.floor(-c + math.sqrt(c * c + 2.0 * g / at)))
    while k > 0.0 and periods * k * at + at * k * (k - 1.0) * 0.5 > g:
        k -= 1.0  # the square root's round-off, either way
    while periods * (k + 1.0) * at + at * (k + 1.0) * k * 0.5 <= g:
        k += 1.0
    v = (g + at * k * (k + 1.0) * 0.5) / (periods + k)
    v = min(max(v, lo), hi)
    while v > lo and periods * v * dt_s + _dmin(v, at, dt_s) > dist:
        v = max(lo, v - 1e-12 * (1.0 + v))  # within the bisection's old tolerance, below
    return v


@njit(cache=True)
def scurve_step(
    state, vmax: float, vmax_down: float, amax: float, dt_s: float, fixed_point: bool
) -> float:
    """Advance one period; returns the desired position [BITS] (velocity in state[8],
    acceleration in state[9], BITS/s and BITS/s^2).  ``vmax`` (moving up), ``vmax_down``
    (moving down: the actuator is faster down, SPEC 5 dead zone -15 vs +30), ``amax`` in
    BITS/s(^2), quantised to 0.01 by the caller in fixed point."""
    if fixed_point:
        return step_fixed(state, vmax, vmax_down, amax, dt_s)
    n = state[11]
    ts = dt_s
    at = amax * dt_s
    p = state[0]
    v = state[1]
    tgt = state[6]
    rem = tgt - p
    acc_sign = 0.0
    if rem == 0.0 and v == 0.0:
        new_v = 0.0
        state[10] += 1.0
    else:
        if rem > 0.0:
            d = 1.0
        elif rem < 0.0:
            d = -1.0
        else:
            d = -1.0 if v > 0.0 else 1.0
        s = v * d
        dist = abs(rem)
        vm = vmax if d > 0.0 else vmax_down
        if s < 0.0:  # moving away from the target: brake (acceleration toward it)
            if allowed(d, state[2], state[3], n):
                hi = min(s + at, vm)
                if hi > 0.0:
                    new_s = _largest(0.0, hi, n + 1.0, dist, at, ts)
                else:
                    new_s = hi
            else:
                new_s = s
        elif s * ts + _dmin(s, at, ts) > dist:  # coasting on would overrun: brake
            if allowed(-d, state[2], state[3], n):
                new_s = _largest(max(s - at, 0.0), s, 1.0, dist, at, ts)
            else:
                new_s = s
        else:
            hi = min(s + at, vm)
            new_s = s
            if s > vm and allowed(-d, state[2], state[3], n):
                new_s = max(vm, s - at)  # the speed cap came down (the governor): brake to it
            elif hi > s and allowed(d, state[2], state[3], n):
                # never faster than a speed it can coast N periods at and still stop from
                new_s = max(s, _largest(s, hi, n + 1.0, dist, at, ts))
        step = new_s * ts
        if new_s >= 0.0 and step >= dist - 1e-11 * (1.0 + abs(tgt)):
            dv = (dist / ts) * d - v
            p = tgt
            new_v = 0.0
        else:
            dv = d * new_s - v
            p = p + d * step
            new_v = d * new_s
        if dv > 1e-12 * at:
            acc_sign = 1.0
        elif dv < -1e-12 * at:
            acc_sign = -1.0
    if new_v == 0.0 and v != 0.0:
        acc_sign = -1.0 if v > 0.0 else 1.0
    # the sign of the (implied) acceleration of this period, for rule (b)
    if acc_sign != 0.0:
        state[2] = acc_sign
        state[3] = 0.0
    else:
        state[3] += 1.0
    if p != state[0] or new_v != 0.0:
        state[10] = 0.0
    state[0] = p
    state[1] = new_v
    # the moving average over the last N inner positions
    ni = int(n)
    head = int(state[5])
    old = state[STATE_HEAD + head]
    state[STATE_HEAD + head] = p
    state[4] += p - old
    head += 1
    if head >= ni:
        head = 0
        total = 0.0
        for i in range(ni):
            total += state[STATE_HEAD + i]
        state[4] = total  # re-summed once per window: no drift
    state[5] = head
    mean = state[4] / n
    if state[10] >= n:
        mean = tgt
    out = tgt if state[10] >= n else mean
    # velocity and acceleration of the unrounded average (what the feed-forward wants)
    v_out = (mean - state[13]) / dt_s
    state[13] = mean
    state[9] = (v_out - state[8]) / dt_s
    state[8] = v_out
    state[7] = out
    return out


@njit(cache=True)
def governed_speeds(
    state, vmax: float, vmax_down: float, amax: float, dt_s: float, lag_bits: float,
    governor_bits: float, governor_decel_bits_s2: float, fixed_point: bool
):
    """The following-error governor: the (up, down) speed caps to hand :func:`scurve_step`
    this period.  While the reference leads the reading by more than ``governor_bits`` in
    the direction the inner generator moves (``lag_bits`` = last period's reference - this
    reading), the cap of that direction is the inner speed less ``governor_decel`` T (never
    below A T, so the move always finishes): a drive that cannot follow the planned speed
    (a heavier load, more friction, a weaker motor) slows the plan instead of falling behind
    it and overshooting when the plan stops.  ``governor_bits`` <= 0: off."""
    if governor_bits <= 0.0:
        return vmax, vmax_down
    if fixed_point:  # whole units of 0.01 BIT/s, as scurve_step quantises them
        vin = state[1]
        step = math.floor(governor_decel_bits_s2 * dt_s * V_UNITS + 1e-9)
        low = max(1.0, math.floor(amax * dt_s * V_UNITS + 1e-9))
        lead = round_fw(lag_bits * 100.0)  # the x100 reading and reference: whole numbers
        limit = round_fw(governor_bits * 100.0)
        if vin > 0.0 and lead > limit:
            vmax = max(low, vin - step) / V_UNITS
        elif vin < 0.0 and -lead > limit:
            vmax_down = max(low, -vin - step) / V_UNITS
        return vmax, vmax_down
    vin = state[1]
    if vin > 0.0 and lag_bits > governor_bits:
        vmax = max(amax * dt_s, vin - governor_decel_bits_s2 * dt_s)
    elif vin < 0.0 and -lag_bits > governor_bits:
        vmax_down = max(amax * dt_s, -vin - governor_decel_bits_s2 * dt_s)
    return vmax, vmax_down


@njit(cache=True)
def scurve_stop_target(state, amax: float, dt_s: float, fixed_point: bool) -> float:
    """Where the generator comes to rest if told to stop now [BITS]: the inner position plus
    the periods it must still coast (rule (b): it accelerated less than N periods ago) and
    its shortest discrete stopping distance, so a retarget there brakes at once and never
    reverses (the output, an average of the inner path, arrives there N periods later)."""
    v = state[1]
    if v == 0.0:
        return state[0] / P_UNITS if fixed_point else state[0]
    d = 1.0 if v > 0.0 else -1.0
    sp = abs(v)
    if fixed_point:
        ts = dt_s * (P_UNITS / V_UNITS)
        at = max(1.0, math.floor(amax * dt_s * V_UNITS + 1e-9))
    else:
        ts = dt_s
        at = amax * dt_s
    coast = 0.0
    if not allowed(-d, state[2], state[3], state[11]):
        coast = state[11] - state[3]
    dist = coast * sp * ts + _dmin(sp, at, ts)
    if fixed_point:
        dist = float(round_fw(coast * sp * ts)) + _dmin(sp, at, ts)
        return (state[0] + d * dist) / P_UNITS
    return state[0] + d * dist


def scurve_planned_s(dist_bits, vmax_bits_s, accel_bits_s2, window_s):
    """The S-curve's move time [s], closed form (vectorised): the inner generator's
    trapezoid D/V + V/A, or for a move too short for V the peak speed v_p its rules allow
    (accelerate, coast the window, brake: D = v_p^2 / A + w v_p), then the window w of the
    average.  Within 2 periods of :meth:`SCurveTrajectory.duration_s` (tests/test_scurve.py);
    0 for no move."""
    d = np.asarray(dist_bits, float)
    v = np.asarray(vmax_bits_s, float)
    a, w = float(accel_bits_s2), float(window_s)
    full = d >= v * v / a + w * v
    vp = 0.5 * (-w * a + np.sqrt((w * a) ** 2 + 4.0 * a * d))
    t = np.where(full, d / np.where(v > 0, v, 1.0) + v / a + w, 2.0 * vp / a + 2.0 * w)
    return np.where(d > 0, t, 0.0)


def window_periods(amax_bits_s2: float, jerk_bits_s3: float, dt_s: float) -> int:
    """N = ceil(A / (J T)) (at least 1)."""
    x = amax_bits_s2 / (jerk_bits_s3 * dt_s)
    return max(1, int(math.ceil(x - 1e-9)))


def scurve_state(n: int) -> np.ndarray:
    s = np.zeros(STATE_HEAD + n)
    s[11] = n
    return s


#: the governor's default deceleration of the plan when only its threshold is given
GOVERNOR_DECEL_DEFAULT = 200.0


def check_governor(governor_bits, governor_decel_bits_s2) -> None:
    """One message for a governor setting out of range."""
    if governor_bits is not None and not (is_number(governor_bits) and 0 < governor_bits <= 8191):
        raise ConfigError(
            f"governor_bits (the following error that slows the plan) must be within "
            f"0..8191 BITS (exclusive of 0), got {governor_bits!r}"
        )
    d = governor_decel_bits_s2
    if d is not None:
        if governor_bits is None:
            raise ConfigError("--governor-decel needs --governor-bits")
        if not (is_number(d) and 0 < d <= 1e5):
            raise ConfigError(
                f"governor_decel_bits_s2 must be within 0..1e5 BITS/s^2 (exclusive of 0), "
                f"got {d!r}"
            )


@dataclass(frozen=True)
class SCurveSpec:
    """S-curve limits: speed [BITS/s], acceleration [BITS/s^2], jerk [BITS/s^3]; the speed
    moving down ``vmax_down_bits_s`` (None: the same as up)."""

    vmax_bits_s: float = 350.0
    accel_bits_s2: float = 350.0
    jerk_bits_s3: float = 3500.0
    fixed_point: bool = False
    vmax_down_bits_s: float | None = None
    #: the following-error governor (:func:`governed_speeds`): lead [BITS] beyond which the
    #: plan slows, and how fast [BITS/s^2]; None: off
    governor_bits: float | None = None
    governor_decel_bits_s2: float | None = None

    @property
    def vmax_down(self) -> float:
        return self.vmax_bits_s if self.vmax_down_bits_s is None else self.vmax_down_bits_s

    def __post_init__(self):
        check_limits(
            self, ("vmax_bits_s", "accel_bits_s2", "jerk_bits_s3", "vmax_down_bits_s"), "1e7"
        )
        check_governor(self.governor_bits, self.governor_decel_bits_s2)

    def window(self, dt_s: float) -> int:
        n = window_periods(self.accel_bits_s2, self.jerk_bits_s3, dt_s)
        if n > MAX_WINDOW:
            raise ConfigError(
                f"jerk must be >= accel / ({MAX_WINDOW} T) = "
                f"{self.accel_bits_s2 / (MAX_WINDOW * dt_s):g} BITS/s^3 at T = {dt_s:g} s, "
                f"got {self.jerk_bits_s3:g}"
            )
        return n

    def to_dict(self) -> dict:
        return asdict(self)


class SCurveTrajectory:
    """``reset(start, target)``, ``retarget(target)``, ``step() -> P_desired`` per period;
    ``velocity``, ``acceleration`` and ``done`` after each step."""

    def __init__(self, spec: SCurveSpec, dt_s: float = 0.01):
        if not (is_number(dt_s) and 1e-5 <= dt_s <= 1):
            raise ConfigError(f"dt_s must be within 1e-5..1 s, got {dt_s!r}")
        self.spec, self.dt_s = spec, float(dt_s)
        self.window = spec.window(self.dt_s)
        self._s = scurve_state(self.window)
        self._limits = (spec.vmax_bits_s, spec.vmax_down, spec.accel_bits_s2)
        g = spec.governor_bits
        self._governor = (0.0, 0.0) if g is None else (
            float(g), float(spec.governor_decel_bits_s2 or GOVERNOR_DECEL_DEFAULT))
        self.reset(0.0, 0.0)

    def __repr__(self):
        s = self.spec
        return (
            f"<SCurveTrajectory V={s.vmax_bits_s:g} A={s.accel_bits_s2:g} J={s.jerk_bits_s3:g} "
            f"N={self.window} T={self.dt_s:g} s{' fixed' if s.fixed_point else ''}>"
        )

    def reset(self, start_bits: float, target_bits: float) -> None:
        scurve_reset(self._s, float(start_bits), float(target_bits), self.spec.fixed_point)

    def retarget(self, target_bits: float) -> None:
        scurve_retarget(self._s, float(target_bits), self.spec.fixed_point)

    def step(self, lag_bits: float = 0.0) -> float:
        """One period; ``lag_bits`` (last reference - this reading) feeds the governor."""
        s = self.spec
        up, down, amax = self._limits
        if self._governor[0] > 0.0:
            up, down = governed_speeds(self._s, up, down, amax, self.dt_s, float(lag_bits),
                                       *self._governor, s.fixed_point)  # fmt: skip
        return float(scurve_step(self._s, up, down, amax, self.dt_s, s.fixed_point))

    def stop_target(self) -> float:
        """Where it comes to rest if retargeted now to stop (:func:`scurve_stop_target`)."""
        s = self.spec
        return float(scurve_stop_target(self._s, s.accel_bits_s2, self.dt_s, s.fixed_point))

    position = state_view(7, "The desired position [BITS] of the last step.")
    velocity = state_view(8, "The reference velocity [BITS/s] of the last step.")
    acceleration = state_view(9, "The reference acceleration [BITS/s^2] of the last step.")

    @property
    def done(self) -> bool:
        return bool(self._s[10] >= self._s[11])

    def sample(
        self, start_bits: float, target_bits: float, *, max_time_s: float = 3600.0
    ) -> TrajectorySamples:
        """The whole profile (for plots and tests); ends when the output sits on target."""
        self.reset(start_bits, target_bits)
        return sample_until_done(self, int(max_time_s / self.dt_s))

    def duration_s(self, start_bits: float, target_bits: float) -> float:
        """Time until the output reaches the target (the last period that moves it)."""
        smp = self.sample(start_bits, target_bits)
        moving = np.flatnonzero(smp.position_bits != smp.position_bits[-1])
        return float(smp.time_s[moving[-1] + 1]) if moving.size else 0.0
