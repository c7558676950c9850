"""One set of defaults (issue 13): every command's closed loop comes from the profile's
``[loop]`` (simulate, montecarlo, point --simulate, serve), as flat loop options
(:mod:`.options`) under the ones the user gave.

Rules, so that an override means what it says:

* ``--controller`` of another kind than the profile's drops the profile's gains (the kind's
  thesis gains apply, as ControllerSpec documents);
* ``--trajectory none`` drops the trapezoid's speeds;
* ``--ideal`` turns every hardware effect off (the profile's switches and gravity are not
  applied; its correction gain still is);
* ``--untuned`` (``untuned = true``) takes none of the profile's loop: the library's plain
  defaults (PI with the thesis's gains, no trajectory, correction 1.0, gravity off).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..profile import Profile
from .scenario import Scenario

_GAINS = ("kp", "ki", "kd", "acc_limit", "lead", "notch", "notch_poles", "lpf")
_SWITCHES = ("saturation", "current_limit", "deadzone", "friction", "integer_pwm",
             "integer_bits", "delay")  # fmt: skip


def loop_defaults(profile: Profile, given: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The profile's ``[loop]`` as flat loop options, for the options in ``given`` to
    override (see the module's rules); ``given`` with ``untuned`` true gives ``{}``."""
    given = given or {}
    if given.get("untuned"):
        return {}
    lp = profile.loop
    out: dict[str, Any] = {"controller": lp.controller, "plant": lp.plant}
    if given.get("controller", lp.controller) == lp.controller:
        for k in _GAINS:
            v = getattr(lp, k)
            if v is not None:
                out[k] = list(v) if isinstance(v, tuple) else v
        if lp.fixed_point:
            out["fixed_point"] = True
    out["trajectory"] = lp.trajectory
    if lp.trajectory == "trapezoid" and given.get("trajectory", "trapezoid") == "trapezoid":
        out |= {"vmax": lp.vmax_bits_s, "accel": lp.accel_bits_s2, "stop_rule": lp.stop_rule}
        if lp.decel_bits_s2 is not None:
            out["decel"] = lp.decel_bits_s2
    if not given.get("ideal"):
        out |= {k: getattr(lp, k) for k in _SWITCHES}
        out["gravity"] = lp.gravity
        if lp.stall_stop_s is not None:
            out["stall_stop"] = lp.stall_stop_s
    out["correction"] = lp.correction
    return out


def with_loop_defaults(profile: Profile, given: Mapping[str, Any]) -> dict[str, Any]:
    """``given`` over the profile's loop defaults (``untuned`` removed)."""
    opts = {k: v for k, v in given.items() if k != "untuned"}
    return {**loop_defaults(profile, given), **opts}


#: the settle window after the planned move [s], the longest automatic run [s], and how long a
#: run must have stayed in its band at the end to count as settled [s]
SETTLE_WINDOW_S = 5.0
MAX_AUTO_DURATION_S = 120.0
SETTLED_HOLD_S = 2.0


def planned_move_s(scenario: Scenario) -> float:
    """Duration of the trajectory's planned move [s] (0 without a trajectory)."""
    from .table import planned_move_s as rows

    return float(rows(scenario.trajectory, scenario.start_bits, scenario.target_bits))


def auto_duration_s(scenario: Scenario) -> float:
    """The default duration: the planned move plus the settle window."""
    return min(planned_move_s(scenario) + SETTLE_WINDOW_S, MAX_AUTO_DURATION_S)


def profile_scenario(profile: Profile, start_bits: float, target_bits: float, **kw) -> Scenario:
    """A move with the profile's loop (controller, trajectory, plant, effects)."""
    fields = profile.loop.scenario_fields() | kw
    return Scenario(start_bits=float(start_bits), target_bits=float(target_bits), **fields)


__all__ = [
    "MAX_AUTO_DURATION_S",
    "SETTLED_HOLD_S",
    "SETTLE_WINDOW_S",
    "auto_duration_s",
    "loop_defaults",
    "planned_move_s",
    "profile_scenario",
    "with_loop_defaults",
]
