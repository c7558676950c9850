"""The run's defaults: how long a move is simulated (the planned move plus a settle window)
and the profile's move (its one resolved loop, :func:`vsatctl.loop.resolve_loop`)."""

from __future__ import annotations

from ...loop import resolve_loop
from ...profile import Profile
from .scenario import Scenario

#: the settle window after the planned move [s], the longest automatic run [s], and how long a
#: run must have stayed in its band at the end to count as settled [s]
SETTLE_WINDOW_S = 5.0
MAX_AUTO_DURATION_S = 120.0
SETTLED_HOLD_S = 2.0


def planned_move_s(
    scenario: Scenario, dt_s: float = 0.01, profile: Profile | None = None
) -> float:
    """Duration of the planned move [s]: the trajectory's and the input shaper's (0 for a
    step with no shaper); ``dt_s`` the controller period (the S-curve's window and the
    shaper's taps are whole periods); ``profile`` the antenna whose top speed an S-curve
    with a ``speed_margin`` plans below (default: the built-in)."""
    from ..kernel.table import context_for, planning_top_speed
    from ..kernel.table import planned_move_s as rows

    sc = scenario
    top = planning_top_speed(context_for(profile), sc)
    return float(rows(sc.trajectory, sc.start_bits, sc.target_bits, dt_s, sc.shaper, top))


def auto_duration_s(
    scenario: Scenario, dt_s: float = 0.01, profile: Profile | None = None
) -> float:
    """The default duration: the planned move plus the settle window."""
    return min(planned_move_s(scenario, dt_s, profile) + SETTLE_WINDOW_S, MAX_AUTO_DURATION_S)


def profile_scenario(profile: Profile, start_bits: float, target_bits: float, **kw) -> Scenario:
    """A move with the profile's resolved loop (``kw``: other Scenario fields)."""
    return Scenario.from_loop(resolve_loop(profile), start_bits=float(start_bits),
                              target_bits=float(target_bits), **kw)  # fmt: skip


__all__ = [
    "MAX_AUTO_DURATION_S",
    "SETTLED_HOLD_S",
    "SETTLE_WINDOW_S",
    "auto_duration_s",
    "planned_move_s",
    "profile_scenario",
]
