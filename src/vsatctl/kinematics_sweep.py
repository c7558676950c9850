"""The linkage tabulated over its range: :func:`sweep` and its table, :class:`KinematicsSweep`.

One row per elevation step with the pose, the joint and end-point rates at a constant stroke
rate and the time from the first row (thesis Figs 2.11-2.16): what ``vsatctl kinematics
table`` prints and writes as CSV, and the mechanism figures and report sections draw.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .errors import OutOfRangeError, require_positive
from .kinematics_results import Limits

if TYPE_CHECKING:
    from .kinematics import ElevationLinkage


@dataclass(frozen=True)
class KinematicsSweep:
    """The linkage tabulated over a range: one row per elevation step (see :func:`sweep`)."""

    elevation_deg: np.ndarray
    stroke_m: np.ndarray
    bits: np.ndarray
    crank_deg: np.ndarray
    coupler_deg: np.ndarray
    transmission_deg: np.ndarray
    in_range: np.ndarray
    time_s: np.ndarray  # time at constant stroke rate from the first row
    crank_rate_deg_s: np.ndarray
    coupler_rate_deg_s: np.ndarray
    endpoint_vx_m_s: np.ndarray
    endpoint_vy_m_s: np.ndarray
    endpoint_speed_m_s: np.ndarray
    endpoint_direction_deg: np.ndarray
    stroke_rate_m_s: float
    radius_m: float
    fit_slope_deg_per_m: float
    fit_intercept_deg: float

    COLUMNS = (
        "elevation_deg",
        "stroke_m",
        "bits",
        "crank_deg",
        "coupler_deg",
        "transmission_deg",
        "in_range",
        "time_s",
        "crank_rate_deg_s",
        "coupler_rate_deg_s",
        "endpoint_vx_m_s",
        "endpoint_vy_m_s",
        "endpoint_speed_m_s",
        "endpoint_direction_deg",
    )

    def __repr__(self) -> str:
        el, s = self.elevation_deg, self.stroke_m
        if not np.size(el):
            return "<KinematicsSweep 0 rows>"
        tr = self.transmission_deg
        return (
            f"<KinematicsSweep {np.size(el)} rows: elevation "
            f"{np.min(el):.2f}..{np.max(el):.2f} deg, stroke {np.min(s):.4f}..{np.max(s):.4f} m, "
            f"transmission {np.min(tr):.1f}..{np.max(tr):.1f} deg "
            f"at {self.stroke_rate_m_s:g} m/s>"
        )

    def rows(self) -> list[dict]:
        """One dict per row, the columns of :attr:`COLUMNS` (floats; ``in_range`` a bool).

        Returns
        -------
        list of dict
        """
        cols = {c: getattr(self, c) for c in self.COLUMNS}
        return [
            {c: (bool(v[i]) if c == "in_range" else float(v[i])) for c, v in cols.items()}
            for i in range(len(self.elevation_deg))
        ]


def sweep(
    linkage: ElevationLinkage,
    *,
    step_deg: float = 1.0,
    stroke_rate_m_s: float = 0.01,
    radius_m: float = 1.0,
    limits: Limits = "mechanical",
) -> KinematicsSweep:
    """Tabulate the linkage every ``step_deg`` over the mechanical (default) or operating range,
    with joint and end-point velocities at a constant stroke rate (thesis Figs 2.11-2.16).

    The rows are the multiples of ``step_deg`` in the range plus its two ends and the two ends
    of the operating range.

    Parameters
    ----------
    linkage : ElevationLinkage
        The linkage to tabulate.
    step_deg : float, optional
        Elevation step [deg] (0.01..45; default 1).
    stroke_rate_m_s : float, optional
        The constant stroke rate of the rate columns and of ``time_s`` [m/s] (1e-6..1;
        default 0.01).
    radius_m : float, optional
        Distance of the end point from the crank joint [m] (0..100, exclusive of 0; default 1).
    limits : {"mechanical", "operating"}, optional
        The range tabulated (default "mechanical").

    Returns
    -------
    KinematicsSweep
        One row per elevation: pose, rates, the time from the first row at the stroke rate
        [s], and the best-fit line of the operating range.

    Raises
    ------
    OutOfRangeError
        A setting lies outside its range.
    ConfigError
        ``limits`` is neither "operating" nor "mechanical", or a setting is not a number.
    """
    step = require_positive("step_deg", step_deg, unit="deg")
    if not 0.01 <= step <= 45:
        raise OutOfRangeError(f"step_deg must be within 0.01..45 deg, got {step:g}")
    rate = require_positive("stroke_rate_m_s", stroke_rate_m_s, unit="m/s")
    if not 1e-6 <= rate <= 1.0:
        raise OutOfRangeError(f"stroke_rate_m_s must be within 1e-06..1 m/s, got {rate:g}")
    radius = require_positive("radius_m", radius_m, unit="m")
    if not 0 < radius <= 100:
        raise OutOfRangeError(f"radius_m must be within 0..100 m (exclusive of 0), got {radius:g}")
    lo, hi = linkage._deg_range(limits)
    el = np.arange(np.ceil(lo / step) * step, hi + 1e-9, step)
    el = np.unique(np.concatenate([[lo], el, [hi], list(linkage.operating_range_deg)]))
    el = el[(el >= lo) & (el <= hi)]
    s = linkage.stroke_m(el, limits=limits)
    pose = linkage.pose(s, limits=limits)
    rt = linkage.rates(s, rate, radius_m=radius, limits=limits)
    slope, intercept = linkage.best_fit_line()
    solved = {**vars(pose), **vars(rt)}  # every column but time_s, as the pose and rates hold it
    return KinematicsSweep(
        **{c: solved[c] for c in KinematicsSweep.COLUMNS if c in solved},
        time_s=(s - s[0]) / rate,
        stroke_rate_m_s=rate,
        radius_m=radius,
        fit_slope_deg_per_m=slope,
        fit_intercept_deg=intercept,
    )
