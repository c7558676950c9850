"""The time-optimal bound of a simulated move, on the simulator's own plant
(:mod:`vsatctl.sim.kernel.bound`: gravity through the linkage, friction and the lock,
saturation and the current limit, as the scenario sets them)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from ...profile import Profile, load_profile
from ..kernel.bound import bang_bang_row
from ..kernel.schema import P
from ..kernel.table import pack_scenarios
from .batch import set_metric_options
from .result import DEFAULT_BAND_DEG
from .scenario import Scenario

#: the bound's search horizon [s]: a move that full drive cannot finish in it has none (NaN)
BOUND_HORIZON_S = 120.0


@dataclass(frozen=True)
class MoveBound:
    """The least time any controller needs for one move on the scenario's plant.

    Parameters
    ----------
    rest_s : float
        Rest to rest at the target [s] (full drive, one switch, full reverse).
    band_s : float
        Into the band +-``band_bits`` around the target and staying there [s]: the crossing
        of the near edge by the move that brakes to rest at the far edge.
    switch_s : float
        The switch of the rest-to-rest move [s].
    band_bits : float
        The band's half-width [BITS] (``band_deg`` at the target, plus half a BIT for the
        reading's rounding and four sigmas of its noise).
    """

    rest_s: float
    band_s: float
    switch_s: float
    band_bits: float

    def to_dict(self) -> dict:
        return asdict(self)


def move_bound(
    scenario: Scenario, profile: Profile | None = None, *, band_deg: float = DEFAULT_BAND_DEG
) -> MoveBound:
    """The time-optimal bound of ``scenario``'s move on its own plant.

    Parameters
    ----------
    scenario : Scenario
        The move (its plant, effects and disturbances; the controller is ignored).
    profile : Profile, optional
        The antenna (default: the built-in).
    band_deg : float, optional
        The settling band [deg] of ``band_s`` (0..10, exclusive of 0; default 0.1).

    Returns
    -------
    MoveBound
        NaN times where full drive cannot make the move within ``BOUND_HORIZON_S``.
    """
    prof = profile or load_profile()
    table = pack_scenarios([scenario], prof)
    set_metric_options(table, band_deg=band_deg)
    f, s0 = table.F[0], table.S[0]
    start, target = float(f[P.START_BITS]), float(f[P.TARGET_BITS])
    sgn = 1.0 if target >= start else -1.0
    # the reading may enter the band half a count (its rounding) and four sigmas of its
    # noise before the axis does
    band = float(f[P.BAND_ABS_BITS]) + (0.5 if f[P.INTEGER_BITS] != 0 else 0.0)
    band += 4.0 * float(f[P.NOISE_BITS])
    periods = int(math.ceil(BOUND_HORIZON_S / float(f[P.PERIOD_S])))
    rest, _, switch = bang_bang_row(f, s0.copy(), table.fext, target, target, periods)
    if abs(target - start) <= band:
        band_s = 0.0
    else:
        _, band_s, _ = bang_bang_row(
            f, s0.copy(), table.fext, target + sgn * band, target - sgn * band, periods
        )
    return MoveBound(float(rest), float(band_s), float(switch), band)


__all__ = ["BOUND_HORIZON_S", "MoveBound", "move_bound"]
