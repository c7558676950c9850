"""The closed-loop simulator of one move (SPEC 5-7, 10), on the one compiled step.

Each controller period T: read the potentiometer (rounded to integer BITS), take the next
desired position from the trajectory generator (or the target), compute the controller output,
round to integer PWM and saturate, apply it (optionally one period late) through the current
limit and the feed-forward correction gain, and advance the plant over T under the frozen
forces: the exact solution for the actuator and linearised plants, 1 ms sub-steps for the
nonlinear and flexible ones.  Stiction, friction and the end stops act inside the plant step;
the actuator never passes its mechanical end (the lock is beyond it).  The step itself is
:func:`vsatctl.sim.kernel.step.step_period`.

:class:`ClosedLoop` is one row of that kernel advanced one period at a time (the positioner
daemon drives it in real time); :meth:`Simulator.run` runs a whole :class:`Scenario`.
"""

from __future__ import annotations

import math
from dataclasses import replace
from operator import attrgetter
from typing import NamedTuple

import numpy as np

from ...control.scurve import STATE_HEAD, scurve_retarget, scurve_stop_target
from ...control.trajectory import thesis_stop_bits
from ...errors import ConfigError, is_number
from ...kinematics import ElevationLinkage
from ...plant import make_plant
from ...profile import Profile, load_profile
from ..kernel import step as K
from ..kernel.fixed_point import shaper_settled
from ..kernel.schema import METRIC_NAMES, NM, NS, NSIG, SIGNALS, P, S
from ..kernel.table import context_for, force_samples, pack_scenarios
from .batch import run_table, warm_up
from .bound import move_bound
from .result import SimResult, StepMetrics
from .scenario import Scenario

#: One controller period of the closed loop: a named tuple with one field per signal of
#: :data:`vsatctl.sim.kernel.schema.SIGNALS` (booleans for the flags).
LoopSample = NamedTuple(
    "LoopSample", [(c.name, bool if c.unit == "bool" else float) for c in SIGNALS]
)
LoopSample.__module__ = __name__
LoopSample.__doc__ = "One controller period of the closed loop (the fields of schema.SIGNALS)."
_BOOL = tuple(i for i, c in enumerate(SIGNALS) if c.unit == "bool")
_CONTROLLER_STATE = slice(S.ACC, S.LEAD_U2 + 1)
_UNBOUNDED = float(2**53)  # a loop stepped by hand has no end


def _reading(row: str, index: int, kind: type = float, doc: str | None = None) -> property:
    """A read-only property: ``kind`` of slot ``index`` of ``row`` (the attribute path of a
    loop's kernel state ``_s`` or parameters ``_f``)."""
    get_row = attrgetter(row)
    return property(lambda self: kind(get_row(self)[index]), doc=doc)


class TrajectoryState:
    """The trajectory generator of a :class:`ClosedLoop` (read only)."""

    def __init__(self, loop: ClosedLoop):
        self._loop = loop

    position = _reading("_loop._s", S.TRAJ_POS, doc="The reference position [BITS].")
    velocity = _reading("_loop._s", S.TRAJ_VEL, doc="The reference velocity [BITS/s].")
    acceleration = _reading("_loop._s", S.TRAJ_ACC, doc="The reference acceleration [BITS/s^2].")
    done = _reading("_loop._s", S.TRAJ_DONE, bool, "The plan has ended.")
    target = _reading("_loop._f", P.TARGET_BITS, doc="The move's target [BITS].")

    @property
    def spec(self):
        """The trajectory's limits now (the top speed follows ``command(vmax_bits_s=...)``)."""
        return self._loop._spec


class ClosedLoop:
    """The elevation axis under closed-loop control, advanced one controller period per
    :meth:`step`.  Configured like a :class:`Scenario` (its start is the initial position).

    :meth:`command` starts a new move from where the axis is (the controller is reset, as the
    firmware starts a new control task); :meth:`stop` decelerates to rest with the trajectory's
    deceleration.
    """

    def __init__(self, sim: Simulator, scenario: Scenario, *, run: bool = False):
        warm_up()
        sc = scenario
        self.sim, self.scenario = sim, sc
        table = pack_scenarios([sc], sim.profile)
        self._F, self._S, self._fext = table.F, table.S, table.fext
        self._f, self._s = self._F[0], self._S[0]
        if not run:  # ``run``: the scenario's run (its duration), with :meth:`metrics`
            self._f[P.N_STEPS] = _UNBOUNDED
        if sc.disturbances.force_n:  # the whole series, not only the scenario's duration
            self._fext = force_samples(sc.disturbances, self._f[P.PERIOD_S], _UNBOUNDED)
            self._f[P.FEXT_OFF], self._f[P.FEXT_LEN] = 0, self._fext.size
        self.T = float(self._f[P.PERIOD_S])
        self._spec = sc.trajectory
        self._out = np.zeros((1, NM))
        self._sig = np.zeros((1, NSIG, 1))
        self.trajectory = TrajectoryState(self) if sc.trajectory is not None else None

    # --- state -------------------------------------------------------------------------------
    k = _reading("_s", S.K, int, "Periods run so far.")
    stroke_m = _reading("_s", S.X, doc="The actuator's stroke [m].")
    target_bits = _reading("_f", P.TARGET_BITS, doc="The move's target [BITS].")
    stalled_at_s = _reading("_s", S.STALLED_AT_S, doc="When the stall stop fired [s] (NaN: not).")

    @property
    def time_s(self) -> float:
        return self.k * self.T

    @property
    def position_bits(self) -> float:
        """The potentiometer reading now (rounded if the integer-BITS effect is on)."""
        f = self._f
        return float(K.read_sensor(self._s[S.X], f[P.BITS_PER_M], f[P.INTEGER_BITS] != 0,
                                   f[P.ADC_MAX_BITS]))  # fmt: skip

    @property
    def velocity_bits_s(self) -> float:
        return float(self._s[S.V] * self._f[P.BITS_PER_M])

    @property
    def moving(self) -> bool:
        return (
            self._s[S.V] != 0.0
            or (self.trajectory is not None and not self.trajectory.done)
            or not shaper_settled(self._f, self._s)
        )

    # --- commands ----------------------------------------------------------------------------
    def command(
        self,
        target_bits: float,
        *,
        vmax_bits_s: float | None = None,
        vmax_down_bits_s: float | None = None,
    ) -> None:
        """Start a move to ``target_bits`` (within the operating range) from the current
        state; ``vmax_bits_s`` changes the trajectory's top speed from this move on (and
        ``vmax_down_bits_s`` an S-curve's speed moving down; unset, it keeps its ratio).  An
        S-curve still moving is retargeted instead (it goes on from its speed and the
        controller keeps its state, as the firmware does); at rest, a new move starts."""
        self.scenario.replace(target_bits=target_bits).check_range(self.sim.linkage)
        f, s = self._f, self._s
        if vmax_bits_s is not None or vmax_down_bits_s is not None:
            if self._spec is None:
                raise ConfigError("vmax_bits_s needs a loop with a trajectory")
            new = {}
            for name, v in (("vmax_bits_s", vmax_bits_s), ("vmax_down_bits_s", vmax_down_bits_s)):
                if v is None:
                    continue
                if not (is_number(v) and 0 < v <= 1e5):
                    raise ConfigError(f"{name} must be within 0..1e5, got {v!r}")
                new[name] = float(v)
            old = self._spec
            if old.shape == "scurve" and vmax_down_bits_s is None and old.vmax_down_bits_s:
                ratio = new["vmax_bits_s"] / old.vmax_bits_s
                new["vmax_down_bits_s"] = old.vmax_down_bits_s * ratio
            self._spec = replace(old, **new)  # validates (vmax_down needs an S-curve)
            f[P.VMAX_BITS_S] = self._spec.vmax_bits_s
            if self._spec.shape == "scurve":
                f[P.SC_VMAX_DOWN] = self._spec.scurve().vmax_down
        target = float(target_bits)
        if f[P.TRAJECTORY] == 3 and s[S.TRAJ_DONE] == 0.0 and math.isnan(s[S.STALLED_AT_S]):
            # an S-curve in motion is retargeted, not restarted (as the firmware's
            # vsat_loop_retarget): the plan goes on from its speed, the controller keeps its state
            f[P.TARGET_BITS] = target
            a = NS + int(f[P.SC_OFF])
            scurve_retarget(s[a : a + STATE_HEAD + int(f[P.SC_N])], target, f[P.FIXED] != 0)
            return
        f[P.TARGET_BITS] = target
        s[_CONTROLLER_STATE] = 0.0
        s[S.STALLED_AT_S] = s[S.LAST_MEAS] = math.nan
        s[S.LAST_CHANGE_S] = self.time_s
        if self._spec is not None:
            here = self.position_bits
            s[S.TRAJ_POS], s[S.TRAJ_VEL], s[S.TRAJ_ACC] = here, 0.0, 0.0
            s[S.TRAJ_DONE] = 1.0 if abs(target - here) == 0.0 else 0.0
            grid = self.T if self.scenario.controller.fixed_point else None
            f[P.THESIS_STOP_BITS] = thesis_stop_bits(self._spec, here, target, grid)
        K.reference_reset(f, s, self.position_bits, target)

    def stop(self) -> float:
        """Decelerate to rest; returns the stop target [BITS] (clamped to the operating range)."""
        lo, hi = (x * self._f[P.BITS_PER_M] for x in self.sim.linkage.operating_stroke_range_m)
        tr = self.trajectory
        f = self._f
        if tr is not None and not tr.done:
            if f[P.TRAJECTORY] == 3:  # the S-curve: where its inner generator can stop
                a = NS + int(f[P.SC_OFF])
                sc = self._s[a : a + STATE_HEAD + int(f[P.SC_N])]
                fixed = f[P.FIXED] != 0
                stop_at = float(scurve_stop_target(sc, f[P.ACCEL_BITS_S2], self.T, fixed))
                stop_at = float(min(max(stop_at, lo), hi))
                scurve_retarget(sc, stop_at, fixed)  # it keeps its target in its memory
            else:
                v, d = tr.velocity, float(f[P.DECEL_BITS_S2])
                stop_at = tr.position + math.copysign(v * v / (2 * d), v) if v else tr.position
                stop_at = float(min(max(stop_at, lo), hi))
            f[P.TARGET_BITS] = stop_at
            return stop_at
        here = float(min(max(self.position_bits, lo), hi))
        self.command(here)
        return here

    def metrics(self) -> StepMetrics:
        """The step metrics of the periods run so far (a loop made with ``run=True``, after
        its scenario's duration: those of ``Simulator.run``)."""
        K.metric_finish(self._f, self._s, self._out[0])
        m = {name: float(self._out[0, j]) for j, name in enumerate(METRIC_NAMES)}
        return StepMetrics(settling_band_pct=float(self._f[P.BAND_PCT]), **m)

    # --- one period --------------------------------------------------------------------------
    def step(self, u_bits: float | None = None) -> LoopSample:
        """Advance one controller period; returns its signals.

        ``u_bits`` (an external controller, e.g. the firmware on an emulated MCU): this
        period's controller output [PWM bits] instead of the loop's control law; the stall
        stop, integer PWM, saturation, delay, current limit, correction gain and the plant act
        on it as on the law's output (the law's state does not advance)."""
        if u_bits is None:
            K.run_rows(self._F, self._S, self._fext, self._out, self._sig, 1, True, False)
        else:
            if not (is_number(u_bits) and abs(u_bits) <= 1e9):
                raise ConfigError(f"u_bits must be a finite number within +/-1e9, got {u_bits!r}")
            K.step_external(self._F, self._S, self._fext, self._sig, float(u_bits))
        v = self._sig[0, :, 0].tolist()
        for i in _BOOL:
            v[i] = v[i] != 0.0
        return LoopSample._make(v)


class Simulator:
    """Reusable simulator for one profile (caches the linkage and plant models).

    Parameters
    ----------
    profile : Profile, optional
        The antenna profile (default: the built-in one, :func:`load_profile`).

    Attributes
    ----------
    profile : Profile
    linkage : ElevationLinkage
        The profile's linkage.
    """

    def __init__(self, profile: Profile | None = None):
        self.profile = profile or load_profile()
        self.linkage = ElevationLinkage(self.profile)
        self._plants: dict = {}

    def plant(self, kind: str):
        """The plant model of ``kind`` for this profile (made once, then cached).

        Parameters
        ----------
        kind : {"actuator", "linearized", "nonlinear", "flexible"}
            The plant model.

        Returns
        -------
        PlantModel

        Raises
        ------
        ConfigError
            An unknown ``kind``.
        """
        if kind not in self._plants:
            self._plants[kind] = make_plant(kind, self.profile, self.linkage)
        return self._plants[kind]

    def loop(self, scenario: Scenario, *, run: bool = False) -> ClosedLoop:
        """A :class:`ClosedLoop` to advance by hand, one controller period per ``step()`` (real
        time, interactive use).

        Parameters
        ----------
        scenario : Scenario
            The configuration; its start is the initial position.
        run : bool, optional
            One run of the scenario's duration, whose :meth:`ClosedLoop.metrics` are the run's
            (default False: unbounded).

        Returns
        -------
        ClosedLoop
        """
        return ClosedLoop(self, scenario, run=run)

    def run(
        self,
        scenario: Scenario,
        *,
        band_pct: float = 2.0,
        rise_limits: tuple[float, float] = (0.1, 0.9),
        residual_window_s: float = 2.0,
        band_deg: float | None = None,
    ) -> SimResult:
        """Simulate ``scenario`` for its duration and compute the step metrics.

        Parameters
        ----------
        scenario : Scenario
            The move; start and target must lie in the operating range.
        band_pct : float, optional
            The relative settling band, % of the move (0..50, exclusive of 0; default 2); never
            narrower than 0.5 BITS.
        rise_limits : (float, float), optional
            The rise time's fractions of the move, 0 <= lo < hi <= 1 (default 0.1, 0.9).
        residual_window_s : float, optional
            The final window of the residual oscillation and deflection [s] (0..3600; default 2).
        band_deg : float, optional
            The absolute settling band [deg] (0..10, exclusive of 0) of ``settling_abs_s``;
            default None: the profile's ``[loop].band_deg``.

        Returns
        -------
        SimResult

        Raises
        ------
        OutOfRangeError
            The start or the target lies outside the operating range.
        ConfigError
            A metric setting out of its range.
        """
        band_deg = self.profile.loop.band_deg if band_deg is None else band_deg
        table = pack_scenarios([scenario], self.profile)
        out, ser = run_table(
            table,
            band_pct=band_pct,
            rise_limits=rise_limits,
            residual_window_s=residual_window_s,
            band_deg=band_deg,
            series=True,
            workers=1,
        )
        m = {name: float(out[0, j]) for j, name in enumerate(METRIC_NAMES)}
        metrics = StepMetrics.from_kernel(m, band_pct, band_deg)
        res = SimResult.from_signals(scenario, ser[0], metrics, self.linkage)
        bound = move_bound(scenario, self.profile, band_deg=band_deg)
        return replace(res, time_optimal_s=bound.rest_s, time_optimal_band_s=bound.band_s)

    def run_until_settled(self, scenario: Scenario, **kw) -> SimResult:
        """Run for the planned move plus the settle window, extended (doubling) until the run ends
        settled (in its band for the last ``SETTLED_HOLD_S``, 2 s) or ``MAX_AUTO_DURATION_S``
        (120 s) is reached; an unsettled result says so (``settled`` false).  The scenario's own
        ``duration_s`` is ignored.

        Parameters
        ----------
        scenario : Scenario
            The move.
        **kw
            The metric settings of :meth:`run` (band_pct, rise_limits, residual_window_s,
            band_deg).

        Returns
        -------
        SimResult
            The last run (its ``scenario.duration_s`` is the duration used).
        """
        from .defaults import MAX_AUTO_DURATION_S, SETTLED_HOLD_S, auto_duration_s

        d = auto_duration_s(scenario, self.profile.controller.period_s, self.profile)
        while True:
            res = self.run(scenario.replace(duration_s=d), **kw)
            st = res.metrics.settling_time_s
            if (st == st and d - st >= SETTLED_HOLD_S) or d >= MAX_AUTO_DURATION_S:
                return res
            d = min(2.0 * d, MAX_AUTO_DURATION_S)


def simulate(
    scenario: Scenario,
    profile: Profile | None = None,
    *,
    band_pct: float = 2.0,
    rise_limits: tuple[float, float] = (0.1, 0.9),
    residual_window_s: float = 2.0,
    band_deg: float | None = None,
) -> SimResult:
    """Simulate one closed-loop move of the elevation axis and compute its step metrics.

    A shortcut for ``Simulator(profile).run(scenario, ...)``: the scenario runs for its
    ``duration_s`` (use :meth:`Simulator.run_until_settled` to extend it until it settles).
    Build a new :class:`Simulator` once and call :meth:`Simulator.run` to simulate many moves
    on one profile.

    Parameters
    ----------
    scenario : Scenario
        The move: start and target [BITS], controller, trajectory, plant model, hardware
        effects, disturbances and duration [s].  Start and target must lie in the
        profile's operating range (:meth:`Scenario.check_range`).
    profile : Profile, optional
        The antenna profile; default: the built-in profile (:func:`load_profile`).
    band_pct : float, optional
        The relative settling band, in % of the move (0 < band_pct <= 50; default 2 %); the
        band is never narrower than 0.5 BITS.  Sets ``metrics.settling_time_s``,
        ``metrics.settled`` and ``metrics.steady_state_error_bits``.
    rise_limits : (float, float), optional
        The rise time is measured from ``lo`` to ``hi`` of the move (fractions, 0 <= lo < hi
        <= 1; default 0.1, 0.9).
    residual_window_s : float, optional
        The window at the end of the run over which the residual oscillation
        (peak-to-peak [BITS]) and the feedhorn deflection [mm] are measured (0..3600 s;
        default 2 s).
    band_deg : float, optional
        The absolute settling band in elevation [deg] (0 < band_deg <= 10), converted to
        BITS at the target; sets ``metrics.settling_abs_s``.  Default (None): the profile's
        ``[loop].band_deg`` (0.1 deg in the built-in profile).

    Returns
    -------
    SimResult
        The time series (one sample per controller period) and the step metrics
        (:class:`~vsatctl.sim.run.result.StepMetrics`, NaN where not reached), with the move's
        time-optimal bound ``time_optimal_s`` [s].

    Raises
    ------
    OutOfRangeError
        The start or the target lies outside the profile's operating range.
    ConfigError
        A metric setting is out of its range, or a plant parameter of the scenario is
        unknown.

    See Also
    --------
    Simulator.run, Simulator.run_until_settled, simulate_batch

    Examples
    --------
    The thesis's tuned loop (PI Kp 2.4, Ki 5, a V = A = 350 trapezoid) from 1000 to 4000
    BITS, on the built-in profile's hardware:

    >>> from vsatctl import Scenario, load_profile, resolve_loop, simulate
    >>> thesis = resolve_loop(load_profile(), "thesis")
    >>> res = simulate(Scenario.from_loop(thesis, start_bits=1000, target_bits=4000))
    >>> res.metrics.settled
    True
    >>> round(res.metrics.settling_time_s, 2)  # into +-2 % of the move [s]
    8.91
    >>> round(res.metrics.settling_abs_s, 2)  # into +-0.1 deg [s]
    10.44

    A tighter absolute band [deg]:

    >>> tight = simulate(res.scenario, band_deg=0.02)
    >>> round(tight.metrics.settling_abs_s, 2)
    10.79
    """
    return Simulator(profile).run(
        scenario,
        band_pct=band_pct,
        rise_limits=rise_limits,
        residual_window_s=residual_window_s,
        band_deg=band_deg,
    )


__all__ = ["ClosedLoop", "LoopSample", "Simulator", "context_for", "simulate"]
