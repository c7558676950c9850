"""Plausibility of an open-loop identification against the profile (issue 18).

A log whose time column is not in seconds "identifies" a perfectly fitting but absurd actuator
(a column in milliseconds makes c and a both 1000x too small).  The identified c, a and Jeq are
compared with the profile's; more than a factor of 10 away is called implausible, and when c
and a are off by the same power of ten, that power is offered as ``--time-scale``.
"""

from __future__ import annotations

import numpy as np

from ..errors import DataError
from ..profile import Profile
from .step import OpenLoopResult

#: An identified value further than this factor from the profile's is called implausible.
PLAUSIBLE_FACTOR = 10.0


def plausibility_problems(
    result: OpenLoopResult, profile: Profile, *, factor: float = PLAUSIBLE_FACTOR
) -> list[str]:
    """What looks wrong in an open-loop identification, judged against the profile.

    c, a and Jeq more than ``factor`` (10x) away from the profile's values are listed; an
    empty list means nothing looks wrong.  A time column in milliseconds, for one, makes c
    and a both 1000x too small (the response looks 1000x slower).
    """
    act = profile.actuator
    checks = (
        ("c", result.c, act.model_gain_c, "BITS/(bit s)"),
        ("a", result.a, act.model_pole_a_per_s, "1/s"),
        ("Jeq", result.jeq_kg, act.effective_mass_kg, "kg"),
    )
    out = []
    for name, value, ref, unit in checks:
        ratio = value / ref
        if not (np.isfinite(ratio) and 1 / factor <= ratio <= factor):
            how = f"{ratio:.3g}x" if ratio >= 1 else f"1/{1 / ratio:.3g}"
            out.append(f"{name} = {value:.4g} {unit} is {how} of the profile's {ref:g}")
    return out


def suggested_time_scale(result: OpenLoopResult, profile: Profile) -> float | None:
    """A power of ten for ``--time-scale`` when c and a are off by the same decade (a time
    column in ms or us), else None."""
    act = profile.actuator
    rc, ra = result.c / act.model_gain_c, result.a / act.model_pole_a_per_s
    if not (rc > 0 and ra > 0 and np.isfinite(rc) and np.isfinite(ra)):
        return None
    dc, da = round(float(np.log10(rc))), round(float(np.log10(ra)))
    if dc == da and abs(dc) >= 1:
        return float(10.0**dc)
    return None


def check_plausible(result: OpenLoopResult, profile: Profile, source: str = "") -> None:
    """Raise a :class:`DataError` naming what looks wrong (see :func:`plausibility_problems`)."""
    problems = plausibility_problems(result, profile)
    if not problems:
        return
    scale = suggested_time_scale(result, profile)
    hint = (
        f"is the time column in seconds? (try --time-scale {scale:g})"
        if scale is not None
        else "is the time column in seconds (--time-scale) and the log an open-loop step?"
    )
    where = f"{source}: " if source else ""
    raise DataError(
        f"{where}implausible against profile {profile.name}: {'; '.join(problems)}; {hint}; "
        "pass --allow-implausible to accept the values"
    )
