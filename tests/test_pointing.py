"""Pointing geometry (issue 6): WGS-84 look angles, skew, refraction, against an independent
implementation written here and against exact closed forms."""

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from vsatctl import OutOfRangeError
from vsatctl.pointing import (
    GEO_RADIUS_M,
    WGS84_A_M,
    geodetic_to_ecef_m,
    look_angles,
    look_angles_spherical,
    radio_refraction_deg,
    wrap_longitude_deg,
    wrap_skew_deg,
)

INDEP_DEG = 0.001  # issue 6: an independent method must agree to <= 0.001 deg
EXACT_DEG = 1e-9  # closed forms: numerical noise only
RANGE_M = 1e-3  # slant range against the independent method [m]

# ---------------------------------------------------------------------------------------------
# The independent method: the WGS-84 site from the *parametric* (reduced) latitude, the local
# vertical from the gradient of the ellipsoid's implicit equation, east = z x up, and the skew
# as the angle between the plane (line of sight, local vertical) and the plane (line of sight,
# Earth's axis) from their normals.  No formula is shared with vsatctl.pointing.
A = 6378137.0
B = A * (1 - 1 / 298.257223563)


def _unit(v):
    return v / np.linalg.norm(v)


def independent_look(lat_deg, lon_deg, sat_lon_deg, h_m=0.0):
    phi, lam = math.radians(lat_deg), math.radians(lon_deg)
    beta = math.atan2(B * math.sin(phi), A * math.cos(phi))  # tan(beta) = (b/a) tan(phi)
    surface = np.array(
        [A * math.cos(beta) * math.cos(lam), A * math.cos(beta) * math.sin(lam), B * math.sin(beta)]
    )
    up = _unit(surface * np.array([1 / A**2, 1 / A**2, 1 / B**2]))  # gradient of x²/a²+…
    site = surface + h_m * up
    sl = math.radians(sat_lon_deg)
    sat = GEO_RADIUS_M * np.array([math.cos(sl), math.sin(sl), 0.0])
    d = sat - site
    k = _unit(d)
    zhat = np.array([0.0, 0.0, 1.0])
    east = (
        _unit(np.cross(zhat, up))
        if abs(lat_deg) < 90
        else np.array([-math.sin(lam), math.cos(lam), 0])
    )
    north = np.cross(up, east)
    el = math.degrees(math.asin(np.clip(k @ up, -1, 1)))
    az = math.degrees(math.atan2(k @ east, k @ north)) % 360.0
    n1, n2 = np.cross(k, up), np.cross(k, zhat)
    skew = math.degrees(math.atan2(k @ np.cross(n1, n2), n1 @ n2))
    skew = 90.0 - (90.0 - skew) % 180.0
    return az, el, float(np.linalg.norm(d)), skew


def ang_diff(a, b, period=360.0):
    return abs((a - b + period / 2) % period - period / 2)


# (lat, lon, sat_lon, h_m): both hemispheres, both sides of the satellite, the antimeridian,
# near the zenith, near the horizon, high altitude.
CASES = [
    (42.0308, -93.6319, -101.0, 300.0),  # Ames, Iowa: NH, east of the satellite
    (48.1, 11.6, 19.2, 520.0),  # Munich: NH, west of the satellite
    (-33.9, 18.4, 28.2, 10.0),  # Cape Town: SH, west of the satellite
    (-37.8, 145.0, 138.0, 30.0),  # Melbourne: SH, east of the satellite
    (-41.3, 174.8, -179.5, 0.0),  # Wellington, satellite across the antimeridian
    (64.8, -147.7, 179.9, 150.0),  # Fairbanks, satellite across the antimeridian
    (0.5, -100.5, -101.0, 0.0),  # near the zenith
    (1e-3, 0.0, 1e-3, 0.0),  # 160 m from the sub-satellite point
    (78.2, 15.6, 0.0, 10.0),  # Svalbard: near the horizon
    (-70.0, 40.0, 100.0, 0.0),  # Antarctica: below the horizon
    (30.0, 0.0, 10.0, 12_000.0),  # an aircraft at 12 km
    (30.0, 0.0, 10.0, 100_000.0),  # the top of the admitted heights
    (89.9, 0.0, 0.0, 0.0),  # near the pole: not visible
]


@pytest.mark.parametrize("lat, lon, sat, h", CASES, ids=[str(c) for c in CASES])
def test_look_angles_agree_with_an_independent_method(lat, lon, sat, h):
    la = look_angles(lat, lon, sat, h)
    az, el, rng, skew = independent_look(lat, lon, sat, h)
    assert ang_diff(la.azimuth_deg, az) <= INDEP_DEG
    assert la.elevation_deg == pytest.approx(el, abs=INDEP_DEG)
    assert la.range_km * 1000 == pytest.approx(rng, abs=RANGE_M)
    assert ang_diff(la.skew_deg, skew, 180.0) <= INDEP_DEG
    assert la.visible == (el > 0)


@settings(max_examples=300, deadline=None)
@given(
    lat=st.floats(-89.0, 89.0),
    lon=st.floats(-540.0, 540.0),
    sat=st.floats(-540.0, 540.0),
    h=st.floats(-500.0, 100_000.0),
)
def test_look_angles_agree_with_the_independent_method_everywhere(lat, lon, sat, h):
    la = look_angles(lat, lon, sat, h)
    az, el, rng, skew = independent_look(lat, lon, sat, h)
    if abs(el) < 89.9:  # azimuth and skew are ill-conditioned right at the zenith
        assert ang_diff(la.azimuth_deg, az) <= INDEP_DEG
        assert ang_diff(la.skew_deg, skew, 180.0) <= INDEP_DEG
    assert la.elevation_deg == pytest.approx(el, abs=INDEP_DEG)
    assert la.range_km * 1000 == pytest.approx(rng, rel=1e-9)


def test_issue_done_when_ames_iowa_to_101_west():
    # Issue 6 "Done when": azimuth ~ 190.94, elevation ~ 40.91 deg (WGS-84), quoted to 0.01 deg:
    # tolerance 0.005 deg.
    la = look_angles(42.0308, -93.6319, -101.0, 300.0)
    assert la.azimuth_deg == pytest.approx(190.94, abs=0.005)
    assert la.elevation_deg == pytest.approx(40.91, abs=0.005)
    assert la.visible is True


def test_sub_satellite_point_is_the_zenith_at_geo_altitude_with_undefined_skew():
    # Exact: on the equator the ellipsoid normal is radial; range = 42164.17 - 6378.137 km.
    la = look_angles(0.0, -101.0, -101.0)
    assert la.elevation_deg == pytest.approx(90.0, abs=EXACT_DEG)
    assert la.range_km == pytest.approx((GEO_RADIUS_M - WGS84_A_M) / 1000, abs=1e-9)
    assert math.isnan(la.skew_deg) and math.isnan(la.azimuth_deg)
    assert la.visible is True


@pytest.mark.parametrize("dlon", [-60.0, -20.0, -1.0, 1.0, 20.0, 60.0])
def test_equatorial_site_matches_the_exact_circle_geometry(dlon):
    # On the equator the ellipsoid is locally a circle of radius a in the equatorial plane:
    # el = atan2(cos d - a/r, sin d) exactly, azimuth due east/west, skew 90 (horizontal pol.).
    la = look_angles(0.0, 10.0, 10.0 + dlon)
    d = math.radians(abs(dlon))
    el = math.degrees(math.atan2(math.cos(d) - WGS84_A_M / GEO_RADIUS_M, math.sin(d)))
    assert la.elevation_deg == pytest.approx(el, abs=EXACT_DEG)
    assert la.azimuth_deg == pytest.approx(90.0 if dlon > 0 else 270.0, abs=EXACT_DEG)
    assert la.skew_deg == pytest.approx(90.0, abs=1e-7)


@pytest.mark.parametrize("lat", [-60.0, -30.0, 30.0, 60.0])
def test_site_on_the_satellite_meridian_looks_due_south_or_north_with_zero_skew(lat):
    la = look_angles(lat, -40.0, -40.0)
    assert la.azimuth_deg == pytest.approx(180.0 if lat > 0 else 0.0, abs=EXACT_DEG)
    assert la.skew_deg == pytest.approx(0.0, abs=EXACT_DEG)


def test_from_the_pole_the_satellite_is_8_6_degrees_below_the_horizon():
    # Exact: site (0, 0, b), satellite (r, 0, 0): el = -atan(b / r) = -8.60 deg.
    la = look_angles(90.0, 0.0, 0.0)
    assert la.elevation_deg == pytest.approx(-math.degrees(math.atan2(B, GEO_RADIUS_M)), abs=1e-9)
    assert la.visible is False


def test_skew_sign_convention_northern_site_east_of_the_satellite_is_positive():
    # Issue 6 convention: NH, site east of the satellite -> positive; mirror images flip it.
    assert look_angles(45.0, 10.0, 0.0).skew_deg > 0
    assert look_angles(45.0, -10.0, 0.0).skew_deg < 0
    assert look_angles(-45.0, 10.0, 0.0).skew_deg < 0
    assert look_angles(-45.0, -10.0, 0.0).skew_deg > 0
    # Textbook (parallax-free) value atan(sin 10 / tan 45) = 9.85 deg; parallax adds ~0.08.
    assert look_angles(45.0, 10.0, 0.0).skew_deg == pytest.approx(9.85, abs=0.2)


@settings(max_examples=200, deadline=None)
@given(lat=st.floats(0.5, 80.0), dlon=st.floats(0.5, 80.0))
def test_mirror_symmetries_of_azimuth_and_skew(lat, dlon):
    ne = look_angles(lat, dlon, 0.0)
    nw = look_angles(lat, -dlon, 0.0)
    se = look_angles(-lat, dlon, 0.0)
    assert nw.elevation_deg == pytest.approx(ne.elevation_deg, abs=1e-9)
    assert ang_diff(nw.azimuth_deg, 360.0 - ne.azimuth_deg) < 1e-9
    assert ang_diff(se.azimuth_deg, 180.0 - ne.azimuth_deg) < 1e-9
    assert ang_diff(nw.skew_deg, -ne.skew_deg, 180) < 1e-9
    assert ang_diff(se.skew_deg, -ne.skew_deg, 180) < 1e-9


def test_antimeridian_is_seamless():
    # Shifting every longitude by 180 deg changes nothing; wrapped inputs are the same.
    a = look_angles(-41.3, 179.5, -179.5)
    b = look_angles(-41.3, -0.5, 0.5)
    c = look_angles(-41.3, -180.5, 180.5)
    for x in (b, c):
        assert x.elevation_deg == pytest.approx(a.elevation_deg, abs=1e-9)
        assert ang_diff(x.azimuth_deg, a.azimuth_deg) < 1e-9
        assert x.skew_deg == pytest.approx(a.skew_deg, abs=1e-9)
    assert look_angles(0, 0, 180.0).satellite_longitude_deg == 180.0
    assert look_angles(0, 0, -180.0).satellite_longitude_deg == 180.0


def test_near_the_horizon_visibility_flips_at_zero_elevation():
    lat = np.linspace(81.0, 81.6, 601)
    la = look_angles(lat, 0.0, 0.0)
    assert np.all(la.visible == (la.elevation_deg > 0))
    assert la.visible[0] and not la.visible[-1]
    i = int(np.argmax(~la.visible))
    assert abs(la.elevation_deg[i]) < 0.01  # the edge is sampled finely


def test_height_lowers_the_elevation_slightly_and_shortens_the_range():
    # Climbing along the local vertical takes away some of the satellite's height above the
    # site: the satellite sinks by about h cos(el) / range rad (12 km: 0.011 deg) and comes
    # nearer by about h sin(el).
    low = look_angles(30.0, 0.0, 10.0, 0.0)
    high = look_angles(30.0, 0.0, 10.0, 12_000.0)
    el = math.radians(low.elevation_deg)
    drop = math.degrees(12_000.0 * math.cos(el) / (low.range_km * 1000))
    assert low.elevation_deg - high.elevation_deg == pytest.approx(drop, rel=0.01)
    assert low.range_km - high.range_km == pytest.approx(12.0 * math.sin(el), rel=0.01)


@settings(max_examples=200, deadline=None)
@given(
    lat=st.floats(-90.0, 90.0),
    lon=st.floats(-180.0, 180.0),
    sat=st.floats(-180.0, 180.0),
    h=st.floats(-1000.0, 100_000.0),
)
@example(lat=1e-9, lon=0.0, sat=0.0, h=0.0)  # a hair off the sub-satellite point
def test_round_trip_site_plus_look_vector_is_the_satellite(lat, lon, sat, h):
    # ENU -> ECEF: site + range * (az, el) must land on the geostationary satellite.
    la = look_angles(lat, lon, sat, h)
    az = 0.0 if math.isnan(la.azimuth_deg) else math.radians(la.azimuth_deg)
    el = math.radians(la.elevation_deg)
    phi, lam = math.radians(lat), math.radians(lon)
    east = np.array([-math.sin(lam), math.cos(lam), 0])
    north = np.array(
        [-math.sin(phi) * math.cos(lam), -math.sin(phi) * math.sin(lam), math.cos(phi)]
    )
    up = np.array([math.cos(phi) * math.cos(lam), math.cos(phi) * math.sin(lam), math.sin(phi)])
    k = math.cos(el) * (math.sin(az) * east + math.cos(az) * north) + math.sin(el) * up
    got = geodetic_to_ecef_m(lat, lon, h) + la.range_km * 1000 * k
    s = math.radians(sat)
    # an undefined azimuth (NaN within a hair of the sub-satellite point) is replaced by 0
    # above: the horizontal part, range * cos(el), may then point the wrong way (hypothesis
    # found 1.5 mm at lat 1e-9 deg); otherwise the round trip closes to 1 mm
    tol = 1e-3 + (2 * la.range_km * 1000 * math.cos(el) if math.isnan(la.azimuth_deg) else 0)
    assert got == pytest.approx(
        [GEO_RADIUS_M * math.cos(s), GEO_RADIUS_M * math.sin(s), 0], abs=tol
    )


def _ecef_to_geodetic(xyz):
    """Bowring-style iteration (test-only inverse)."""
    x, y, z = xyz
    e2 = 1 - (B / A) ** 2
    p = math.hypot(x, y)
    lon = math.degrees(math.atan2(y, x))
    phi = math.atan2(z, p * (1 - e2))
    for _ in range(20):
        n = A / math.sqrt(1 - e2 * math.sin(phi) ** 2)
        h = p / math.cos(phi) - n if abs(phi) < 1.5 else z / math.sin(phi) - n * (1 - e2)
        phi = math.atan2(z, p * (1 - e2 * n / (n + h)))
    return math.degrees(phi), lon, h


@settings(max_examples=200, deadline=None)
@given(lat=st.floats(-89.9, 89.9), lon=st.floats(-179.9, 179.9), h=st.floats(-1000, 100_000))
def test_round_trip_geodetic_to_ecef_and_back(lat, lon, h):
    lat2, lon2, h2 = _ecef_to_geodetic(geodetic_to_ecef_m(lat, lon, h))
    assert lat2 == pytest.approx(lat, abs=1e-9)
    assert ang_diff(lon2, lon) < 1e-9
    assert h2 == pytest.approx(h, abs=1e-5)


def test_ecef_of_known_points():
    # WGS-84 definition: equator/prime meridian at (a, 0, 0); the pole at (0, 0, b).
    assert geodetic_to_ecef_m(0, 0, 0) == pytest.approx([WGS84_A_M, 0, 0], abs=1e-6)
    assert geodetic_to_ecef_m(90, 0, 0) == pytest.approx([0, 0, B], abs=1e-6)
    assert geodetic_to_ecef_m(0, 90, 100) == pytest.approx([0, WGS84_A_M + 100, 0], abs=1e-6)


def test_vector_call_equals_scalar_calls():
    lat = np.array([[42.0, -33.9, 0.0], [60.0, 10.0, -80.0]])
    lon = np.array([-93.6, 18.4, -101.0])
    sat = -101.0
    v = look_angles(lat, lon, sat, 100.0, declination_deg=3.0)
    assert np.shape(v.azimuth_deg) == (2, 3)
    for i in range(2):
        for j in range(3):
            s = look_angles(lat[i, j], lon[j], sat, 100.0, declination_deg=3.0)
            for f in (
                "azimuth_deg",
                "elevation_deg",
                "range_km",
                "skew_deg",
                "azimuth_magnetic_deg",
            ):
                np.testing.assert_allclose(getattr(v, f)[i, j], getattr(s, f), atol=1e-12)
            assert v.visible[i, j] == s.visible
    assert isinstance(look_angles(1.0, 2.0, 3.0).elevation_deg, float)
    assert isinstance(look_angles(1.0, 2.0, 3.0).visible, bool)


def test_magnetic_azimuth_subtracts_an_east_declination():
    la = look_angles(42.0308, -93.6319, -101.0, 300.0, declination_deg=2.5)
    assert la.azimuth_magnetic_deg == pytest.approx(la.azimuth_deg - 2.5, abs=1e-12)
    assert math.isnan(look_angles(42.0308, -93.6319, -101.0).azimuth_magnetic_deg)
    assert look_angles(
        0.0, -20.0, -10.0, declination_deg=-10
    ).azimuth_magnetic_deg == pytest.approx(100.0, abs=1e-9)


def test_polarisation_offset_adds_to_the_skew_and_wraps():
    base = look_angles(45.0, 10.0, 0.0).skew_deg
    assert look_angles(45.0, 10.0, 0.0, polarisation_offset_deg=5).skew_deg == pytest.approx(
        base + 5
    )
    wrapped = look_angles(45.0, 10.0, 0.0, polarisation_offset_deg=85).skew_deg
    assert wrapped == pytest.approx(base + 85 - 180)
    assert -90 < wrapped <= 90


@settings(max_examples=200, deadline=None)
@given(x=st.floats(-1e4, 1e4))
def test_wrapping_keeps_the_angle_and_lands_in_range(x):
    w = wrap_longitude_deg(x)
    assert -180 < w <= 180 and ang_diff(w, x) < 1e-9
    s = wrap_skew_deg(x)
    assert -90 < s <= 90 and ang_diff(s, x, 180.0) < 1e-9


def test_refraction_is_off_by_default_and_follows_itu_r_p834_when_on():
    geo = look_angles(60.0, 0.0, -40.0)
    assert geo.refraction_deg == 0.0
    app = look_angles(60.0, 0.0, -40.0, refraction=True)
    tau = app.refraction_deg
    # ITU-R P.834 eq. (9), h = 0: tau is a function of the *apparent* elevation.
    th = app.elevation_deg
    assert tau == pytest.approx(1 / (1.314 + 0.6437 * th + 0.02869 * th**2), rel=1e-12)
    assert app.elevation_deg == pytest.approx(geo.elevation_deg + tau, abs=1e-12)
    # Magnitudes: 0.59 deg at a true elevation of 0 (0.76 deg at an apparent 0), 0.078 at 11.6.
    assert radio_refraction_deg(0.0) == pytest.approx(0.5875, abs=1e-4)
    assert radio_refraction_deg(11.6) == pytest.approx(0.0785, abs=1e-4)
    assert radio_refraction_deg(-2.0) == 0.0  # under the horizon: not applied
    assert radio_refraction_deg(10.0, 3000.0) < radio_refraction_deg(10.0)  # thinner air
    r = radio_refraction_deg(np.linspace(0, 90, 91))
    assert np.all(np.diff(r) < 0)


def test_spherical_formula_differs_from_wgs84_by_the_documented_amount():
    # The module docstring of vsatctl.pointing.geometry quotes these maxima over all visible
    # sites (0.25 deg grid, h = 0, R = 6378.137 km): elevation 0.033 deg, azimuth 0.029 deg,
    # range 11.3 km, skew 0.33 deg; R = 6371 km: elevation 0.024 deg, range 14.8 km.
    g = np.arange(-81.5, 81.51, 0.25)
    lat, dlon = np.meshgrid(g, g)
    w = look_angles(lat, dlon, 0.0)
    vis = w.elevation_deg > 0
    for radius, el_max, rng_max in ((WGS84_A_M, 0.033, 11.3), (6371e3, 0.024, 14.8)):
        s = look_angles_spherical(lat, dlon, 0.0, earth_radius_m=radius)
        d_el = np.abs(w.elevation_deg - s.elevation_deg)[vis].max()
        d_rng = np.abs(w.range_km - s.range_km)[vis].max()
        assert d_el == pytest.approx(el_max, abs=0.0005)
        assert d_rng == pytest.approx(rng_max, abs=0.05)
    s = look_angles_spherical(lat, dlon, 0.0)
    d_az = np.nanmax(np.abs((w.azimuth_deg - s.azimuth_deg + 180) % 360 - 180)[vis])
    d_skew = np.nanmax(np.abs((w.skew_deg - s.skew_deg + 90) % 180 - 90)[vis])
    assert d_az == pytest.approx(0.029, abs=0.0005)
    assert d_skew == pytest.approx(0.33, abs=0.005)
    # Done-when site: the sphere gives 190.931 / 40.879 deg against 190.939 / 40.911 deg.
    sph = look_angles_spherical(42.0308, -93.6319, -101.0, 300.0)
    assert (round(sph.azimuth_deg, 3), round(sph.elevation_deg, 3)) == (190.931, 40.879)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"latitude_deg": 95.0}, "latitude_deg must be within -90..90 deg, got 95"),
        ({"latitude_deg": -90.5}, "latitude_deg must be within -90..90 deg, got -90.5"),
        ({"latitude_deg": float("nan")}, "latitude_deg must be a finite number, got nan"),
        ({"longitude_deg": float("inf")}, "longitude_deg must be a finite number, got inf"),
        ({"satellite_longitude_deg": float("nan")}, "satellite_longitude_deg must be a finite"),
        ({"height_m": 2e5}, "height_m must be within -1000..100000 m"),
        ({"polarisation_offset_deg": 100.0}, "polarisation_offset_deg must be within -90..90"),
        ({"declination_deg": 200.0}, "declination_deg must be within -180..180 deg, got 200"),
    ],
)
def test_bad_input_is_one_clear_error(kwargs, message):
    args = {"latitude_deg": 40.0, "longitude_deg": 0.0, "satellite_longitude_deg": 0.0}
    args.update(kwargs)
    with pytest.raises(OutOfRangeError) as info:
        look_angles(**args)
    assert message in str(info.value)
    assert isinstance(info.value, ValueError)
