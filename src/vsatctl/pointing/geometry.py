"""Geostationary look angles from a site on the WGS-84 ellipsoid (issue 6, part 1).

The site is given by its geodetic latitude, longitude (east positive) and height above the
WGS-84 ellipsoid; the satellite by its orbital longitude, on the equator at the geostationary
radius 42 164.17 km.  Both go to Earth-centred Earth-fixed (ECEF) Cartesian coordinates, the
line of sight is resolved on the site's local east-north-up (ENU) axes — "up" being the
ellipsoid normal, the direction an installer's level and plumb line give — and azimuth,
elevation, slant range and polarisation skew follow from plain vector algebra.

Spherical Earth vs WGS-84
-------------------------
The textbook formulas (:func:`look_angles_spherical`) put the site on a sphere and use the
geodetic latitude as if it were geocentric.  Measured against this module over every site that
sees the satellite (a 0.25 deg grid of latitude and longitude difference, height 0 m), with the
sphere's radius at the WGS-84 equatorial 6378.137 km, the sphere is off by at most
**0.033 deg in elevation** (largest near 48 deg latitude), **0.029 deg in azimuth** (near the
horizon) and **11.3 km in slant range**; with the 6371 km mean radius, 0.024 deg and 14.8 km.
For the Done-when site (Ames, Iowa, 300 m; SES-1 at 101 deg W) the sphere gives azimuth
190.931 / elevation 40.879 deg against 190.939 / 40.911 deg here.  The textbook skew,
``atan(sin(lon_site - lon_sat) / tan(lat))``, is off by up to 0.33 deg, nearly all of it
because it treats the satellite as infinitely far (no parallax); the ellipsoid adds at most
0.03 deg.  ``tests/test_pointing.py`` measures these figures again.

Polarisation skew
-----------------
A geostationary satellite's linear polarisation is referenced to its own north–south axis,
which is parallel to the Earth's axis.  Seen from the site, the "vertical" polarisation is
the Earth's axis projected on the plane normal to the line of sight; the feed's own
reference is the local vertical projected on the same plane.  The skew is the angle from the
feed's reference to the satellite's, **positive when the feed must be rotated clockwise as seen
from behind the dish looking at the satellite** (a right-handed rotation about the line of
sight).  A site in the northern hemisphere east of the satellite gets a positive skew.  Linear
polarisation repeats every 180 deg, so the skew is reported in (-90, 90].  At the
sub-satellite point the satellite is at the zenith, the local vertical has no component
across the beam, and the skew (like the azimuth) is undefined: NaN.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..errors import ConfigError, require_finite, require_in_range
from ..units import _out

WGS84_A_M = 6_378_137.0  #: WGS-84 semi-major (equatorial) axis [m]
WGS84_F = 1.0 / 298.257223563  #: WGS-84 flattening
WGS84_B_M = WGS84_A_M * (1.0 - WGS84_F)  #: WGS-84 semi-minor (polar) axis [m]
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)  #: WGS-84 first eccentricity squared
GEO_RADIUS_M = 42_164_170.0  #: geostationary orbit radius from the Earth's centre [m]
HEIGHT_RANGE_M = (-1000.0, 100_000.0)  #: admitted site heights above the ellipsoid [m]

# Below this sine of the zenith distance (6e-9 deg: a site within about half a millimetre of the
# sub-satellite point) the line of sight is taken as vertical: azimuth and skew are undefined.
# Near it they are real but change fast: 160 m away the skew can be anything.
_ZENITH_TOL = 1e-10


class _ArrayFields:
    """Base of the pointing result dataclasses: ``to_dict`` is the fields by name, arrays as
    lists."""

    def to_dict(self) -> dict:
        return {
            k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in asdict(self).items()
        }


def wrap_longitude_deg(longitude_deg, *, name: str = "longitude_deg"):
    """Wrap a longitude to (-180, 180] deg (east positive); 180 stays 180, -180 becomes 180.
    ``name`` names the input in the error for NaN or infinity."""
    x = require_finite(name, longitude_deg)
    # Values already in range pass untouched (no rounding from the modulo).
    return _out(np.where((x > -180.0) & (x <= 180.0), x, 180.0 - np.mod(180.0 - x, 360.0)))


def wrap_skew_deg(skew_deg):
    """Wrap a polarisation angle to (-90, 90] deg (linear polarisation repeats every 180 deg).
    NaN stays NaN."""
    x = np.asarray(skew_deg, dtype=float)
    return _out(np.where((x > -90.0) & (x <= 90.0), x, 90.0 - np.mod(90.0 - x, 180.0)))


def parse_longitude_deg(text: str, name: str = "--sat") -> float:
    """Read a longitude written as ``-101``, ``101W``, ``19.2E`` or ``19.2e`` (east positive).

    Raises
    ------
    ConfigError
        The text is not a number (with an optional E/W suffix) or is not finite.
    """
    t = str(text).strip().upper().replace("°", "")
    sign = 1.0
    if t[-1:] in ("E", "W"):
        sign = -1.0 if t[-1] == "W" else 1.0
        t = t[:-1].strip()
        if t.startswith(("-", "+")):
            t = "?"  # "-101W" is ambiguous
    if not t.isascii() or "_" in t:
        t = "?"  # float() reads full-width and other scripts' digits, and "1_0"
    try:
        value = float(t)
    except ValueError:
        raise ConfigError(
            f"{name} must be a longitude in degrees (east positive: -101, 101W, 19.2E), "
            f"got {text!r}"
        ) from None
    if not np.isfinite(value):
        raise ConfigError(f"{name} must be a finite longitude in degrees, got {text!r}")
    if abs(value) > 720:
        raise ConfigError(
            f"{name} must be a longitude within -720..720 deg (it is wrapped), got {text!r}"
        )
    return sign * value


def check_site(latitude_deg, longitude_deg, height_m=0.0):
    """Validate a site; return ``(latitude_deg, longitude_deg, height_m)`` as float arrays.

    Latitude must be within -90..90 deg, longitude within -720..720 deg (returned wrapped to
    (-180, 180], so the maths sees the wrapped value; a larger magnitude is a typo, not a
    longitude, and beyond 1e15 no digit of its wrap survives double precision), height
    within -1000..100 000 m above the ellipsoid (a ground, mast or airborne terminal).
    """
    lat = require_in_range("latitude_deg", latitude_deg, -90.0, 90.0, unit="deg")
    lon = require_in_range(
        "longitude_deg", longitude_deg, -720.0, 720.0, unit="deg", context="it is wrapped"
    )
    lon = np.asarray(wrap_longitude_deg(lon), dtype=float)
    h = require_in_range(
        "height_m", height_m, *HEIGHT_RANGE_M, unit="m", context="above the WGS-84 ellipsoid"
    )
    return lat, lon, h


def geodetic_to_ecef_m(latitude_deg, longitude_deg, height_m=0.0) -> np.ndarray:
    """ECEF position of a geodetic site on WGS-84.

    Parameters
    ----------
    latitude_deg, longitude_deg : float or array_like
        Geodetic latitude and longitude (east positive) [deg].
    height_m : float or array_like
        Height above the ellipsoid [m].

    Returns
    -------
    ndarray, shape (..., 3)
        X, Y, Z [m]: X towards (0 deg N, 0 deg E), Z along the Earth's axis to the north.
    """
    lat, lon, h = np.broadcast_arrays(*check_site(latitude_deg, longitude_deg, height_m))
    phi, lam = np.radians(lat), np.radians(lon)
    n = WGS84_A_M / np.sqrt(1.0 - WGS84_E2 * np.sin(phi) ** 2)  # prime-vertical radius
    return np.stack(
        [
            (n + h) * np.cos(phi) * np.cos(lam),
            (n + h) * np.cos(phi) * np.sin(lam),
            (n * (1.0 - WGS84_E2) + h) * np.sin(phi),
        ],
        axis=-1,
    )


def enu_axes(latitude_deg, longitude_deg) -> np.ndarray:
    """The local east, north and up unit vectors of a geodetic site, in ECEF.

    Returns
    -------
    ndarray, shape (..., 3, 3)
        ``axes[..., 0, :]`` east, ``[..., 1, :]`` north, ``[..., 2, :]`` up (the ellipsoid
        normal).  Multiplying an ECEF vector by ``axes`` gives its ENU components.
    """
    lat, lon = np.broadcast_arrays(
        np.asarray(latitude_deg, float), np.asarray(longitude_deg, float)
    )
    phi, lam = np.radians(lat), np.radians(lon)
    sp, cp, sl, cl = np.sin(phi), np.cos(phi), np.sin(lam), np.cos(lam)
    zero = np.zeros_like(phi)
    east = np.stack([-sl, cl, zero], axis=-1)
    north = np.stack([-sp * cl, -sp * sl, cp], axis=-1)
    up = np.stack([cp * cl, cp * sl, sp], axis=-1)
    return np.stack([east, north, up], axis=-2)


def signed_angle_about(axis: np.ndarray, ref: np.ndarray, vec: np.ndarray) -> np.ndarray:
    """Right-handed angle [rad] about the unit vector ``axis`` from ``ref`` to ``vec``, both
    projected on the plane normal to ``axis``; NaN where ``ref`` has no such component.

    Looking along ``axis`` (from behind the dish towards the satellite) a positive angle is
    clockwise.  Shapes broadcast over the leading axes; the last axis holds x, y, z.
    """
    r = ref - np.sum(ref * axis, axis=-1, keepdims=True) * axis
    v = vec - np.sum(vec * axis, axis=-1, keepdims=True) * axis
    ang = np.arctan2(np.sum(axis * np.cross(r, v), axis=-1), np.sum(r * v, axis=-1))
    degenerate = np.linalg.norm(r, axis=-1) < _ZENITH_TOL * np.linalg.norm(ref, axis=-1)
    return np.where(degenerate, np.nan, ang)


def radio_refraction_deg(elevation_deg, height_m=0.0):
    """Tropospheric ray bending of a radio wave for a true (geometric) elevation.

    ITU-R P.834 (section 1) gives the bending for the *apparent* elevation theta [deg] in a
    reference atmosphere: ``tau = 1 / (1.314 + 0.6437 theta + 0.02869 theta^2 + h (0.2305 +
    0.09428 theta + 0.01096 theta^2) + 0.008583 h^2)`` deg, h the site height [km].  The
    apparent elevation solves ``theta = theta0 + tau(h, theta)``, found here by fixed-point
    iteration.  The recommendation derives it for h = 0..3 km; it is evaluated as is above.

    Parameters
    ----------
    elevation_deg : float or array_like
        True elevation theta0 [deg].  Below 0 deg (under the geometric horizon) the bending
        is taken as 0: such a satellite is reported not visible.
    height_m : float or array_like
        Site height [m] (negative heights are taken as 0).

    Returns
    -------
    float or ndarray
        tau [deg], to add to the true elevation (h = 0): 0.59 deg at a true elevation of 0
        (0.76 deg at an apparent 0), 0.078 deg at 11.6 deg, 0.013 deg at 41 deg.  The
        formula is fitted for low elevations (up to 10 deg); towards the zenith it levels off
        at 0.0034 deg where the true bending goes to 0 — an overestimate of a few thousandths
        of a degree, far inside the SF1200's 1.4 deg beam.
    """
    th0 = require_finite("elevation_deg", elevation_deg)
    h_km = np.maximum(require_finite("height_m", height_m), 0.0) / 1000.0

    def tau(th):
        return 1.0 / (
            1.314
            + 0.6437 * th
            + 0.02869 * th**2
            + h_km * (0.2305 + 0.09428 * th + 0.01096 * th**2)
            + 0.008583 * h_km**2
        )

    th = np.maximum(th0, 0.0)
    for _ in range(40):  # contraction factor |dtau/dtheta| < 0.4: converges to 1e-15
        th = np.maximum(th0, 0.0) + tau(th)
    return _out(np.where(th0 >= 0.0, th - th0, 0.0))


@dataclass(frozen=True)
class LookAngles(_ArrayFields):
    """Where a geostationary satellite is, seen from a site.  Floats or arrays of one shape.

    Attributes
    ----------
    satellite_longitude_deg : orbital longitude, wrapped to (-180, 180] [deg east]
    azimuth_deg : true azimuth, clockwise from true north, in [0, 360) [deg]; NaN at the zenith
    elevation_deg : elevation above the local horizontal plane [deg]; geometric unless
        refraction was asked for, then apparent (geometric + ``refraction_deg``)
    range_km : slant range site to satellite [km]
    skew_deg : polarisation skew in (-90, 90] [deg], positive = rotate the feed clockwise seen
        from behind the dish; includes the polarisation offset; NaN at the sub-satellite point
    visible : the satellite is above the local horizontal plane (``elevation_deg > 0``)
    refraction_deg : ray bending added to the elevation (0 when refraction is off) [deg]
    azimuth_magnetic_deg : azimuth from magnetic north, ``azimuth_deg - declination_deg``
        in [0, 360) [deg]; NaN when no declination was given
    """

    satellite_longitude_deg: np.ndarray
    azimuth_deg: np.ndarray
    elevation_deg: np.ndarray
    range_km: np.ndarray
    skew_deg: np.ndarray
    visible: np.ndarray
    refraction_deg: np.ndarray
    azimuth_magnetic_deg: np.ndarray


def _bool_out(x):
    """Scalar in -> bool out; array in -> array out."""
    return bool(x) if np.ndim(x) == 0 else x


def look_angles(
    latitude_deg,
    longitude_deg,
    satellite_longitude_deg,
    height_m=0.0,
    *,
    polarisation_offset_deg=0.0,
    declination_deg=None,
    refraction: bool = False,
) -> LookAngles:
    """Look angles of a geostationary satellite from a site on the WGS-84 ellipsoid.

    Vectorised: every argument broadcasts; scalars in give floats out.

    Parameters
    ----------
    latitude_deg : float or array_like
        Geodetic latitude of the site, -90..90 [deg].
    longitude_deg : float or array_like
        Longitude of the site, east positive, any value (wrapped) [deg].
    satellite_longitude_deg : float or array_like
        Orbital longitude of the satellite, east positive, any value (wrapped) [deg].
    height_m : float or array_like
        Site height above the WGS-84 ellipsoid, -1000..100 000 [m] (not above sea level: the
        geoid lies up to about 100 m off; 100 m of height moves the elevation by < 0.001 deg).
    polarisation_offset_deg : float or array_like
        The satellite's polarisation offset, added to the geometric skew, -90..90 [deg].
    declination_deg : float or array_like, optional
        Magnetic declination, east positive, -180..180 [deg]; gives ``azimuth_magnetic_deg``.
    refraction : bool
        Add the ITU-R P.834 radio ray bending (:func:`radio_refraction_deg`) to the elevation.
        Off by default: the result is the geometric elevation.

    Returns
    -------
    LookAngles

    Raises
    ------
    OutOfRangeError
        A latitude, height, offset or declination outside its range, or NaN.

    Examples
    --------
    >>> la = look_angles(42.0308, -93.6319, -101.0, 300.0)
    >>> round(la.azimuth_deg, 2), round(la.elevation_deg, 2), round(la.range_km)
    (190.94, 40.91, 37703)
    """
    lat, lon, h = check_site(latitude_deg, longitude_deg, height_m)
    sat = np.asarray(
        wrap_longitude_deg(satellite_longitude_deg, name="satellite_longitude_deg"), dtype=float
    )
    offset = require_in_range(
        "polarisation_offset_deg", polarisation_offset_deg, -90.0, 90.0, unit="deg"
    )
    lat, lon, h, sat, offset = np.broadcast_arrays(lat, lon, h, sat, offset)

    lam_s = np.radians(sat)
    sat_ecef = GEO_RADIUS_M * np.stack([np.cos(lam_s), np.sin(lam_s), np.zeros_like(lam_s)], -1)
    axes = enu_axes(lat, lon)
    d = np.einsum("...ij,...j->...i", axes, sat_ecef - geodetic_to_ecef_m(lat, lon, h))
    rng = np.linalg.norm(d, axis=-1)
    k = d / rng[..., None]  # unit line of sight, ENU
    horiz = np.hypot(k[..., 0], k[..., 1])
    zenith = horiz < _ZENITH_TOL
    az = np.where(zenith, np.nan, np.mod(np.degrees(np.arctan2(k[..., 0], k[..., 1])), 360.0))
    el = np.degrees(np.arctan2(k[..., 2], horiz))

    up = np.broadcast_to([0.0, 0.0, 1.0], k.shape)
    earth_axis = axes[..., :, 2]  # ECEF z in ENU: (0, cos lat, sin lat)
    skew = wrap_skew_deg(np.degrees(signed_angle_about(k, up, earth_axis)) + offset)

    refr = np.asarray(radio_refraction_deg(el, h), float) if refraction else np.zeros_like(el)
    # the ITU fit overshoots the zenith by < 0.004 deg: the apparent elevation stops at 90
    apparent = np.minimum(el + refr, 90.0)
    refr, el = apparent - el, apparent
    if declination_deg is None:
        mag = np.full_like(el, np.nan)
    else:
        dec = require_in_range("declination_deg", declination_deg, -180.0, 180.0, unit="deg")
        mag = np.mod(az - dec, 360.0)
    return LookAngles(
        satellite_longitude_deg=_out(sat),
        azimuth_deg=_out(az),
        elevation_deg=_out(el),
        range_km=_out(rng / 1000.0),
        skew_deg=_out(np.asarray(skew)),
        visible=_bool_out(el > 0.0),
        refraction_deg=_out(refr),
        azimuth_magnetic_deg=_out(np.asarray(mag, float)),
    )


def look_angles_spherical(
    latitude_deg,
    longitude_deg,
    satellite_longitude_deg,
    height_m=0.0,
    *,
    earth_radius_m: float = WGS84_A_M,
) -> LookAngles:
    """The textbook spherical-Earth look angles, for comparison only (see the module notes).

    With ``d = lon_sat - lon_site`` and ``cos g = cos(lat) cos(d)`` (g: the central angle),
    ``el = atan2(cos g - R / r_geo, sin g)``, ``az = atan2(sin d, -sin(lat) cos(d))``,
    ``range = sqrt(r_geo^2 + R^2 - 2 r_geo R cos g)`` and
    ``skew = atan(sin(-d) / tan(lat))``, with ``R = earth_radius_m + height_m``.
    The geodetic latitude is used as if it were geocentric, as the textbooks do.
    """
    lat, lon, h = check_site(latitude_deg, longitude_deg, height_m)
    sat = np.asarray(
        wrap_longitude_deg(satellite_longitude_deg, name="satellite_longitude_deg"), dtype=float
    )
    phi, dl = np.radians(lat), np.radians(sat - lon)
    cos_g = np.cos(phi) * np.cos(dl)
    sin_g = np.sqrt(np.maximum(1.0 - cos_g**2, 0.0))
    radius = earth_radius_m + h
    el = np.degrees(np.arctan2(cos_g - radius / GEO_RADIUS_M, sin_g))
    zenith = sin_g < _ZENITH_TOL
    az = np.where(
        zenith, np.nan, np.mod(np.degrees(np.arctan2(np.sin(dl), -np.sin(phi) * np.cos(dl))), 360)
    )
    rng = np.sqrt(GEO_RADIUS_M**2 + radius**2 - 2.0 * GEO_RADIUS_M * radius * cos_g)
    skew = np.where(
        zenith,
        np.nan,
        wrap_skew_deg(np.degrees(np.arctan2(-np.sin(dl) * np.cos(phi), np.sin(phi)))),
    )
    el, az, rng, skew, sat = np.broadcast_arrays(el, az, rng, skew, sat)
    return LookAngles(
        satellite_longitude_deg=_out(sat),
        azimuth_deg=_out(az),
        elevation_deg=_out(el),
        range_km=_out(rng / 1000.0),
        skew_deg=_out(skew),
        visible=_bool_out(el > 0.0),
        refraction_deg=_out(np.zeros_like(el)),
        azimuth_magnetic_deg=_out(np.full_like(el, np.nan)),
    )
