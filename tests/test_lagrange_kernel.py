"""Issue 13 through the closed-loop step (sim/kernel/step.py): the Lagrange plant, the friction
band referred to the dead zone's position, the self-locking jack.  The standalone module's
tests (test_lagrange.py, test_friction.py) derive the physics; these check the step runs it."""

import numpy as np
import pytest

from _potential import potential_energy_j
from vsatctl import ElevationLinkage, load_profile
from vsatctl.control import ControllerSpec
from vsatctl.loop import resolve_loop
from vsatctl.plant import HardwareEffects
from vsatctl.plant.lagrange import NonlinearDynamics
from vsatctl.sim import Scenario, Simulator
from vsatctl.sim.kernel.schema import P, S

PROFILE = load_profile()
LK = ElevationLinkage(PROFILE)
BPM = LK.units.bits_per_m


def _drive_off(loop):
    """The motor disconnected: no force per PWM bit (the row's parameter column)."""
    loop._f[P.F_BIT_N] = 0.0
    return loop


@pytest.mark.parametrize("bits", [1500.0, 4000.0, 7000.0, 7540.0])
def test_the_step_uses_the_lagrange_mass_and_gravity(bits):
    dyn = NonlinearDynamics(PROFILE)
    fx = HardwareEffects.ideal().replace(gravity="linkage", back_drivable=True)
    sc = Scenario(bits, bits, ControllerSpec("p", kp=1e-9), plant="nonlinear", effects=fx)
    loop = _drive_off(Simulator(PROFILE).loop(sc))
    loop.step()
    s = loop._s
    x = s[S.POSE_X]  # the stroke of the period's last plant step (gravity moves it a little)
    assert x == pytest.approx(bits / BPM, abs=1e-4)
    # one copy of the model (plant.body): the derivation module's terms are the step's, bit
    # for bit
    assert s[S.MASS] == dyn.effective_mass_kg(x)
    assert s[S.DMASS] == dyn.mass_derivative_kg_per_m(x)
    assert s[S.DAMPING] == dyn.damping_n_s_per_m(x)
    assert s[S.POSE_GRAV_N] == dyn.gravity_force_n(x)


@pytest.mark.parametrize(("bits", "at"), [(1500.0, "reflector"), (7000.0, "feedhorn")])
def test_an_added_load_adds_its_inertia_through_the_arm(bits, at):
    # the derivation module (plant/lagrange.py axis_terms: m lever^2 theta1'^2 on M, twice its
    # product with theta1'' on M') against the step, with the load's force; none before onset
    from vsatctl.plant import Disturbances
    from vsatctl.plant import lagrange as LG

    dyn = NonlinearDynamics(PROFILE)
    fx = HardwareEffects.ideal().replace(gravity="linkage", back_drivable=True)
    load = Disturbances(load_kg=12.0, load_at=at, onset_s=0.02)
    sc = Scenario(bits, bits, ControllerSpec("p", kp=1e-9), plant="nonlinear", effects=fx,
                  disturbances=load)  # fmt: skip
    loop = _drive_off(Simulator(PROFILE).loop(sc))
    loop.step()  # t = 0: the load does not act yet
    assert loop._s[S.MASS] == dyn.effective_mass_kg(loop._s[S.POSE_X])
    loop.step()
    loop.step()  # t = 0.02 s: it does (at the stroke this period began at)
    x = loop._s[S.POSE_X]
    lever = dyn._lever(at)
    mass, dmass, force, _ = LG.axis_terms(x, dyn.params, True, 12.0, lever, 0.0)
    s = loop._s
    assert s[S.MASS] == mass and s[S.DMASS] == dmass
    assert s[S.MASS] - dyn.effective_mass_kg(x) == pytest.approx(
        12.0 * lever**2 * dyn.crank_rate_per_stroke_rad_per_m(x) ** 2, rel=1e-6
    )
    # held by the self-locking jack: the pose is reused at the onset, the mass is not
    held = sc.replace(effects=HardwareEffects().replace(gravity="linkage"))
    loop = _drive_off(Simulator(PROFILE).loop(held))
    loop.step()
    x0, m0 = loop._s[S.X], loop._s[S.MASS]
    loop.step()
    loop.step()
    assert loop._s[S.X] == x0 and loop._s[S.POSE_X] == x0
    assert loop._s[S.MASS] == pytest.approx(LG.axis_terms(x0, dyn.params, True, 12.0, lever,
                                                          0.0)[0], rel=1e-9) != m0  # fmt: skip


def _swing(start_deg, period_s=0.01, a_per_s=0.05, plant_dt_s=1e-4, duration_s=4.0,
           load_kg=0.0, load_at="feedhorn"):  # fmt: skip
    """A free swing through the kernel (friction and drive off, gravity through the linkage):
    the energy balance T + U + W_damping at each period, and the potential energy exchanged.
    The exponential body integrator needs some damping (B = Beq + Ba theta1'^2, Beq = a Jeq;
    its work W = int B v^2 dt by the trapezoid rule over the periods)."""
    jeq = PROFILE.actuator.effective_mass_kg
    prof = PROFILE.replace(
        actuator={"model_pole_a_per_s": a_per_s, "effective_damping_n_s_per_m": a_per_s * jeq},
        antenna={"feedhorn_zeta": 1e-12}, controller={"period_s": period_s},
    )  # fmt: skip
    dyn = NonlinearDynamics(prof)
    fx = HardwareEffects.ideal().replace(gravity="linkage", back_drivable=True)
    start = LK.bits_from_elevation(start_deg)
    from vsatctl.plant import Disturbances
    from vsatctl.plant import lagrange as LG

    sc = Scenario(
        start, start, ControllerSpec("p", kp=1e-9), plant="nonlinear", effects=fx,
        plant_dt_s=plant_dt_s, disturbances=Disturbances(load_kg=load_kg, load_at=load_at),
    )  # fmt: skip
    loop = _drive_off(Simulator(prof).loop(sc))
    lo, hi = LK.mechanical_stroke_range_m
    lever = dyn._lever(load_at)

    def potential(x):  # the lumped masses', and the load's at height -lever sin(elevation)
        return potential_energy_j(dyn, x, load_kg, lever)

    def mass(x):  # M(x) with the load's inertia m lever^2 theta1'^2 (plant.lagrange)
        return LG.axis_terms(x, dyn.params, True, load_kg, lever, 0.0)[0]

    u0 = potential(start / BPM)
    balance, work, p_prev, exchange = [], 0.0, 0.0, 0.0
    for _ in range(int(round(duration_s / period_s))):
        loop.step()
        x, v = loop._s[S.X], loop._s[S.V]
        if not lo + 1e-3 < x < hi - 1e-3:
            break
        p_now = dyn.damping_n_s_per_m(x) * v * v
        work += 0.5 * (p_prev + p_now) * loop.T
        p_prev = p_now
        u = potential(x)
        balance.append(0.5 * mass(x) * v * v + u + work)
        exchange = max(exchange, abs(u0 - u))
    return np.array(balance), exchange


def test_a_free_swing_through_the_kernel_conserves_energy():
    # the top-heavy antenna falls from 100 deg towards the top end stop (24.5 J exchanged).
    # The step freezes gravity and M(x) over a controller period, so the balance holds to
    # first order in T: measured drift 2.0 % of the exchange at T = 10 ms, 0.41 % at 2 ms,
    # 0.23 % at 1 ms.  A sign error in gravity or in the 1/2 M' v^2 term would not converge.
    drifts = {}
    for period in (0.01, 0.001):
        balance, exchange = _swing(100.0, period_s=period)
        assert exchange > 20.0
        drifts[period] = (balance.max() - balance.min()) / exchange
    assert drifts[0.01] < 0.03
    assert drifts[0.001] < drifts[0.01] / 5


def test_a_free_swing_with_a_feedhorn_load_conserves_energy():
    # 60 kg on the feedhorn (0.5 m in front of the axis): its potential -m g lever sin(el) in
    # U and its inertia m lever^2 theta1'^2 in M.  The heavier, faster swing (116 J exchanged)
    # drifts more per frozen period: measured 10.3 % of the exchange at T = 10 ms, 1.5 % at
    # 1 ms.  With the load's inertia left out of the kernel's M the drift is 218 % and 376 %,
    # with its sign flipped 1095 % and 5423 %: neither converges.
    drifts = {}
    for period in (0.01, 0.001):
        balance, exchange = _swing(100.0, period_s=period, load_kg=60.0)
        assert exchange > 100.0
        drifts[period] = (balance.max() - balance.min()) / exchange
    assert drifts[0.01] < 0.15
    assert drifts[0.001] < min(0.02, drifts[0.01] / 5)


@pytest.mark.parametrize("back_drivable", [False, True])
def test_a_20_s_hold_at_118_deg_with_no_drive(back_drivable):
    # issue 13: the self-locking jack holds 691 N of gravity at 118 deg (< 1 BIT in 20 s);
    # a back-drivable one is lifted by it (gravity beyond 118 deg extends) to the end stop
    start = float(np.floor(LK.bits_from_elevation(118.0)))
    fx = HardwareEffects(gravity="linkage", correction=1.5, back_drivable=back_drivable)
    sc = Scenario(start, start, ControllerSpec("p", kp=1.0), plant="nonlinear", effects=fx)
    loop = _drive_off(Simulator(PROFILE).loop(sc))
    for _ in range(2000):
        loop.step()
    drift = loop._s[S.X] * BPM - start
    if back_drivable:
        assert drift > 100
    else:
        assert abs(drift) < 1.0


def _p_stall(start, target, plant="nonlinear", **fx):
    fx = HardwareEffects(gravity="linkage", correction=1.5, **fx)
    sc = Scenario(
        start, target, ControllerSpec("p", kp=1.0), plant=plant, effects=fx, duration_s=20
    )
    r = Simulator(PROFILE).run(sc)
    return r.u_applied_bits[-1], r.position_bits[-1]


@pytest.mark.parametrize("plant", ["actuator", "nonlinear", "flexible"])
def test_p_control_dead_zone_test_at_2100_bits_gives_plus_30_minus_15(plant):
    # thesis 3.2.3: an uncompensated P loop (Kp 1) stalls at about 2100 BITS with u = +30
    # moving up and -15 moving down; with the linkage gravity on, friction = dead zone minus
    # gravity there, so the simulated test gives it back within +-1 bit (issue 13)
    u_up, y_up = _p_stall(2000.0, 2130.0, plant)
    u_down, y_down = _p_stall(2200.0, 2085.0, plant)
    assert u_up == pytest.approx(30, abs=1) and abs(y_up - 2100) <= 2
    assert u_down == pytest.approx(-15, abs=1) and abs(y_down - 2100) <= 2


def test_the_apparent_dead_zone_elsewhere_follows_gravity():
    # at ~6000 BITS gravity extends (+303 N): the back-drivable jack's apparent dead zone is
    # +2.7 / -42.3 bits (test_friction.py), the same through the step
    u_up, _ = _p_stall(5950.0, 6003.0, back_drivable=True)
    u_down, _ = _p_stall(6050.0, 5958.0, back_drivable=True)
    assert u_up == pytest.approx(2.7, abs=1)
    assert u_down == pytest.approx(-42.3, abs=1)


def test_the_thesis_arm_stays_available_and_differs_near_its_singularity():
    # thesis eq. 3.18 as printed: its mass is negative from 8033 to 8036 BITS (inside the mechanical
    # travel, beyond the operating range: the state is placed there); the Lagrange one is not
    fx = HardwareEffects.ideal().replace(gravity="linkage", back_drivable=True)
    masses = {}
    for arm in ("lagrange", "thesis-eq-3.18"):
        sc = Scenario(
            7540.0, 7540.0, ControllerSpec("p", kp=1e-9), plant="nonlinear",
            effects=fx.replace(moment_arm=arm),
        )  # fmt: skip
        loop = _drive_off(Simulator(PROFILE).loop(sc))
        loop._s[S.X] = 8035.0 / BPM
        loop.step()
        masses[arm] = loop._s[S.MASS]
    assert masses["lagrange"] > PROFILE.actuator.effective_mass_kg
    assert masses["thesis-eq-3.18"] < 0


def test_wind_is_half_rho_v2_cd_a_through_its_lever_arm():
    # 15 m/s face-on: 1/2 rho V^2 c_d A = 264.6 N on the reflector (thesis formula without the
    # 1/2: 529 N); its torque about the elevation axis reaches the actuator through dtheta1/dx
    from vsatctl.plant import Disturbances

    dyn = NonlinearDynamics(PROFILE)
    bits = 3000.0
    fx = HardwareEffects.ideal().replace(back_drivable=True)
    sc = Scenario(
        bits, bits, ControllerSpec("p", kp=1e-9), plant="actuator", effects=fx,
        disturbances=Disturbances(wind_m_s=15.0),
    )  # fmt: skip
    loop = _drive_off(Simulator(PROFILE).loop(sc))
    loop.step()
    v = loop._s[S.V]
    # one exact period of M v' + B v = F from rest: v = F / B (1 - exp(-B T / M))
    m, b = PROFILE.actuator.effective_mass_kg, loop._f[P.BEQ_N_S_PER_M]
    f = v * b / (1 - np.exp(-b * loop.T / m))
    assert f == pytest.approx(dyn.wind_force_n(bits / BPM, 15.0), rel=1e-6)


def test_a_nonlinear_montecarlo_never_exceeds_the_actuators_physical_speed():
    # issue 13: the eq.-3.18 plant's worst case fell at -427 710 BITS/s; with the Lagrange arm
    # and the self-locking jack no sample exceeds the free speed at full PWM (572.8 BITS/s
    # with correction 1.5: KM Kamp / Rm x 1.5 x 255 / Beq in BITS/s).  The 100 000-
    # scenario run is in the report (measured); 3000 here keep the test short.
    from vsatctl.plant.params import free_speed_bits_s
    from vsatctl.sim.montecarlo.sweep import run_montecarlo

    lp = resolve_loop(PROFILE)
    fx = lp.effects
    r = run_montecarlo(
        3000, seed=1, controller=lp.controller, trajectory=lp.trajectory,
        plant="nonlinear", effects=fx, profile=PROFILE,
    ).to_dict()  # fmt: skip
    vmax = free_speed_bits_s(PROFILE, fx.correction)
    assert vmax == pytest.approx(556 * 0.0468 / 3.2 * 1.5 * 255 / 218900 * 40315, rel=1e-4)
    assert r["free_speed_bits_s"] == vmax
    assert 300 < r["summary"]["peak_speed_bits_s"]["max"] <= vmax
