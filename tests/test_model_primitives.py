"""Issue 28, item 3: one copy of each model.  The Lagrange terms and the friction band are
scalar primitives of plant/body.py, evaluated by the kernel and by the derivation module
alike; here each primitive itself is checked against an independent derivation (finite
differences of the potential from linkage_math's forward kinematics, tests/_potential.py), so a
sign error or a dropped factor in the one copy fails here, not only in a comparison of two
copies."""

import ast
import math
from pathlib import Path

import pytest

from _potential import heights_m
from vsatctl import linkage_math as lm
from vsatctl.plant import body as B
from vsatctl.plant import lagrange as L
from vsatctl.plant.lagrange import NonlinearDynamics
from vsatctl.plant.params import G_M_S2

STROKES = (0.004, 0.03, 0.07, 0.11, 0.15, 0.18, 0.198)
H = 1e-6  # central differences: truncation ~1e-9 of the forces here


@pytest.fixture(scope="module")
def dyn(profile):
    return NonlinearDynamics(profile)


def _pose(dyn, x):
    """The kernel's pose terms at x: (cos theta1, sin theta1, sin phi, cos phi, sin theta_b,
    cos elevation)."""
    p = dyn.params
    ct, st, _, _, sphi, cphi, stb, _ = L.pose(x, p)
    return ct, st, sphi, cphi, stb, B.load_cos_elevation(ct, st, p[L.COS_OFF], p[L.SIN_OFF])


def _minus_du_dx(f, x):
    return -(f(x + H) - f(x - H)) / (2 * H)


@pytest.mark.parametrize("x", STROKES)
def test_gravity_primitive_is_minus_du_dx_for_each_mass(dyn, x):
    # each lumped mass on its own (a sign error in either term would not hide behind the
    # other): Ma Ra against -d(g Ma y_a)/dx, Mm L1 against -d(g Mm y_m)/dx
    a = dyn.linkage.geometry
    ma, ra, mm = (dyn.params[i] for i in (L.MA, L.RA, L.MM))
    ct, _, sphi, _, stb, _ = _pose(dyn, x)
    arm = a.crank_m * sphi
    q_a = B.lagrange_gravity(stb, ct, arm, ma * ra, 0.0)
    q_m = B.lagrange_gravity(stb, ct, arm, 0.0, mm * a.crank_m)
    assert q_a == pytest.approx(
        _minus_du_dx(lambda s: G_M_S2 * ma * heights_m(dyn, s)[0], x), rel=1e-6, abs=1e-6
    )
    assert q_m == pytest.approx(
        _minus_du_dx(lambda s: G_M_S2 * mm * heights_m(dyn, s)[1], x), rel=1e-6, abs=1e-6
    )
    # and the kernel's sum through the derivation module's wrapper
    assert dyn.gravity_force_n(x) == pytest.approx(q_a + q_m, rel=1e-12, abs=1e-9)


@pytest.mark.parametrize("x", STROKES)
@pytest.mark.parametrize("lever", [0.14, -0.5])
def test_load_force_primitive_is_minus_du_dx(dyn, x, lever):
    # a point load at height -lever sin(elevation): behind the reflector (+0.14 m), on the
    # feedhorn (-0.5 m)
    ct, _, sphi, _, _, cel = _pose(dyn, x)
    f = B.load_force(14.0, lever, cel, dyn.linkage.geometry.crank_m * sphi)
    want = _minus_du_dx(lambda s: -G_M_S2 * 14.0 * lever * heights_m(dyn, s)[2], x)
    assert f == pytest.approx(want, rel=1e-6, abs=1e-6)


@pytest.mark.parametrize("x", STROKES)
def test_crank_rates_and_the_load_inertia_against_the_kinematics(dyn, x):
    # theta1' and theta1'' by differences of linkage_math's crank angle; the load's inertia
    # m lever^2 theta1'^2 in M (plant.body.load_inertia + lagrange_mass_damping) and its
    # derivative in M'
    a, p = dyn.linkage.geometry, dyn.params

    def th(s):
        return float(lm.crank_angle_rad(a, s))

    d1_num = (th(x + 1e-7) - th(x - 1e-7)) / 2e-7
    d2_num = (th(x + 1e-5) - 2 * th(x) + th(x - 1e-5)) / 1e-10
    _, _, sphi, cphi, _, _ = _pose(dyn, x)
    d1, d2 = B.crank_rates(sphi, cphi, a.actuator_chassis_m + x, a.crank_m)
    assert d1 == pytest.approx(d1_num, rel=1e-6)
    assert d2 == pytest.approx(d2_num, rel=1e-3, abs=5e-5)

    def mass(s, load_kg):
        _, _, sp, cp, _, _ = _pose(dyn, s)
        r1, r2 = B.crank_rates(sp, cp, a.actuator_chassis_m + s, a.crank_m)
        i_sum = p[L.I_SUM] + B.load_inertia(load_kg, 0.5)
        return B.lagrange_mass_damping(r1, r2, p[L.JEQ], p[L.BEQ], i_sum, p[L.MM], p[L.BA])

    (m0, b0, dm0), (m1, b1, dm1) = mass(x, 0.0), mass(x, 60.0)
    assert m1 - m0 == pytest.approx(60.0 * 0.5**2 * d1_num**2, rel=1e-6)
    assert b1 == b0  # the load adds inertia, no damping
    want = (mass(x + H, 60.0)[0] - mass(x - H, 60.0)[0]) / (2 * H)
    assert dm1 == pytest.approx(want, rel=1e-5, abs=1e-3)
    assert dm1 - dm0 == pytest.approx(2 * 60.0 * 0.5**2 * d1_num * d2_num, rel=1e-3, abs=1e-3)


@pytest.mark.parametrize("x", STROKES)
def test_wind_primitives_are_the_torque_through_the_arm(dyn, profile, x):
    # physical model: tau = lever q V|V| cos(el)|cos(el)| (libm cos of linkage_math's
    # elevation) reaches the actuator as tau dtheta1/dx (by differences)
    from vsatctl.plant.wind import half_rho_cd_area

    a = dyn.linkage.geometry
    _, _, sphi, _, _, cel = _pose(dyn, x)
    lever = profile.disturbance.wind_lever_m
    q, v = half_rho_cd_area(profile), 15.0
    f = B.wind_pressure(q, v) * B.wind_share(0, lever, cel, a.crank_m * sphi, 0.0)
    c = math.cos(float(lm.elevation_from_stroke_rad(a, x)))
    d1 = float(lm.crank_angle_rad(a, x + 1e-7) - lm.crank_angle_rad(a, x - 1e-7)) / 2e-7
    assert f == pytest.approx(lever * q * v * abs(v) * c * abs(c) * d1, rel=1e-6)
    assert B.wind_pressure(q, -v) == -B.wind_pressure(q, v) < 0  # from behind: pushes back


def test_the_friction_band_primitives(profile):
    # the band from the dead zone is measured with gravity acting: band = dead zone + gravity
    # there; the self-locking jack's band widens to the external force in its direction only
    up, down = B.deadzone_band(30.0, -15.0, 12.2, -86.4)
    assert (up, down) == pytest.approx((30 * 12.2 - 86.4, -15 * 12.2 - 86.4))
    bu, bd, cu, cd = B.lock_band(695.0, up, down, up, -down, 5000.0, True)
    assert (bu, bd, cu, cd) == (695.0, down, 695.0, -down)
    bu, bd, cu, cd = B.lock_band(-695.0, up, down, up, -down, 5000.0, True)
    assert (bu, bd, cu, cd) == (up, -695.0, up, 695.0)
    assert B.lock_band(695.0, up, down, up, -down, 5000.0, False) == (up, down, up, -down)
    assert B.lock_band(6000.0, up, down, up, -down, 5000.0, True) == (up, down, up, -down)


def test_no_source_module_imports_the_frozen_oracle():
    # tests/oracle is a test-only second engine, frozen (tests/oracle/README.md)
    src = Path(__file__).resolve().parents[1] / "src"
    offenders = []
    for path in src.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [node.module]
            if any(n == "oracle" or n.startswith(("oracle.", "tests")) for n in names):
                offenders.append(str(path.relative_to(src)))
    assert offenders == []
    assert (Path(__file__).parent / "oracle" / "README.md").read_text().find("frozen") >= 0
