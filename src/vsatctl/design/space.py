"""What ``vsatctl tune`` searches: one table of dimensions, and the loop a point of it makes.

Each :class:`Dim` names one setting: a selector of the loop's structure (``controller`` kind,
``trajectory`` on/off) or one field of :class:`~vsatctl.control.pid.ControllerSpec` or
:class:`~vsatctl.control.trajectory.TrajectorySpec` (optionally one element of a tuple field,
e.g. the low-pass filter's corner ``lpf[0]``), with its range and the controller kinds it
applies to.  A new block (feed-forward gain, anti-windup mode, S-curve jerk, input shaper)
joins the search by adding its rows to :data:`SEARCH_SPACE`: :func:`loop_from_params` passes
every value to the spec field the row names.  The correction gain and every other hardware
effect are the hardware's, not tuned: they come from the loop's ``effects``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from ..control.pid import ControllerSpec
from ..control.trajectory import TrajectorySpec
from ..errors import ConfigError
from ..plant.effects import HardwareEffects
from ..sim.montecarlo import MC_EFFECTS
from ..sim.scenario import Scenario

PI_KINDS = ("pi", "pid", "pi-notch", "pid-lpf")
D_KINDS = ("pid", "pid-lpf")


@dataclass(frozen=True)
class Dim:
    """One dimension of the search.

    name : the parameter's name in the trials (unique).
    target : "controller" / "trajectory" (a field of that spec) or "loop" (a selector of the
        loop's structure, read by :func:`loop_from_params`).
    low, high, log : a float range (log-uniform when ``log``); or ``choices`` for a selector.
    requires : ``((selector, allowed values), ...)``: the row applies only when every named
        selector (a "loop" row, sampled before it) has one of the allowed values.
    field, index : the spec field it sets (default ``name``), and the element of a tuple field.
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

    def applies(self, selected: Mapping[str, object]) -> bool:
        return all(selected.get(name) in allowed for name, allowed in self.requires)

    def to_dict(self) -> dict:
        d: dict = {"name": self.name, "target": self.target}
        if self.choices is not None:
            d["choices"] = list(self.choices)
        else:
            d.update(low=self.low, high=self.high, log=self.log)
        if self.requires:
            d["requires"] = {name: list(allowed) for name, allowed in self.requires}
        return d


_PI = (("controller", PI_KINDS),)
_TRAJ = (("trajectory", ("trapezoid",)),)

#: The search space.  Selectors ("loop" rows) come first: the other rows depend on them.
#: ``anti_windup`` "clamp-sum" is the thesis's accumulated-error limit (``acc_limit``);
#: "conditional" and "back-calculation" limit the integral's contribution (issue 14), and the
#: trajectory feed-forward gain is searched from 0 (off).  The S-curve and the input shapers
#: are not searched yet (their rows join here).
SEARCH_SPACE: tuple[Dim, ...] = (
    Dim("controller", "loop", choices=PI_KINDS),
    Dim("trajectory", "loop", choices=("trapezoid", "none")),
    Dim(
        "anti_windup",
        "loop",
        choices=("none", "clamp-sum", "conditional", "back-calculation"),
        requires=_PI,
    ),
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
    Dim("vmax_bits_s", "trajectory", 150.0, 600.0, requires=_TRAJ),
    Dim("accel_bits_s2", "trajectory", 100.0, 3000.0, log=True, requires=_TRAJ),
    Dim("decel_bits_s2", "trajectory", 100.0, 3000.0, log=True, requires=_TRAJ),
)


@dataclass(frozen=True)
class Loop:
    """A closed loop under test: controller, trajectory (None: a step), plant and the
    hardware effects (the correction gain is hardware: never tuned)."""

    controller: ControllerSpec
    trajectory: TrajectorySpec | None
    plant: str = "nonlinear"
    effects: HardwareEffects = MC_EFFECTS

    def scenario(self, **kw) -> Scenario:
        return Scenario(
            controller=self.controller,
            trajectory=self.trajectory,
            plant=self.plant,
            effects=self.effects,
            **kw,
        )

    def label(self) -> str:
        tr = self.trajectory
        traj = (
            "no trajectory"
            if tr is None
            else f"trapezoid {tr.vmax_bits_s:.4g}/{tr.accel_bits_s2:.4g}/{tr.decel:.4g}"
        )
        return f"{self.controller.label()}, {traj}"

    def to_dict(self) -> dict:
        """Every setting, with the field names of ControllerSpec, TrajectorySpec and
        HardwareEffects."""
        return {
            "controller": self.controller.to_dict(),
            "trajectory": None if self.trajectory is None else self.trajectory.to_dict(),
            "plant": self.plant,
            "effects": self.effects.to_dict(),
        }


def loop_from_params(
    params: Mapping[str, object],
    *,
    space: tuple[Dim, ...] = SEARCH_SPACE,
    plant: str = "nonlinear",
    effects: HardwareEffects = MC_EFFECTS,
) -> Loop:
    """The loop a point of the search space describes (values of rows that do not apply to
    the chosen structure are ignored; unknown names are errors)."""
    names = {d.name for d in space}
    unknown = set(params) - names
    if unknown:
        raise ConfigError(
            f"unknown tuning parameter(s) {', '.join(sorted(unknown))}; valid: "
            f"{', '.join(sorted(names))}"
        )
    selected = {d.name: params.get(d.name, d.choices[0]) for d in space if d.target == "loop"}
    kind = str(selected.get("controller", "pi"))
    has_tr = selected.get("trajectory", "trapezoid") != "none"
    ctrl: dict = {"kind": kind}
    traj: dict = {}
    defaults = ControllerSpec(kind)
    for d in space:
        if d.target == "loop" or d.name not in params or not d.applies(selected):
            continue
        value = float(params[d.name])
        out = ctrl if d.target == "controller" else traj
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
    trajectory = TrajectorySpec(**traj) if has_tr else None
    return Loop(ControllerSpec(**ctrl), trajectory, plant=plant, effects=effects)


#: the thesis's tuned loop as a point of the search space (enqueued as the first trial)
BASELINE_PARAMS = {
    "controller": "pi",
    "trajectory": "trapezoid",
    "kp": 2.4,
    "ki": 5.0,
    "anti_windup": "none",
    "feedforward": 0.0,
    "vmax_bits_s": 350.0,
    "accel_bits_s2": 350.0,
    "decel_bits_s2": 350.0,
}
#: the thesis's tuned loop (PI 2.4/5, trapezoid 350/350) on the Monte-Carlo's plant; equal to
#: the sweep's default loop (MC_CONTROLLER, MC_TRAJECTORY) with the deceleration spelt out
BASELINE = loop_from_params(BASELINE_PARAMS)


__all__ = [
    "BASELINE",
    "BASELINE_PARAMS",
    "SEARCH_SPACE",
    "Dim",
    "Loop",
    "loop_from_params",
]
