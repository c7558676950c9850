"""The command chain (issue 6, part 3): site + satellite -> look angles -> (base frame) ->
elevation command -> actuator stroke (inverse kinematics) -> potentiometer BITS.

:func:`point` answers the installer's question "point at satellite X from here" in one call;
:func:`survey` asks it for every satellite of a catalogue.  A satellite below the horizon is
"not visible"; a visible one whose elevation command lies outside the profile's operating
range is reported with the reason ("elevation 5.8° is below the 11.6° limit of profile
SF1200") and gets no stroke.  The antenna is elevation-over-azimuth and uses the
normal (not flipped-over) solution, elevation <= 90 deg.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError, require_finite
from ..kinematics import ElevationLinkage
from ..profile import Profile
from ..units import _out
from .attitude import BaseAttitude, BaseFrameCommands, base_frame_commands
from .catalog import Satellite, SatelliteCatalog, builtin_catalog, slot_text
from .geometry import LookAngles, _ArrayFields, look_angles


def _deg_text(value: float, limit: float) -> str:
    """``value`` with the fewest decimals (from 1) that keep it on its side of ``limit``."""
    for d in range(1, 7):
        t = round(value, d)
        if t != limit and (t < limit) == (value < limit):
            return f"{t:.{d}f}"
    return f"{value:.6f}"


@dataclass(frozen=True)
class AxisCommand(_ArrayFields):
    """An elevation command carried through the inverse kinematics.  Floats or arrays.

    Attributes
    ----------
    elevation_cmd_deg : the elevation the axis is asked for [deg]
    stroke_m : actuator stroke [m]; NaN when out of range
    bits : potentiometer counts for that stroke [BITS] (not rounded, as ``vsatctl kinematics``
        prints them); NaN when out of range
    in_range : the command lies in the profile's operating range
    reason : why it cannot be reached (str), or None when it can
    status : the same in one word: "ok", "below", "above" (the operating range) or
        "not visible"
    """

    elevation_cmd_deg: np.ndarray
    stroke_m: np.ndarray
    bits: np.ndarray
    in_range: np.ndarray
    reason: np.ndarray | str | None
    status: np.ndarray | str


def _as_linkage(linkage: ElevationLinkage | Profile | None) -> ElevationLinkage:
    if linkage is None:
        return ElevationLinkage()
    if isinstance(linkage, Profile):
        return ElevationLinkage(linkage)
    if isinstance(linkage, ElevationLinkage):
        return linkage
    raise ConfigError(
        f"linkage must be an ElevationLinkage or a Profile, got {type(linkage).__name__}"
    )


def elevation_axis_command(
    elevation_deg,
    linkage: ElevationLinkage | Profile | None = None,
    *,
    label: str = "elevation",
) -> AxisCommand:
    """Stroke and BITS for an elevation command, or the reason it is out of reach.

    Parameters
    ----------
    elevation_deg : float or array_like
        Elevation command [deg] (any finite value: out-of-range values are reported, not
        raised).
    linkage : ElevationLinkage or Profile, optional
        Default: the built-in SF1200.
    label : str
        How the reason names the quantity ("elevation", "elevation command").

    Returns
    -------
    AxisCommand

    Examples
    --------
    >>> elevation_axis_command(5.8).reason
    'elevation 5.8° is below the 11.6° limit of profile SF1200'
    """
    lk = _as_linkage(linkage)
    el = require_finite("elevation_deg", elevation_deg)
    lo, hi = lk.operating_range_deg
    tol = 1e-9
    ok = (el >= lo - tol) & (el <= hi + tol)
    stroke = np.where(ok, np.asarray(lk.stroke_m(np.clip(el, lo, hi)), float), np.nan)
    bits = np.where(ok, stroke * lk.units.bits_per_m, np.nan)
    name = lk.profile.name
    reasons = np.empty(el.shape, dtype=object)
    status = np.full(el.shape, "ok", dtype=object)
    for idx, e in np.ndenumerate(el):
        if e < lo - tol:
            status[idx] = "below"
            reasons[idx] = (
                f"{label} {_deg_text(e, lo)}° is below the {lo:g}° limit of profile {name}"
            )
        elif e > hi + tol:
            status[idx] = "above"
            reasons[idx] = (
                f"{label} {_deg_text(e, hi)}° is above the {hi:g}° limit of profile {name}"
            )
    return AxisCommand(
        elevation_cmd_deg=_out(el),
        stroke_m=_out(stroke),
        bits=_out(bits),
        in_range=bool(ok) if ok.ndim == 0 else ok,
        reason=reasons[()] if el.ndim == 0 else reasons,
        status=status[()] if el.ndim == 0 else status,
    )


@dataclass(frozen=True)
class PointingSolution:
    """The answer to "point at this satellite from here" (:func:`point`, :func:`survey`).
    Floats or arrays of one shape.

    Parameters
    ----------
    satellite : str, ndarray of str or None
        Catalogue name(s), or None for a satellite given by its longitude.
    look : LookAngles
        True azimuth [deg], elevation [deg], range [km], skew [deg], visibility.
    axis : AxisCommand
        Elevation command [deg], stroke [m], potentiometer reading [BITS], ``in_range`` and
        the ``reason`` when not.
    base : BaseFrameCommands or None
        With a base attitude, the commands in its frame [deg].
    declination_deg : float, ndarray or None
        The magnetic declination used [deg], or None.
    refraction : bool
        Whether the elevation includes refraction.
    profile : str
        Name of the antenna profile.
    """

    satellite: np.ndarray | str | None
    look: LookAngles
    axis: AxisCommand
    base: BaseFrameCommands | None
    declination_deg: float | np.ndarray | None
    refraction: bool
    profile: str

    def to_dict(self) -> dict:
        """The JSON contract of ``vsatctl point``: ``azimuth_deg, elevation_deg, range_km,
        skew_deg, visible, stroke_m, bits, in_range`` (+ ``azimuth_cmd_deg,
        elevation_cmd_deg, skew_cmd_deg`` with a base attitude), and ``reason``, ``satellite``,
        ``satellite_longitude_deg``, ``profile`` (+ ``azimuth_magnetic_deg`` with a
        declination, ``refraction_deg`` with refraction).  NaN stays NaN here (the CLI
        writes null).

        Returns
        -------
        dict
            Floats or lists (a vectorised solution).
        """
        lk, ax = self.look.to_dict(), self.axis.to_dict()
        sat = self.satellite.tolist() if isinstance(self.satellite, np.ndarray) else self.satellite
        d = {"satellite": sat, "satellite_longitude_deg": lk["satellite_longitude_deg"]}
        for key in ("azimuth_deg", "elevation_deg", "range_km", "skew_deg", "visible"):
            d[key] = lk[key]
        if self.declination_deg is not None:
            d["azimuth_magnetic_deg"] = lk["azimuth_magnetic_deg"]
        if self.refraction:
            d["refraction_deg"] = lk["refraction_deg"]
        if self.base is not None:
            d.update(self.base.to_dict())
        for key in ("stroke_m", "bits", "in_range", "reason"):
            d[key] = ax[key]
        d["profile"] = self.profile
        return d

    def __repr__(self) -> str:
        if np.ndim(self.look.elevation_deg):
            return f"<PointingSolution {np.shape(self.look.elevation_deg)} ({self.profile})>"
        lk, ax = self.look, self.axis
        sat = slot_text(lk.satellite_longitude_deg)
        sat = f"{self.satellite} ({sat})" if self.satellite else sat
        reach = f"{ax.bits:.1f} BITS" if ax.in_range else ax.reason
        return (
            f"<PointingSolution {sat}: az {lk.azimuth_deg:.2f} el {lk.elevation_deg:.2f} "
            f"skew {lk.skew_deg:+.2f} deg, {reach} ({self.profile})>"
        )

    def rows(self) -> list[dict]:
        """One :meth:`to_dict` per satellite/site (a scalar solution gives one row).

        Returns
        -------
        list of dict
        """
        d = self.to_dict()
        shape = np.shape(self.look.elevation_deg)
        if shape == ():
            return [d]
        n = int(np.prod(shape))
        flat = {
            k: (np.asarray(v, dtype=object).ravel() if isinstance(v, list) else [v] * n)
            for k, v in d.items()
        }
        return [{k: flat[k][i] for k in d} for i in range(n)]


def _resolve_satellites(satellite, catalog: SatelliteCatalog | None):
    """-> (names or None, longitudes, polarisation offsets)."""
    if isinstance(satellite, Satellite):
        return satellite.name, satellite.longitude_deg, satellite.polarisation_offset_deg
    if isinstance(satellite, str):
        sat = (catalog if catalog is not None else builtin_catalog()).lookup(satellite)
        return sat.name, sat.longitude_deg, sat.polarisation_offset_deg
    if isinstance(satellite, Sequence) and any(isinstance(s, Satellite | str) for s in satellite):
        cat = catalog if catalog is not None else builtin_catalog()
        sats = [
            s if isinstance(s, Satellite) else cat.lookup(s) if isinstance(s, str) else None
            for s in satellite
        ]
        if any(s is None for s in sats):
            raise ConfigError("satellite: mix names/Satellite objects or longitudes, not both")
        names = np.array([s.name for s in sats], dtype=object)
        return (
            names,
            np.array([s.longitude_deg for s in sats]),
            np.array([s.polarisation_offset_deg for s in sats]),
        )
    if isinstance(satellite, bool):
        raise ConfigError(f"satellite must be a longitude, a name or a Satellite, got {satellite}")
    try:
        lon = np.asarray(satellite, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(
            f"satellite must be a longitude [deg], a catalogue name or a Satellite, "
            f"got {satellite!r}"
        ) from None
    return None, lon, 0.0


def point(
    latitude_deg,
    longitude_deg,
    satellite,
    height_m=0.0,
    *,
    attitude: BaseAttitude | None = None,
    declination_deg=None,
    refraction: bool = False,
    polarisation_offset_deg=None,
    linkage: ElevationLinkage | Profile | None = None,
    catalog: SatelliteCatalog | None = None,
) -> PointingSolution:
    """Point the antenna at a geostationary satellite: look angles down to actuator counts.

    Vectorised over the site and the satellite longitude(s).

    Parameters
    ----------
    latitude_deg, longitude_deg : float or array_like
        Geodetic site latitude (-90..90) and longitude (east positive) [deg].
    satellite : float, array_like, str, Satellite or sequence of them
        Orbital longitude [deg east, any value, wrapped], or a catalogue name.
    height_m : float or array_like
        Site height above the WGS-84 ellipsoid [m].
    attitude : BaseAttitude, optional
        Base heading / pitch / roll; the elevation command is then the base-frame elevation.
    declination_deg : float, optional
        Magnetic declination, east positive [deg], for ``azimuth_magnetic_deg``.
    refraction : bool
        Apply the ITU-R P.834 ray bending (off: geometric elevation).
    polarisation_offset_deg : float, optional
        Overrides the satellite's catalogue offset [deg].
    linkage : ElevationLinkage or Profile, optional
        The antenna (default: built-in SF1200).
    catalog : SatelliteCatalog, optional
        Where names are looked up (default: the bundled catalogue).

    Returns
    -------
    PointingSolution

    Raises
    ------
    OutOfRangeError, ConfigError
        A bad site, longitude, attitude or an unknown satellite name.

    Examples
    --------
    >>> sol = point(42.0308, -93.6319, -101.0, 300.0)
    >>> round(sol.look.elevation_deg, 2), round(sol.axis.bits), sol.axis.in_range
    (40.91, 2399, True)
    """
    lk = _as_linkage(linkage)
    names, sat_lon, offset = _resolve_satellites(satellite, catalog)
    if polarisation_offset_deg is not None:
        offset = polarisation_offset_deg
    look = look_angles(
        latitude_deg,
        longitude_deg,
        sat_lon,
        height_m,
        polarisation_offset_deg=offset,
        declination_deg=declination_deg,
        refraction=refraction,
    )
    base = None
    el_cmd, label = look.elevation_deg, "elevation"
    if attitude is not None:
        base = base_frame_commands(look.azimuth_deg, look.elevation_deg, look.skew_deg, attitude)
        el_cmd, label = base.elevation_cmd_deg, "elevation command"
    axis = elevation_axis_command(el_cmd, lk, label=label)
    axis = _mark_not_visible(axis, look)
    if isinstance(names, np.ndarray):
        names = np.broadcast_to(names, np.shape(look.elevation_deg)).copy()
    return PointingSolution(
        satellite=names,
        look=look,
        axis=axis,
        base=base,
        declination_deg=declination_deg,
        refraction=bool(refraction),
        profile=lk.profile.name,
    )


def _mark_not_visible(axis: AxisCommand, look: LookAngles) -> AxisCommand:
    """A satellite under the horizon gets no stroke, whatever the base's tilt."""
    vis = np.asarray(look.visible, dtype=bool)
    if vis.all():
        return axis
    el = np.asarray(look.elevation_deg, float)
    shape = np.broadcast_shapes(vis.shape, np.shape(axis.stroke_m))
    vis, el = np.broadcast_to(vis, shape), np.broadcast_to(el, shape)
    reasons = np.broadcast_to(np.asarray(axis.reason, dtype=object), shape).copy()
    status = np.broadcast_to(np.asarray(axis.status, dtype=object), shape).copy()
    for idx, seen in np.ndenumerate(vis):
        if not seen:
            status[idx] = "not visible"
            reasons[idx] = f"not visible: elevation {_deg_text(el[idx], 0.0)}° is below the horizon"
    stroke = np.where(vis, axis.stroke_m, np.nan)
    bits = np.where(vis, axis.bits, np.nan)
    ok = np.asarray(axis.in_range, dtype=bool) & vis
    return AxisCommand(
        elevation_cmd_deg=axis.elevation_cmd_deg,
        stroke_m=_out(stroke),
        bits=_out(bits),
        in_range=bool(ok) if ok.ndim == 0 else ok,
        reason=reasons[()] if reasons.ndim == 0 else reasons,
        status=status[()] if status.ndim == 0 else status,
    )


def survey(
    latitude_deg: float,
    longitude_deg: float,
    height_m: float = 0.0,
    *,
    catalog: SatelliteCatalog | None = None,
    **kwargs,
) -> PointingSolution:
    """:func:`point` at every satellite of a catalogue (west to east) from one site.

    Parameters
    ----------
    latitude_deg : float
        Geodetic site latitude (-90..90) [deg] (a scalar: one site).
    longitude_deg : float
        Site longitude [deg], east positive.
    height_m : float, optional
        Site height above the WGS-84 ellipsoid [m] (default 0).
    catalog : SatelliteCatalog, optional
        The satellites (default: the bundled catalogue, :func:`load_catalog`).
    **kwargs
        :func:`point`'s keywords ``attitude``, ``declination_deg``, ``refraction`` and
        ``linkage`` (each satellite's own ``polarisation_offset_deg`` is used).

    Returns
    -------
    PointingSolution
        One vectorised solution; ``.rows()`` gives a dict per satellite, ``.axis.in_range``
        whether this antenna can reach it.

    Raises
    ------
    ConfigError
        A site given as arrays, ``polarisation_offset_deg`` among the keywords, or an empty
        catalogue.
    """
    if np.ndim(latitude_deg) or np.ndim(longitude_deg) or np.ndim(height_m):
        raise ConfigError("survey takes one site: scalar latitude, longitude and height")
    if "polarisation_offset_deg" in kwargs:
        raise ConfigError("survey uses each satellite's own polarisation_offset_deg")
    cat = catalog if catalog is not None else builtin_catalog()
    sats = cat.satellites()
    if not sats:
        raise ConfigError("the satellite catalogue is empty")
    return point(latitude_deg, longitude_deg, sats, height_m, catalog=cat, **kwargs)
