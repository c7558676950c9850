"""One set of defaults (issue 13): every command's closed loop comes from the profile's
``[loop]`` (simulate, montecarlo, point --simulate, serve), as flat loop options
(:mod:`.options`) under the ones the user gave.

Rules, so that an override means what it says:

* ``--controller`` of another kind than the profile's drops the profile's gains (the kind's
  thesis gains apply, as ControllerSpec documents);
* ``--trajectory none`` drops the trajectory's speeds; ``--trajectory`` of another shape than
  the profile's drops the profile's shape-specific settings (the S-curve's jerk, down speed and
  governor);
* ``--shaper none`` drops the profile's input shaper (and its mode);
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

#: the S-curve's own trajectory options (dropped when the user picks another shape)
_SHAPE_KEYS = frozenset({"jerk", "vmax_down", "governor_bits", "governor_decel"})


def _loop_options() -> dict[str, tuple[str, type]]:
    """Loop field name -> (option key, owner) from the option registry (every option whose
    dataclass field a ``[loop]`` field names: new options join without a change here)."""
    from ..control.shaper import ShaperSpec
    from .options import LOOP_OPTIONS

    out = {}
    for o in LOOP_OPTIONS:
        name = {"kind": "controller"}.get(o.field, o.field)
        if o.owner is ShaperSpec:  # [loop] names the shaper's mode shaper_freq_hz, shaper_zeta
            name = f"shaper_{name}"
        out.setdefault(name, (o.key, o.owner))
    return out


def loop_defaults(profile: Profile, given: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The profile's ``[loop]`` as flat loop options, for the options in ``given`` to
    override (see the module's rules); ``given`` with ``untuned`` true gives ``{}``."""
    from ..control.pid import ControllerSpec
    from ..control.shaper import ShaperSpec
    from ..control.trajectory import TrajectorySpec
    from ..plant.effects import HardwareEffects

    given = given or {}
    if given.get("untuned"):
        return {}
    lp = profile.loop
    same_kind = given.get("controller", lp.controller) == lp.controller
    keep_traj = lp.trajectory != "none" and given.get("trajectory", lp.trajectory) != "none"
    same_shape = given.get("trajectory", lp.trajectory) == lp.trajectory
    keep_shaper = given.get("shaper", lp.shaper) not in (None, "none")
    out: dict[str, Any] = {}
    for name, (key, owner) in _loop_options().items():
        if name not in type(lp).model_fields:
            continue
        v = getattr(lp, name)
        always = key in ("controller", "trajectory", "plant", "correction")
        dropped = (
            (owner is ControllerSpec and not same_kind)
            or (owner is TrajectorySpec and not keep_traj)
            or (owner is TrajectorySpec and not same_shape and key in _SHAPE_KEYS)
            or (owner is ShaperSpec and not keep_shaper)
            or (owner is HardwareEffects and bool(given.get("ideal")))
        )
        if v is None or (dropped and not always):
            continue
        if key == "fixed_point" and not v:
            continue
        out[key] = list(v) if isinstance(v, tuple) else v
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


def planned_move_s(scenario: Scenario, dt_s: float = 0.01) -> float:
    """Duration of the planned move [s]: the trajectory's and the input shaper's (0 for a
    step with no shaper); ``dt_s`` the controller period (the S-curve's window and the
    shaper's taps are whole periods)."""
    from .table import planned_move_s as rows

    sc = scenario
    return float(rows(sc.trajectory, sc.start_bits, sc.target_bits, dt_s, sc.shaper))


def auto_duration_s(scenario: Scenario, dt_s: float = 0.01) -> float:
    """The default duration: the planned move plus the settle window."""
    return min(planned_move_s(scenario, dt_s) + SETTLE_WINDOW_S, MAX_AUTO_DURATION_S)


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
