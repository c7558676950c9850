"""What ``vsatctl tune`` searches: one table of dimensions, and the loop a point of it makes.

Each :class:`Dim` names one setting: a selector of the loop's structure (``controller`` kind,
``trajectory`` shape, ``anti_windup`` mode, ``shaper`` kind) or one field of
:class:`~vsatctl.control.pid.ControllerSpec`, :class:`~vsatctl.control.trajectory.TrajectorySpec`
or :class:`~vsatctl.control.shaper.ShaperSpec` (optionally one element of a tuple field, e.g.
the low-pass filter's corner ``lpf[0]``, or a fraction of another row, e.g. the S-curve's down
speed as a fraction of its up speed), with its range and the structures it applies to.  The
choices come from the blocks' own registries (controller kinds, trajectory shapes, anti-windup
modes, shaper kinds) and every field a row sets is one of ``vsatctl simulate``'s loop options
(:data:`vsatctl.loop.LOOP_OPTIONS`), checked at import.  :func:`loop_from_params` passes
every value to the spec field the row names, and :func:`params_from_loop` is its inverse (how
a known loop is enqueued as a trial).

The limits that depend on the antenna come from the profile (:func:`search_space`): the top
speeds of the S-curve and trapezoid are what the saturated actuator can reach
(:class:`~vsatctl.plant.time_optimal.ActuatorLimits`), the S-curve's jerk keeps its averaging
window N = ceil(A / (J T)) within :data:`MAX_SCURVE_WINDOW` periods at the highest acceleration,
and the shaper's frequency is the profile's identified feedhorn mode (the spread does not vary
the mode, so there is nothing to gain by moving it; its damping ratio is searched, which widens
or narrows the shaper's robustness notch).  The correction gain and every other hardware effect
are the hardware's, not tuned: they come from the loop's ``effects`` (:data:`DESIGN_EFFECTS`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from ..control.antiwindup import MODES as ANTI_WINDUP_MODES
from ..control.pid import ControllerSpec
from ..control.shaper import KINDS as SHAPER_KINDS
from ..control.shaper import ShaperSpec
from ..control.trajectory import SHAPES, TrajectorySpec
from ..errors import ConfigError
from ..loop import LOOP_OPTIONS, ResolvedLoop, resolve_loop
from ..plant.effects import HardwareEffects
from ..plant.time_optimal import ActuatorLimits
from ..profile import Profile, load_profile
from ..sim.montecarlo.sweep import MC_EFFECTS

PI_KINDS = ("pi", "pid", "pi-notch", "pid-lpf")
D_KINDS = ("pid", "pid-lpf")


@dataclass(frozen=True)
class Dim:
    """One dimension of the search.

    name : the parameter's name in the trials (unique).
    target : "controller" / "trajectory" / "shaper" (a field of that spec) or "loop" (a
        selector of the loop's structure, read by :func:`loop_from_params`).
    low, high, log : a float range (log-uniform when ``log``); or ``choices`` for a selector.
    requires : ``((selector, allowed values), ...)``: the row applies only when every named
        selector (a "loop" row, sampled before it) has one of the allowed values.
    field, index : the spec field it sets (default ``name``), and the element of a tuple field.
    per : the value is this fraction of row ``per``'s value (rounded to 0.01, the firmware's
        unit of speed), e.g. the S-curve's down speed per its up speed.
    """

    name: str
    target: str
    low: float | None = None
    high: float | None = None
    log: bool = False
    choices: tuple | None = None
    requires: tuple[tuple[str, tuple], ...] = ()
    field: str | None = None
    index: int | None = None
    per: str | None = None

    def applies(self, selected: Mapping[str, object]) -> bool:
        return all(selected.get(name) in allowed for name, allowed in self.requires)

    def to_dict(self) -> dict:
        d: dict = {"name": self.name, "target": self.target}
        if self.choices is not None:
            d["choices"] = list(self.choices)
        else:
            d.update(low=self.low, high=self.high, log=self.log)
        if self.per is not None:
            d["per"] = self.per
        if self.requires:
            d["requires"] = {name: list(allowed) for name, allowed in self.requires}
        return d


_PI = (("controller", PI_KINDS),)
_TRAJ = (("trajectory", SHAPES),)
_TRAPEZOID = (("trajectory", ("trapezoid",)),)
_SCURVE = (("trajectory", ("scurve",)),)
_SHAPED = (("shaper", SHAPER_KINDS),)

#: the longest S-curve averaging window the search may give (periods): at T = 0.01 s, 0.64 s
#: added to a move, and 64 floats of the loop's state (the kernel's and the firmware's RAM)
MAX_SCURVE_WINDOW = 64
#: the acceleration range of the trajectories [BITS/s^2]
ACCEL_RANGE = (100.0, 3000.0)
#: the lowest trajectory top speed searched [BITS/s]
VMAX_LOW = 150.0
#: the S-curve's down speed per its up speed: the lowest fraction searched
VMAX_DOWN_RATIO_LOW = 0.7
#: the S-curve governor's lead [BITS] and deceleration [BITS/s^2]: the ranges searched
GOVERNOR_RANGE_BITS = (2.0, 200.0)
GOVERNOR_DECEL_RANGE = (20.0, 2000.0)
#: the S-curve's speed margin below the actuator's top speed at the reading: the range searched
SPEED_MARGIN_RANGE = (0.1, 0.4)
#: the shaper's damping ratio: the range searched (the identified feedhorn's is 0.0133)
SHAPER_ZETA_RANGE = (0.005, 0.12)

#: the hardware effects of every candidate: every effect of the sweep (saturation, current
#: limit, dead zone, friction, integer PWM and counts, gravity through the linkage, correction
#: 1.5) and the one-period computational delay of the firmware
DESIGN_EFFECTS: HardwareEffects = MC_EFFECTS.replace(delay=True)


def search_space(profile: Profile | None = None) -> tuple[Dim, ...]:
    """The search space for ``profile`` (default: the built-in SF1200).

    Selectors ("loop" rows) come first: the other rows depend on them.  ``anti_windup``
    "clamp-sum" is the thesis's accumulated-error limit (``acc_limit``); "conditional" and
    "back-calculation" limit the integral's contribution (issue 14); the trajectory
    feed-forward gain is searched from 0 (off).  The trajectory is none, the thesis's trapezoid
    or the S-curve; the top speed is at most what the saturated actuator reaches moving up,
    the S-curve's down speed a fraction of it that never exceeds the actuator's top speed
    moving down; the jerk keeps the S-curve's window within :data:`MAX_SCURVE_WINDOW` periods
    at the highest acceleration (and reaches N = 1, a trapezoid, at the top).  The shaper's
    frequency is the profile's feedhorn mode (:meth:`ShaperSpec.from_profile`).
    """
    prof = profile or load_profile()
    period = prof.controller.period_s
    act = ActuatorLimits.from_profile(prof, correction=DESIGN_EFFECTS.correction)
    v_up, v_down = act.speeds(+1.0)[0], act.speeds(-1.0)[0]
    a_lo, a_hi = ACCEL_RANGE
    return (
        Dim("controller", "loop", choices=PI_KINDS),
        Dim("trajectory", "loop", choices=(*SHAPES, "none")),
        Dim("anti_windup", "loop", choices=tuple(ANTI_WINDUP_MODES), requires=_PI),
        Dim("shaper", "loop", choices=("none", *SHAPER_KINDS)),
        Dim("kp", "controller", 0.5, 20.0, log=True, requires=_PI),
        Dim("feedforward", "controller", 0.0, 1.5, requires=_PI),
        Dim("ki", "controller", 0.05, 30.0, log=True, requires=_PI),
        Dim("kd", "controller", 0.005, 2.0, log=True, requires=(("controller", D_KINDS),)),
        Dim(
            "acc_limit",
            "controller",
            20.0,
            20000.0,
            log=True,
            requires=(*_PI, ("anti_windup", ("clamp-sum",))),
        ),
        Dim(
            "lpf_wc_rad_s",
            "controller",
            10.0,
            300.0,
            log=True,
            requires=(("controller", ("pid-lpf",)),),
            field="lpf",
            index=0,
        ),
        Dim("vmax_bits_s", "trajectory", VMAX_LOW, v_up, requires=_TRAJ),
        Dim("accel_bits_s2", "trajectory", a_lo, a_hi, log=True, requires=_TRAJ),
        Dim("decel_bits_s2", "trajectory", a_lo, a_hi, log=True, requires=_TRAPEZOID),
        Dim(
            "jerk_bits_s3",
            "trajectory",
            a_hi / (MAX_SCURVE_WINDOW * period),
            a_hi / period,
            log=True,
            requires=_SCURVE,
        ),
        Dim(
            "vmax_down_ratio",
            "trajectory",
            VMAX_DOWN_RATIO_LOW,
            v_down / v_up,  # the actuator is faster moving down (its smaller dead zone)
            requires=_SCURVE,
            field="vmax_down_bits_s",
            per="vmax_bits_s",
        ),
        # the S-curve's following-error governor: from a lead of a few BITS (slows the plan
        # as soon as the drive lags) to one it practically never reaches
        Dim("governor_bits", "trajectory", *GOVERNOR_RANGE_BITS, log=True, requires=_SCURVE),
        Dim("governor_decel_bits_s2", "trajectory", *GOVERNOR_DECEL_RANGE, log=True,
            requires=_SCURVE),  # fmt: skip
        # the plan below the actuator's top speed at the reading (issue 24): a tenth (an
        # actuator close to nominal) to 0.4 (one 20 % weak under a heavy load)
        Dim("speed_margin", "trajectory", *SPEED_MARGIN_RANGE, requires=_SCURVE),
        Dim("shaper_zeta", "shaper", *SHAPER_ZETA_RANGE, log=True, requires=_SHAPED, field="zeta"),
    )


#: the spec each "controller" / "trajectory" / "shaper" row sets
_OWNERS = {"controller": ControllerSpec, "trajectory": TrajectorySpec, "shaper": ShaperSpec}


def _check_fields(space: tuple[Dim, ...]) -> None:
    """Every field a row sets is a loop option of ``vsatctl simulate`` (one definition of the
    loop's settings; a renamed field fails at import, not at run time)."""
    options = {(o.owner, o.field) for o in LOOP_OPTIONS}
    for d in space:
        if d.target == "loop":
            continue
        if (_OWNERS[d.target], d.field or d.name) not in options:
            raise AssertionError(f"search row {d.name}: {d.target}.{d.field or d.name} is not a "
                                 "loop option")  # fmt: skip


#: The search space of the built-in profile.
SEARCH_SPACE: tuple[Dim, ...] = search_space()
_check_fields(SEARCH_SPACE)


def design_loop(
    controller: ControllerSpec,
    trajectory: TrajectorySpec | None,
    *,
    plant: str = "nonlinear",
    effects: HardwareEffects = DESIGN_EFFECTS,
    shaper: ShaperSpec | None = None,
    profile: Profile | None = None,
) -> ResolvedLoop:
    """A closed loop under test (a :class:`~vsatctl.loop.ResolvedLoop`): the design's plant
    and hardware effects (the correction gain is hardware: never tuned) unless given; the
    period and fixed-point scale of ``profile`` (default: the built-in)."""
    c = (profile or load_profile()).controller
    return ResolvedLoop(controller, trajectory, plant=plant, effects=effects, shaper=shaper,
                        period_s=c.period_s, scale=c.fixed_point_scale, base="design")  # fmt: skip


def _selected(params: Mapping[str, object], space: tuple[Dim, ...]) -> dict:
    return {d.name: params.get(d.name, d.choices[0]) for d in space if d.target == "loop"}


def loop_from_params(
    params: Mapping[str, object],
    *,
    space: tuple[Dim, ...] = SEARCH_SPACE,
    plant: str = "nonlinear",
    effects: HardwareEffects = DESIGN_EFFECTS,
    profile: Profile | None = None,
) -> ResolvedLoop:
    """The loop a point of the search space describes (values of rows that do not apply to
    the chosen structure are ignored; unknown names are errors).  The shaper's mode is the
    feedhorn's of ``profile`` (default: the built-in) unless the point sets it."""
    names = {d.name for d in space}
    unknown = set(params) - names
    if unknown:
        raise ConfigError(
            f"unknown tuning parameter(s) {', '.join(sorted(unknown))}; valid: "
            f"{', '.join(sorted(names))}"
        )
    selected = _selected(params, space)
    kind = str(selected.get("controller", "pi"))
    shape = str(selected.get("trajectory", "trapezoid"))
    ctrl: dict = {"kind": kind}
    out_of: dict[str, dict] = {"controller": ctrl, "trajectory": {}, "shaper": {}}
    defaults = ControllerSpec(kind)
    for d in space:
        if d.target == "loop" or d.name not in params or not d.applies(selected):
            continue
        value = float(params[d.name])
        if d.per is not None:
            value = round(value * float(params[d.per]), 2)
        out = out_of[d.target]
        fld = d.field or d.name
        if d.index is None:
            out[fld] = value
        else:
            seq = list(out.get(fld) or getattr(defaults, fld))
            seq[d.index] = value
            out[fld] = tuple(seq)
    aw = selected.get("anti_windup")
    if aw is not None and any(d.name == "anti_windup" and d.applies(selected) for d in space):
        ctrl["anti_windup"] = str(aw)
    trajectory = TrajectorySpec(shape=shape, **out_of["trajectory"]) if shape != "none" else None
    sk = str(selected.get("shaper", "none"))
    shaper = (
        None
        if sk == "none"
        else ShaperSpec.from_profile(profile or load_profile(), sk, **out_of["shaper"])
    )
    return design_loop(ControllerSpec(**ctrl), trajectory, plant=plant, effects=effects,
                       shaper=shaper, profile=profile)  # fmt: skip


def params_from_loop(loop: ResolvedLoop, *, space: tuple[Dim, ...] = SEARCH_SPACE) -> dict:
    """The point of the search space that describes ``loop`` (the inverse of
    :func:`loop_from_params` for a loop the space can describe: how a known loop is enqueued
    as a trial).  Settings the space does not search (the shaper's frequency, the plant, the
    effects) are left out; a value outside a row's range is kept (Optuna evaluates it as
    given)."""
    c, tr, sh = loop.controller, loop.trajectory, loop.shaper
    select = {
        "controller": c.kind,
        "trajectory": "none" if tr is None else tr.shape,
        "anti_windup": c.anti_windup,
        "shaper": "none" if sh is None else sh.kind,
    }
    specs = {"controller": c, "trajectory": tr, "shaper": sh}
    params: dict = {}
    for d in space:
        if not d.applies(params):
            continue
        if d.target == "loop":
            params[d.name] = select[d.name]
            continue
        value = getattr(specs[d.target], d.field or d.name)
        if d.index is not None and value is not None:
            value = value[d.index]
        if d.per is not None:
            base = params.get(d.per)
            value = (base if value is None else value) / base  # None: the same as the base
        if value is not None:
            params[d.name] = float(value)
    return params


#: the thesis's tuned loop as a point of the search space (enqueued as the first trial)
BASELINE_PARAMS = {
    "controller": "pi",
    "trajectory": "trapezoid",
    "anti_windup": "none",
    "shaper": "none",
    "kp": 2.4,
    "feedforward": 0.0,
    "ki": 5.0,
    "vmax_bits_s": 350.0,
    "accel_bits_s2": 350.0,
    "decel_bits_s2": 350.0,
}
#: the thesis's tuned loop (PI 2.4/5, trapezoid 350/350) on the design plant; the sweep's
#: default loop (MC_CONTROLLER, MC_TRAJECTORY) with the deceleration spelt out
BASELINE = loop_from_params(BASELINE_PARAMS)

#: The beyond-PI loop (issue 14: trajectory feed-forward, conditional integration, the
#: S-curve with a slower down speed, an MZV shaper on the feedhorn mode with a widened
#: damping ratio) as a point of the search space: PI 16/10, FF 1, S-curve 500 (460 down) /
#: 2000 / J 8000, MZV zeta 0.05.  Measured: 0 of 10 000 default Monte-Carlo runs fail with
#: every effect and the delay; with the down speed at 540 (the actuator's top speed down)
#: 3.58 % overshoot on long down moves that saturate.  The one definition: the report and the
#: tune take :func:`beyond_pi_loop`, which prefers the profile's ``[loop]`` when it has these
#: blocks.
BEYOND_PI_PARAMS = {
    # issue 24: planned 20 % below the actuator's top speed at the reading, its governor at a
    # 3-BITS lead (800 BITS/s^2); the vmax limits are the nominal top speeds
    "controller": "pi",
    "trajectory": "scurve",
    "anti_windup": "conditional",
    "shaper": "mzv",
    "kp": 16.0,
    "feedforward": 1.0,
    "ki": 10.0,
    "vmax_bits_s": 500.0,
    "accel_bits_s2": 2000.0,
    "jerk_bits_s3": 8000.0,
    "vmax_down_ratio": 1.08,
    "governor_bits": 3.0,
    "governor_decel_bits_s2": 800.0,
    "speed_margin": 0.2,
    "shaper_zeta": 0.05,
}


def profile_loop(profile: Profile, *, plant: str = "nonlinear") -> ResolvedLoop:
    """The profile's resolved ``[loop]`` as a design loop on ``plant`` with the design's
    effects (:data:`DESIGN_EFFECTS`: every candidate is judged on the same hardware)."""
    return resolve_loop(profile).replace(plant=plant, effects=DESIGN_EFFECTS)


def beyond_pi_loop(profile: Profile | None = None, *, plant: str = "nonlinear") -> ResolvedLoop:
    """The beyond-PI loop: the profile's ``[loop]`` when it has a beyond-PI block
    (:meth:`ResolvedLoop.has_beyond_pi`), else :data:`BEYOND_PI_PARAMS`."""
    prof = profile or load_profile()
    own = profile_loop(prof, plant=plant)
    if own.has_beyond_pi():
        return own
    return loop_from_params(BEYOND_PI_PARAMS, plant=plant, profile=prof)


__all__ = [
    "BASELINE",
    "BASELINE_PARAMS",
    "BEYOND_PI_PARAMS",
    "DESIGN_EFFECTS",
    "MAX_SCURVE_WINDOW",
    "SEARCH_SPACE",
    "Dim",
    "design_loop",
    "beyond_pi_loop",
    "loop_from_params",
    "params_from_loop",
    "profile_loop",
    "search_space",
]
