"""Elevation kinematics of the RPRR inverted slider-crank (SPEC section 3, thesis chapter 2).

:class:`ElevationLinkage` converts between actuator stroke, potentiometer BITS and elevation
angle, and gives the transmission angle, joint rates and end-point velocities.  Every method
broadcasts over numpy arrays; a scalar in gives a float out.

Two ranges exist.  ``limits="operating"`` (the default) admits the profile's operating
elevation range (SF1200: 11.6..118 deg).  ``limits="mechanical"`` admits the whole usable
stroke, 0 .. min(stroke_max, lock - lock_margin), for analysis.  Nothing ever admits the lock.

The result types live in :mod:`vsatctl.kinematics_results` (:class:`LinkagePose`,
:class:`LinkageRates`) and the tabulation in :mod:`vsatctl.kinematics_sweep` (:func:`sweep`,
:class:`KinematicsSweep`); all of them stay importable from here.
"""

from __future__ import annotations

import numpy as np

from . import linkage_math as lm
from ._docfill import DocFragments
from .errors import ConfigError, OutOfRangeError, require_finite, require_positive
from .kinematics_results import Limits, LinkagePose, LinkageRates
from .kinematics_sweep import KinematicsSweep, sweep  # noqa: F401 (importable from here)
from .profile import Profile, linkage_geometry, load_profile
from .units import UnitChain, _out

# the numpydoc entries that many methods share (put in by _DOC below)
_STROKE = """
    stroke_m : float or array_like
        Actuator stroke [m]."""
_ELEVATION = """
    elevation_deg : float or array_like
        Elevation [deg]."""
_LIMITS = """
    limits : {"operating", "mechanical"}, optional
        The admitted range: the profile's operating elevation range (default; SF1200
        11.6..118 deg) or the whole usable stroke, 0 .. min(stroke_max, lock - lock_margin)."""


def _params(*entries: str) -> str:
    """A Parameters section of ``entries``."""
    return "\n    Parameters\n    ----------" + "".join(entries)


def _raises(what: str) -> str:
    """The Raises section of a method that checks ``what`` (strokes or elevations)."""
    return f"""
    Raises
    ------
    OutOfRangeError
        {what} lies outside ``limits`` (or is NaN or infinite).
    ConfigError
        ``limits`` is neither "operating" nor "mechanical", or a value is not a number."""


#: The arguments, sections and errors documented alike by the methods of
#: :class:`ElevationLinkage`: ``{params_stroke}`` (a method of ``stroke_m`` and ``limits``),
#: ``{params_elevation}``, ``{raises_stroke}``, ``{raises_elevation}`` and the single entries.
_DOC = DocFragments(
    stroke_m=_STROKE,
    elevation_deg=_ELEVATION,
    limits=_LIMITS,
    params_stroke=_params(_STROKE, _LIMITS),
    params_elevation=_params(_ELEVATION, _LIMITS),
    raises_stroke=_raises("A stroke"),
    raises_elevation=_raises("An elevation"),
)

#: Gruebler mobility inputs of the RPRR linkage: links, joints, freedoms per joint.
N_LINKS, N_JOINTS, JOINT_FREEDOMS = 4, 4, (1, 1, 1, 1)


def mobility(n_links: int = N_LINKS, n_joints: int = N_JOINTS, freedoms=JOINT_FREEDOMS) -> int:
    """Modified Gruebler criterion, planar: DF = 3 (nL - nJ - 1) + sum(f_i)  (eq. 2.1).

    Parameters
    ----------
    n_links : int, optional
        Number of links nL, the frame included (default 4, the RPRR linkage).
    n_joints : int, optional
        Number of joints nJ (default 4).
    freedoms : sequence of int, optional
        Degrees of freedom f_i of each joint (default four 1-DOF joints).

    Returns
    -------
    int
        The mobility DF (1 for the elevation linkage: the actuator drives it alone).
    """
    return 3 * (n_links - n_joints - 1) + int(sum(freedoms))


@_DOC
class ElevationLinkage:
    """Kinematics of one profile's elevation linkage (the RPRR inverted slider-crank).

    Converts between actuator stroke [m], potentiometer reading [BITS] and elevation [deg],
    and gives the transmission angle, joint rates and end-point velocities.  Every method
    broadcasts over numpy arrays; a scalar in gives a float out.

    Parameters
    ----------
    profile : Profile, optional
        The antenna profile (default: the built-in SF1200, :func:`load_profile`).

    Attributes
    ----------
    profile : Profile
        The profile.
    units : UnitChain
        Its sensor and drive conversions.
    lock_stroke_m : float
        Stroke at which crank and fixed link are collinear (the lock), LR + LS = L0 + L1 [m].
    mechanical_stroke_range_m : (float, float)
        The usable stroke, max(0, the smallest closing stroke) .. min(stroke_max, lock -
        lock_margin) [m].
    mechanical_range_deg : (float, float)
        The elevations at its ends [deg].
    operating_range_deg : (float, float)
        The profile's operating elevation range [deg] (SF1200 11.6..118).
    operating_stroke_range_m : (float, float)
        The strokes at its ends [m].

    Examples
    --------
    >>> lk = ElevationLinkage()
    >>> round(lk.stroke_m(60.4), 4)
    0.0992
    >>> round(lk.elevation_deg(0.0, limits="mechanical"), 2)
    9.16
    """

    def __init__(self, profile: Profile | None = None):
        self.profile = profile if profile is not None else load_profile()
        self.geometry = linkage_geometry(self.profile)
        self.units = UnitChain.from_profile(self.profile)
        lk, lim = self.profile.linkage, self.profile.limits
        self.lock_stroke_m: float = self.geometry.lock_stroke_m
        self.mechanical_stroke_range_m: tuple[float, float] = (
            max(0.0, self.geometry.min_closing_stroke_m),
            min(lk.stroke_max_m, self.lock_stroke_m - lk.lock_margin_m),
        )
        self.operating_range_deg: tuple[float, float] = (
            lim.elevation_min_deg,
            lim.elevation_max_deg,
        )
        g = self.geometry
        self.operating_stroke_range_m: tuple[float, float] = tuple(
            float(lm.stroke_from_elevation_m(g, np.radians(e))) for e in self.operating_range_deg
        )
        self.mechanical_range_deg: tuple[float, float] = tuple(
            float(np.degrees(lm.elevation_from_stroke_rad(g, s)))
            for s in self.mechanical_stroke_range_m
        )

    def __repr__(self) -> str:
        lo, hi = self.operating_range_deg
        return (
            f"<ElevationLinkage {self.profile.name} elevation {lo:g}..{hi:g} deg, "
            f"lock at stroke {self.lock_stroke_m:.4f} m>"
        )

    # --- ranges -----------------------------------------------------------------------------
    @property
    def lock_margin_m(self) -> float:
        """Distance from the full stroke's end to the lock [m] (negative: the stroke passes it)."""
        return self.lock_stroke_m - self.profile.linkage.stroke_max_m

    @property
    def lock_clearance_m(self) -> float:
        """Stroke between the top of the operating range and the lock [m]."""
        return self.lock_stroke_m - self.operating_stroke_range_m[1]

    def _range_text(self, limits: Limits) -> str:
        if limits == "operating":
            return f"operating range of profile {self.profile.name}"
        return (
            f"mechanical range of profile {self.profile.name}, lock at {self.lock_stroke_m:.4f} m"
        )

    def check_elevation(self, elevation_deg, *, limits: Limits = "operating") -> np.ndarray:
        """Validate elevations against a range.

        {params_elevation}

        Returns
        -------
        ndarray
            ``elevation_deg`` as a float array.

        {raises_elevation}
        """
        e = require_finite("elevation_deg", elevation_deg)
        lo, hi = self._deg_range(limits)
        _check("elevation_deg", e, lo, hi, "deg", self._range_text(limits))
        return e

    def check_stroke(self, stroke_m, *, limits: Limits = "operating") -> np.ndarray:
        """Validate strokes against a range (1e-9 m tolerance).

        {params_stroke}

        Returns
        -------
        ndarray
            ``stroke_m`` as a float array.

        {raises_stroke}
        """
        s = require_finite("stroke_m", stroke_m)
        lo, hi = self._stroke_range(limits)
        _check("stroke_m", s, lo, hi, "m", self._range_text(limits), digits=4)
        return s

    def _deg_range(self, limits: Limits) -> tuple[float, float]:
        if limits == "operating":
            return self.operating_range_deg
        if limits == "mechanical":
            return self.mechanical_range_deg
        raise ConfigError(f"limits must be 'operating' or 'mechanical', got {limits!r}")

    def _stroke_range(self, limits: Limits) -> tuple[float, float]:
        if limits == "operating":
            return self.operating_stroke_range_m
        if limits == "mechanical":
            return self.mechanical_stroke_range_m
        raise ConfigError(f"limits must be 'operating' or 'mechanical', got {limits!r}")

    def in_operating_range(self, stroke_m):
        """Whether strokes lie in the operating range (1e-12 m tolerance; never raises for range).

        Parameters
        ----------
        {stroke_m}

        Returns
        -------
        bool or ndarray of bool
        """
        s = require_finite("stroke_m", stroke_m)
        lo, hi = self.operating_stroke_range_m
        tol = 1e-12
        return _out((s >= lo - tol) & (s <= hi + tol))

    # --- position ---------------------------------------------------------------------------
    def crank_deg(self, stroke_m, *, limits: Limits = "operating"):
        """Crank angle theta1 for an actuator stroke.

        {params_stroke}

        Returns
        -------
        float or ndarray
            theta1 [deg].

        {raises_stroke}
        """
        s = self.check_stroke(stroke_m, limits=limits)
        return _out(np.degrees(lm.crank_angle_rad(self.geometry, s)))

    def elevation_deg(self, stroke_m, *, limits: Limits = "operating"):
        """Forward kinematics: elevation angle for an actuator stroke.

        {params_stroke}

        Returns
        -------
        float or ndarray
            Elevation [deg].

        {raises_stroke}
        """
        s = self.check_stroke(stroke_m, limits=limits)
        return _out(np.degrees(lm.elevation_from_stroke_rad(self.geometry, s)))

    def stroke_m(self, elevation_deg, *, limits: Limits = "operating"):
        """Inverse kinematics: actuator stroke for an elevation angle.

        {params_elevation}

        Returns
        -------
        float or ndarray
            Stroke [m].

        {raises_elevation}
        """
        e = self.check_elevation(elevation_deg, limits=limits)
        return _out(lm.stroke_from_elevation_m(self.geometry, np.radians(e)))

    def elevation_from_bits(self, position_bits, *, limits: Limits = "operating"):
        """Elevation for a potentiometer reading (stroke = BITS / ``units.bits_per_m``).

        Parameters
        ----------
        position_bits : float or array_like
            Potentiometer reading [BITS].
        {limits}

        Returns
        -------
        float or ndarray
            Elevation [deg].

        {raises_stroke}
        """
        return self.elevation_deg(self.units.bits_to_stroke_m(position_bits), limits=limits)

    def bits_from_elevation(self, elevation_deg, *, limits: Limits = "operating", quantize=False):
        """Potentiometer reading for an elevation.

        Parameters
        ----------
        {elevation_deg}
        {limits}
        quantize : bool, optional
            Round to the integer ADC count and saturate at 0 .. 2^n - 1 (default False).

        Returns
        -------
        float or ndarray
            Reading [BITS].

        {raises_elevation}
        """
        return self.units.stroke_to_bits(
            self.stroke_m(elevation_deg, limits=limits), quantize=quantize
        )

    def _joint_angles(self, stroke_m, limits: Limits) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The checked stroke and its crank and coupler angles theta1, thetaA [rad]."""
        s = self.check_stroke(stroke_m, limits=limits)
        th1 = lm.crank_angle_rad(self.geometry, s)
        return s, th1, lm.coupler_angle_rad(self.geometry, th1)

    def pose(self, stroke_m, *, limits: Limits = "operating") -> LinkagePose:
        """Full position solution: elevation, crank, coupler and transmission angles.

        {params_stroke}

        Returns
        -------
        LinkagePose

        {raises_stroke}
        """
        s, th1, tha = self._joint_angles(stroke_m, limits)
        return LinkagePose(
            stroke_m=_out(s),
            bits=_out(s * self.units.bits_per_m),
            elevation_deg=_out(np.degrees(lm.elevation_from_crank_rad(self.geometry, th1))),
            crank_deg=_out(np.degrees(th1)),
            coupler_deg=_out(np.degrees(tha)),
            transmission_deg=_out(180.0 - np.degrees(th1 - tha)),
            in_range=_out(self.in_operating_range(s))
            if np.ndim(s)
            else bool(self.in_operating_range(s)),
        )

    def transmission_deg(self, stroke_m, *, limits: Limits = "operating"):
        """Transmission angle mu = 180 deg - (theta1 - thetaA).

        {params_stroke}

        Returns
        -------
        float or ndarray
            mu [deg].

        {raises_stroke}
        """
        return self.pose(stroke_m, limits=limits).transmission_deg

    # --- velocity ---------------------------------------------------------------------------
    def rates(
        self,
        stroke_m,
        stroke_rate_m_s,
        *,
        radius_m: float = 1.0,
        limits: Limits = "operating",
    ) -> LinkageRates:
        """Joint rates and end-point velocity for a stroke rate (thesis eqs 2.17-2.24).

        omega1 = dLS/dt / (L1 sin(theta1 - thetaA)); omegaA = -dLS/dt / ((LR + LS) tan(theta1 -
        thetaA)); the elevation rate equals omega1.  The end point at ``radius_m`` from the crank
        joint moves with VX = -RY omega1, VY = RX omega1 where RX = R cos(theta1 + theta_beta).

        Parameters
        ----------
        {stroke_m}
        stroke_rate_m_s : float or array_like
            Stroke rate dLS/dt [m/s] (broadcast against ``stroke_m``).
        radius_m : float, optional
            Distance of the end point from the crank joint [m] (> 0; default 1 m).
        {limits}

        Returns
        -------
        LinkageRates

        {raises_stroke}
        """
        s, th1, tha = self._joint_angles(stroke_m, limits)
        v = require_finite("stroke_rate_m_s", stroke_rate_m_s)
        r = require_positive("radius_m", radius_m, unit="m")
        g = self.geometry
        d = th1 - tha
        w1 = v / (g.crank_m * np.sin(d))
        wa = -v / ((g.actuator_chassis_m + s) * np.tan(d))
        phi = th1 + g.crank_reflector_angle_rad
        rx, ry = r * np.cos(phi), r * np.sin(phi)
        vx, vy = -ry * w1, rx * w1
        return LinkageRates(
            crank_rate_deg_s=_out(np.degrees(w1)),
            coupler_rate_deg_s=_out(np.degrees(wa)),
            elevation_rate_deg_s=_out(np.degrees(w1)),
            endpoint_vx_m_s=_out(vx),
            endpoint_vy_m_s=_out(vy),
            endpoint_speed_m_s=_out(np.abs(r * w1)),
            endpoint_direction_deg=_out(np.degrees(np.arctan2(vy, vx))),
        )

    def elevation_rate_deg_s(self, stroke_m, stroke_rate_m_s, *, limits: Limits = "operating"):
        """Elevation rate for a stroke rate (omega1 of :meth:`rates`).

        Parameters
        ----------
        {stroke_m}
        stroke_rate_m_s : float or array_like
            Stroke rate [m/s].
        {limits}

        Returns
        -------
        float or ndarray
            Elevation rate [deg/s].

        {raises_stroke}
        """
        return self.rates(stroke_m, stroke_rate_m_s, limits=limits).elevation_rate_deg_s

    def best_fit_line(self, *, n: int = 200) -> tuple[float, float]:
        """Least-squares line elevation_deg = slope * stroke_m + intercept over the operating
        range (thesis Fig. 2.11).

        Parameters
        ----------
        n : int, optional
            Number of evenly spaced strokes fitted (default 200).

        Returns
        -------
        slope : float
            [deg/m].
        intercept : float
            [deg].
        """
        s = np.linspace(*self.operating_stroke_range_m, n)
        slope, intercept = np.polyfit(s, self.elevation_deg(s), 1)
        return float(slope), float(intercept)


def _check(name, arr, lo, hi, unit, context, digits=None, tol=1e-9):
    bad = (arr < lo - tol) | (arr > hi + tol)
    if np.any(bad):
        v = float(arr[bad].ravel()[0])
        if digits:
            rng = f"{lo:.{digits}f}..{hi:.{digits}f}"
            got = f"{v:.{digits + 1}g}" if abs(v) < 1e-3 else f"{v:.{digits}f}"
        else:
            rng = f"{lo:g}..{hi:g}"
            got = f"{v:g}"
        raise OutOfRangeError(f"{name} must be within {rng} {unit} ({context}), got {got}")
