"""Degrees beside BITS: a secondary axis in elevation degrees on every position plot, and in
degrees of pointing error (at the target's elevation) on every error plot."""

from __future__ import annotations

import numpy as np


class BitsDegrees:
    """The potentiometer-to-elevation map of one linkage, tabulated over its mechanical range
    and extended linearly beyond it (so that an axis limit outside the range still maps)."""

    def __init__(self, linkage, n: int = 3201):
        lo, hi = linkage.mechanical_range_deg
        deg = np.linspace(lo, hi, n)
        bits = np.asarray(linkage.bits_from_elevation(deg, limits="mechanical"), dtype=float)
        order = np.argsort(bits)
        self.bits, self.deg = bits[order], deg[order]

    @staticmethod
    def _interp(x, xp, fp):
        x = np.asarray(x, dtype=float)
        y = np.interp(x, xp, fp)
        lo_slope = (fp[1] - fp[0]) / (xp[1] - xp[0])
        hi_slope = (fp[-1] - fp[-2]) / (xp[-1] - xp[-2])
        y = np.where(x < xp[0], fp[0] + (x - xp[0]) * lo_slope, y)
        return np.where(x > xp[-1], fp[-1] + (x - xp[-1]) * hi_slope, y)

    def to_deg(self, bits):
        return self._interp(bits, self.bits, self.deg)

    def to_bits(self, deg):
        return self._interp(deg, self.deg, self.bits)

    def deg_per_bit(self, at_bits: float) -> float:
        """The local slope d(elevation)/d(BITS) at ``at_bits`` [deg/BIT]."""
        return float(np.interp(at_bits, self.bits, np.gradient(self.deg, self.bits)))


def mapping_for(results, linkage=None, tol_deg: float = 0.05) -> BitsDegrees | None:
    """The map for these results: from ``linkage``, else the built-in profile's when it agrees
    with the results' own (position, elevation) samples within ``tol_deg`` (a profile of the
    same name but another geometry does not), else None (no degree axis)."""
    if linkage is not None:
        return BitsDegrees(linkage)
    from ..kinematics import ElevationLinkage
    from ..profile import load_profile

    bd = BitsDegrees(ElevationLinkage(load_profile()))
    for r in results:
        b = np.asarray(r.position_bits, dtype=float)
        el = np.asarray(r.elevation_deg, dtype=float)
        ok = np.isfinite(b) & np.isfinite(el)
        if not ok.any() or np.max(np.abs(bd.to_deg(b[ok]) - el[ok])) > tol_deg:
            return None
    return bd


def position_axis(ax, bd: BitsDegrees | None, label: str = "elevation [deg]"):
    """Elevation degrees on the right of a position [BITS] axis."""
    if bd is None:
        return None
    sec = ax.secondary_yaxis("right", functions=(bd.to_deg, bd.to_bits))
    sec.set_ylabel(label)
    return sec


def error_axis(ax, bd: BitsDegrees | None, at_bits: float, label: str | None = None):
    """Degrees of pointing error on the right of an error [BITS] axis (the slope at the
    target ``at_bits``; the map is nearly linear over a few BITS)."""
    if bd is None:
        return None
    k = bd.deg_per_bit(at_bits)
    sec = ax.secondary_yaxis("right", functions=(lambda b: b * k, lambda d: d / k))
    sec.set_ylabel(label or f"error [deg] (at {bd.to_deg(at_bits):.1f} deg)")
    return sec
