"""The positioner behind ``vsatctl serve``: both axes of the antenna, advanced in real time.

* **Elevation** is the simulator's closed loop (:class:`vsatctl.sim.run.engine.ClosedLoop`, the
  compiled step of :mod:`vsatctl.sim.kernel.step`):
  controller, trajectory generator, plant and hardware effects exactly as ``vsatctl simulate``
  computes them, one controller period per :meth:`Positioner.step`.  The elevation it reports
  is the linkage's forward kinematics of the plant's stroke, as the simulator's
  ``elevation_deg`` series.  Targets outside the operating range are refused and never
  reach the loop, so the actuator is never commanded towards the lock stroke.
* **Azimuth** is an ASSUMPTION (the source covers the elevation axis only):
  :class:`AzimuthServo`, an ideal rate- and acceleration-limited servo (a trapezoidal
  velocity profile on degrees) within the profile's ``[azimuth]`` limits, never wrapping.
* Commands: set_position (through the trajectory generators), stop (both axes decelerate
  with their configured deceleration), park (the profile's ``[park]`` position, also where
  the antenna starts), move (towards an end of an axis), a speed level (percent of the rate
  limits).

:class:`RealTimeDriver` advances a positioner from an asyncio task: every controller period
T of wall time it runs ``speed`` periods of simulated time (catching up if the task was late,
never busy-waiting).

The azimuth servo lives in :mod:`.azimuth` and the positioner's rotctld backend in
:mod:`.backend`; :class:`AzimuthSpec`, :class:`AzimuthServo` and :class:`PositionerBackend`
stay importable from here.
"""

from __future__ import annotations

import asyncio
import math
from collections.abc import Callable
from dataclasses import make_dataclass

from ..control.trajectory import TrajectorySpec
from ..errors import ConfigError, OutOfRangeError
from ..loop import ResolvedLoop, resolve_loop
from ..profile import Profile, load_profile
from ..sim.kernel.schema import LOG_NAMES, SIGNALS
from ..sim.run.engine import LoopSample, Simulator
from ..sim.run.scenario import Scenario
from . import rotctld as proto
from .azimuth import AzimuthServo, AzimuthSpec
from .backend import PositionerBackend  # noqa: F401 (its import path was this module)

#: the elevation loop's signals in the state (log names of the schema; time is the axes')

_LOOP_SIGNALS = tuple(c for c in SIGNALS if c.name != "time_s")


def _state_fields():
    axes = [
        ("time_s", float),
        ("azimuth_deg", float),
        ("elevation_deg", float),
        ("target_azimuth_deg", float),
        ("target_elevation_deg", float),
        ("azimuth_rate_deg_s", float),
        ("elevation_rate_deg_s", float),
        ("target_bits", float),
    ]
    loop = [(LOG_NAMES[c.name], bool if c.unit == "bool" else float) for c in _LOOP_SIGNALS]
    flags = [("moving", bool), ("moving_az", bool), ("moving_el", bool), ("speed_pct", int)]
    return axes + loop + flags


PositionerState = make_dataclass(
    "PositionerState",
    _state_fields(),
    frozen=True,
    namespace={"to_dict": lambda self: {k: getattr(self, k) for k in self.__dataclass_fields__}},
)
PositionerState.__module__ = __name__
PositionerState.__doc__ = (
    "A snapshot of both axes (what telemetry logs): the axes in degrees and the elevation "
    "loop's signals (vsatctl.sim.kernel.schema.SIGNALS, under their log names)."
)


class Positioner:
    """Both axes of the antenna; :meth:`step` advances them by one controller period.

    Parameters
    ----------
    profile : Profile, optional
        The antenna (default: built-in SF1200).  Its ``[loop]`` sets the elevation loop (as
        for every command), ``[server]`` the network limits, ``[azimuth]`` the assumed azimuth
        servo and ``[park]`` the park/start position.
    loop : ResolvedLoop, optional
        The elevation loop (default: the profile's resolved ``[loop]``,
        :func:`vsatctl.loop.resolve_loop`; the daemon's stops need a trajectory: ``[server]``'s
        when the loop has none).
    start_deg : (azimuth, elevation), optional
        Initial position (default: the park position).

    Raises
    ------
    ConfigError
        The park or start position lies outside the axis limits.
    """

    def __init__(
        self,
        profile: Profile | None = None,
        *,
        loop: ResolvedLoop | None = None,
        start_deg: tuple[float, float] | None = None,
    ):
        self.profile = profile = profile or load_profile()
        cfg = profile.server
        self.sim = Simulator(profile)
        self.linkage = lk = self.sim.linkage
        self.az_spec = AzimuthSpec.from_profile(profile)
        self.min_el, self.max_el = lk.operating_range_deg
        self.park_deg = (profile.park.azimuth_deg, profile.park.elevation_deg)
        self._check_in_limits("park", *self.park_deg)
        az0, el0 = start_deg if start_deg is not None else self.park_deg
        self._check_in_limits("start", az0, el0)
        # one resolved loop (issue 28): the profile's [loop], as every command's (the daemon
        # needs a trajectory for its stops: [server]'s if the loop has none)
        lp = resolve_loop(profile) if loop is None else loop
        self.resolved_loop = lp
        self.controller_spec = lp.controller
        self.trajectory_spec = (
            lp.trajectory
            or TrajectorySpec(
                vmax_bits_s=cfg.trajectory_vmax_bits_s,
                accel_bits_s2=cfg.trajectory_accel_bits_s2,
                decel_bits_s2=cfg.trajectory_decel_bits_s2,
            )
        )
        self.effects = lp.effects
        # at rest on a whole potentiometer count: the first reading is then the start itself
        # (a move from here is exactly Simulator.run of the same scenario)
        exact = float(lk.bits_from_elevation(el0))
        lo, hi = (x * lk.units.bits_per_m for x in lk.operating_stroke_range_m)
        bits0 = float(round(exact))
        if not lo <= bits0 <= hi:
            bits0 = float(math.ceil(exact) if bits0 < lo else math.floor(exact))
        self.scenario = Scenario(
            start_bits=bits0,
            target_bits=bits0,
            controller=self.controller_spec,
            trajectory=self.trajectory_spec,
            plant=lp.plant,
            effects=self.effects,
            duration_s=3600.0,
            label="vsatctl serve",
            shaper=lp.shaper,
        )
        self.loop = self.sim.loop(self.scenario)
        self.T = self.loop.T
        self.azimuth = AzimuthServo(self.az_spec, az0, self.T)
        self.target_el_deg = float(el0)
        self.speed_pct = 100
        self.last: LoopSample | None = None
        self._el_cache: tuple[int, float] | None = None
        self._el_command: tuple[float, int] | None = None

    def __repr__(self) -> str:
        return (
            f"<Positioner {self.profile.name} az {self.azimuth_deg:.2f} el "
            f"{self.elevation_deg:.2f} deg t={self.time_s:.2f} s>"
        )

    # --- limits -------------------------------------------------------------------------
    @property
    def limits_deg(self) -> tuple[float, float, float, float]:
        """(min_az, max_az, min_el, max_el): what dump_state advertises."""
        a = self.az_spec
        return a.min_deg, a.max_deg, self.min_el, self.max_el

    def _check_in_limits(self, what: str, az: float, el: float) -> None:
        a = self.az_spec
        if not (math.isfinite(az) and a.min_deg <= az <= a.max_deg):
            raise ConfigError(
                f"{what} azimuth_deg must be within {a.min_deg:g}..{a.max_deg:g} deg "
                f"([azimuth] of profile {self.profile.name}), got {az:g}"
            )
        if not (math.isfinite(el) and self.min_el <= el <= self.max_el):
            raise ConfigError(
                f"{what} elevation_deg must be within {self.min_el:g}..{self.max_el:g} deg "
                f"(operating range of profile {self.profile.name}), got {el:g}"
            )

    def in_limits(self, az: float, el: float) -> bool:
        a = self.az_spec
        return (
            math.isfinite(az)
            and math.isfinite(el)
            and a.min_deg <= az <= a.max_deg
            and self.min_el <= el <= self.max_el
        )

    # --- state --------------------------------------------------------------------------
    @property
    def time_s(self) -> float:
        return self.loop.time_s

    @property
    def azimuth_deg(self) -> float:
        return self.azimuth.position_deg

    @property
    def elevation_deg(self) -> float:
        """The elevation of the plant's stroke (forward kinematics), as the simulator's."""
        k = self.loop.k
        if self._el_cache is None or self._el_cache[0] != k:
            lk = self.linkage
            lo, hi = lk.mechanical_stroke_range_m
            s = min(max(self.loop.stroke_m, lo), hi)
            self._el_cache = (k, float(lk.elevation_deg(s, limits="mechanical")))
        return self._el_cache[1]

    @property
    def elevation_rate_deg_s(self) -> float:
        lk = self.linkage
        lo, hi = lk.mechanical_stroke_range_m
        s = min(max(self.loop.stroke_m, lo), hi)
        v = self.loop.velocity_bits_s / lk.units.bits_per_m
        return float(lk.elevation_rate_deg_s(s, v, limits="mechanical"))

    @property
    def moving_el(self) -> bool:
        return bool(self.loop.moving)

    @property
    def moving(self) -> bool:
        return self.azimuth.moving or self.moving_el

    def status_flags(self) -> int:
        """Hamlib rot_status_t bits: MOVING*, LIMIT_* (at an end of an axis)."""
        st = proto.STATUS
        flags = 0
        az = self.azimuth
        if az.moving:
            flags |= st["MOVING"] | st["MOVING_AZ"]
            d = az.velocity_deg_s or (az.target_deg - az.position_deg)
            flags |= st["MOVING_RIGHT"] if d > 0 else st["MOVING_LEFT"]
        if self.moving_el:
            flags |= st["MOVING"] | st["MOVING_EL"]
            d = self.loop.velocity_bits_s or (self.loop.target_bits - self.loop.position_bits)
            flags |= st["MOVING_UP"] if d > 0 else st["MOVING_DOWN"]
        tol = 0.05  # about four potentiometer counts at the bottom of the range
        el = self.elevation_deg
        if el >= self.max_el - tol:
            flags |= st["LIMIT_UP"]
        if el <= self.min_el + tol:
            flags |= st["LIMIT_DOWN"]
        if az.position_deg <= self.az_spec.min_deg + tol:
            flags |= st["LIMIT_LEFT"]
        if az.position_deg >= self.az_spec.max_deg - tol:
            flags |= st["LIMIT_RIGHT"]
        return flags

    def state(self) -> PositionerState:
        s, loop = self.last, self.loop
        live = {"position_bits": loop.position_bits, "velocity_bits_s": loop.velocity_bits_s,
                "stroke_m": loop.stroke_m}  # fmt: skip
        sig = {}
        for c in _LOOP_SIGNALS:
            if c.name in live:
                v = live[c.name]
            elif s is not None:
                v = getattr(s, c.name)
            elif c.name == "desired_bits":  # before the first period: at rest where it is
                v = loop.position_bits
            else:
                v = False if c.unit == "bool" else 0.0
            sig[LOG_NAMES[c.name]] = v
        return PositionerState(
            time_s=self.time_s,
            azimuth_deg=self.azimuth_deg,
            elevation_deg=self.elevation_deg,
            target_azimuth_deg=self.azimuth.target_deg,
            target_elevation_deg=self.target_el_deg,
            azimuth_rate_deg_s=self.azimuth.velocity_deg_s,
            elevation_rate_deg_s=self.elevation_rate_deg_s,
            target_bits=loop.target_bits,
            **sig,
            moving=self.moving,
            moving_az=self.azimuth.moving,
            moving_el=self.moving_el,
            speed_pct=self.speed_pct,
        )

    # --- time ---------------------------------------------------------------------------
    def step(self, n: int = 1) -> None:
        """Advance both axes by ``n`` controller periods."""
        loop, az = self.loop, self.azimuth
        for _ in range(n):
            self.last = loop.step()
            az.step()

    # --- commands -----------------------------------------------------------------------
    def _command_el(self, el: float, pct: int) -> None:
        bits = float(self.linkage.bits_from_elevation(el))
        if self._el_command == (bits, pct) and self.loop.target_bits == bits:
            return  # the move in progress already goes there at that speed: do not restart it
        vmax = self.trajectory_spec.vmax_bits_s * pct / 100.0
        self.loop.command(bits, vmax_bits_s=vmax)  # refuses anything outside the range
        self._el_command = (bits, pct)
        self.target_el_deg = float(el)

    def set_position(self, az: float, el: float, *, speed_pct: int | None = None) -> None:
        """Move both axes to (az, el) [deg] through their trajectory generators.

        A target the elevation is already moving to (at the same speed) does not restart its
        move.  Raises OutOfRangeError, and changes nothing, outside the axis limits.
        """
        if not self.in_limits(az, el):
            a = self.az_spec
            raise OutOfRangeError(
                f"target ({az!r}, {el!r}) deg outside azimuth {a.min_deg:g}..{a.max_deg:g}, "
                f"elevation {self.min_el:g}..{self.max_el:g} deg (profile {self.profile.name})"
            )
        pct = self.speed_pct if speed_pct is None else speed_pct
        self._command_el(el, pct)
        self.azimuth.command(az, pct / 100.0)

    def stop(self) -> None:
        """Both axes decelerate to rest with their configured deceleration."""
        self.azimuth.stop()
        bits = self.loop.stop()  # clamped to the operating range
        self._el_command = None
        self.target_el_deg = float(self.linkage.elevation_from_bits(bits, limits="mechanical"))

    def park(self) -> None:
        """Move to the profile's park position (at the speed level)."""
        self.set_position(*self.park_deg)

    def move(self, direction: int, speed: int = proto.ROT_SPEED_NOCHANGE) -> None:
        """Drive one axis towards its end: UP/DOWN (2/4) elevation, LEFT/RIGHT (8/16) azimuth.

        ``speed`` in percent of the axis's rate limit (1..100, clamped); -1 keeps the speed
        level.  The other axis carries on with what it was doing.
        """
        pct = self.speed_pct if speed == proto.ROT_SPEED_NOCHANGE else min(max(speed, 1), 100)
        if direction == proto.ROT_MOVE_UP:
            self._command_el(self.max_el, pct)
        elif direction == proto.ROT_MOVE_DOWN:
            self._command_el(self.min_el, pct)
        elif direction == proto.ROT_MOVE_LEFT:
            self.azimuth.command(self.az_spec.min_deg, pct / 100.0)
        elif direction == proto.ROT_MOVE_RIGHT:
            self.azimuth.command(self.az_spec.max_deg, pct / 100.0)
        else:
            raise ConfigError(f"direction must be 2, 4, 8 or 16, got {direction}")

    def set_speed(self, pct: int) -> None:
        """The speed level (Hamlib level SPEED): percent of the rate limits for later moves."""
        if not 1 <= pct <= 100:
            raise ConfigError(f"speed must be within 1..100 %, got {pct}")
        self.speed_pct = int(pct)


class RealTimeDriver:
    """Advance a :class:`Positioner` in real time from an asyncio task.

    Every controller period T of wall time (10 ms for the SF1200) it runs the periods that are
    due: ``speed`` of them per T (``speed`` 20 = twenty times faster than real time), all the
    ones it owes if the event loop was late.  If it falls more than ``max_lag_s`` of wall time
    behind (the process was suspended, the machine is too slow for ``speed``) it runs that
    much and forgets the rest, counting it in :attr:`dropped_s`.  ``after_step`` is called
    after every period (telemetry samples there).
    """

    def __init__(
        self,
        positioner: Positioner,
        speed: float = 1.0,
        *,
        after_step: Callable[[], None] | None = None,
        max_lag_s: float = 1.0,
    ):
        if not (math.isfinite(speed) and 0.0 < speed <= 1000.0):
            raise ConfigError(f"speed must be within 0..1000 (exclusive of 0), got {speed!r}")
        self.positioner, self.speed = positioner, float(speed)
        self.after_step = after_step
        self.max_lag_s = float(max_lag_s)
        self.steps = 0
        self.dropped_s = 0.0
        self.ticks = 0

    def run_due(self, elapsed_wall_s: float) -> int:
        """Run the periods due after ``elapsed_wall_s`` of wall time; returns how many."""
        T = self.positioner.T
        due = int(elapsed_wall_s / T * self.speed + 1e-9)
        n = due - self.steps
        max_n = max(1, int(math.ceil(self.max_lag_s / T * self.speed)))
        if n > max_n:
            self.dropped_s += (n - max_n) * T / self.speed
            self.steps += n - max_n
            n = max_n
        after = self.after_step
        pos = self.positioner
        for _ in range(max(n, 0)):
            pos.step()
            if after is not None:
                after()
        self.steps += max(n, 0)
        return max(n, 0)

    async def run(self, stop: asyncio.Event) -> None:
        loop = asyncio.get_running_loop()
        T = self.positioner.T
        t0 = loop.time() - self.steps * T / self.speed
        while not stop.is_set():
            self.run_due(loop.time() - t0)
            self.ticks += 1
            elapsed = loop.time() - t0
            next_tick = t0 + (math.floor(elapsed / T) + 1) * T
            # sleep to the next period boundary (at least 1 ms: never a busy loop)
            await asyncio.sleep(max(next_tick - loop.time(), 0.001))
