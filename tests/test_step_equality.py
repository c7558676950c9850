"""Issue 12, deliverable 4: the compiled step equals the original object engine (the oracle
in tests/oracle) bit for bit, over whole runs and over runs driven period by period with
retargets and stops, on random scenarios covering every controller kind, trajectory, plant,
hardware effect, disturbance and the firmware's fixed point -- and issue 14's blocks: the
feed-forward, every anti-windup, the S-curve and every input shaper."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from _oracle_compare import oracle_mismatches
from oracle.engine import Simulator as Oracle
from vsatctl import ElevationLinkage, load_profile
from vsatctl.control import ControllerSpec, TrajectorySpec
from vsatctl.control.feedforward import FeedForwardSpec
from vsatctl.control.shaper import KINDS as SHAPERS
from vsatctl.control.shaper import ShaperSpec
from vsatctl.plant import Disturbances, HardwareEffects
from vsatctl.sim import Scenario, Simulator
from vsatctl.sim.kernel.schema import SIGNAL_NAMES
from vsatctl.sim.kernel.table import context_for

PROFILE = load_profile()
LK = ElevationLinkage(PROFILE)
LO, HI = (x * LK.units.bits_per_m for x in LK.operating_stroke_range_m)
SIM, ORACLE = Simulator(PROFILE), Oracle(PROFILE)
SERIES = (*SIGNAL_NAMES[1:10], "time_s", "elevation_deg")


@pytest.fixture(autouse=True, scope="module")
def _measured_dead_zone_constants():
    """The oracle is frozen at its features: its feed-forward compensates the measured dead
    zone everywhere.  The kernel's dead-zone table along the travel (issue 24) is a newer
    block, proven by tests/test_deadzone_table.py and bit for bit in SIL/PIL; here the kernel
    packs the constants, as the oracle does (a fresh context: nothing packed before counts)."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(FeedForwardSpec, "tables", lambda self: None)
        context_for(PROFILE).templates.clear()
        yield
    context_for(PROFILE).templates.clear()


def _bits(a) -> np.ndarray:
    """The IEEE bit patterns (so that -0.0 != 0.0 and NaN == NaN of the same payload)."""
    return np.ascontiguousarray(np.asarray(a, dtype=np.float64)).view(np.int64)


def _same(a, b) -> bool:
    return np.array_equal(_bits(a), _bits(b))


gain = st.floats(0.05, 30.0, allow_nan=False)
# a nonzero gain below 1e-9 is refused by ControllerSpec (numerically zero)
small_gain = st.one_of(st.just(0.0), st.floats(1e-9, 10.0, allow_nan=False))


@st.composite
def controllers(draw):
    kind = draw(st.sampled_from(("p", "pi", "pid", "pid-lpf", "pi-notch", "notch", "lead")))
    fixed = draw(st.booleans())
    acc = draw(st.one_of(st.none(), st.floats(10.0, 5000.0)))
    beyond = {"feedforward": draw(st.sampled_from((0.0, 0.0, 1.0, 0.55, 2.0)))}
    if kind == "p":
        return ControllerSpec("p", kp=draw(gain), fixed_point=fixed, **beyond)
    if kind == "lead":
        k, z = draw(st.floats(1.0, 400.0)), draw(st.floats(1.0, 50.0))
        p = draw(st.floats(z, 400.0))
        method = draw(st.sampled_from(("backward_euler", "tustin", "zoh", "forward_euler")))
        return ControllerSpec("lead", lead=(k, z, p), method=method, fixed_point=fixed, **beyond)
    if kind == "notch":
        return ControllerSpec(
            "notch",
            notch=(draw(st.floats(5.0, 40.0)), draw(st.floats(0.0, 0.9))),
            notch_poles=(draw(st.floats(5.0, 60.0)), draw(st.floats(5.0, 60.0))),
            fixed_point=fixed,
            **beyond,
        )
    aw = draw(st.sampled_from((None, None, "conditional", "back-calculation")))
    if aw is not None:
        acc = None
        beyond["anti_windup"] = aw
        if aw == "back-calculation":
            beyond["kt"] = draw(st.one_of(st.none(), st.floats(0.1, 50.0)))
    # back-calculation: Kt / Ki is its gain on (u_sat - u); with Ki -> 0 (hypothesis found
    # 1e-9) it reaches 1e10 and the kernel's and the oracle's round-off part at 1e12 BITS: a
    # gain a designer never sets, so Ki >= 0.01 there
    ki = draw(st.floats(0.01, 10.0) if aw == "back-calculation" else small_gain)
    kw = {"kp": draw(gain), "ki": ki, "acc_limit": acc, "fixed_point": fixed, **beyond}
    if kind in ("pid", "pid-lpf"):
        kw["kd"] = draw(st.one_of(st.just(0.0), st.floats(1e-9, 1.0)))
    if kind == "pid-lpf":
        kw["lpf"] = (draw(st.floats(10.0, 250.0)), draw(st.floats(0.3, 1.5)))
    if kind == "pi-notch":
        kw["notch"] = (draw(st.floats(5.0, 40.0)), draw(st.floats(0.0, 0.9)))
    return ControllerSpec(kind, **kw)


trajectories = st.one_of(
    st.none(),
    st.builds(
        TrajectorySpec,
        st.floats(50.0, 800.0),
        st.floats(50.0, 800.0),
        st.one_of(st.none(), st.floats(50.0, 800.0)),
        st.sampled_from(("exact", "thesis")),
    ),
    st.builds(
        TrajectorySpec,
        st.floats(50.0, 800.0),
        st.floats(50.0, 2500.0),
        shape=st.just("scurve"),
        jerk_bits_s3=st.one_of(st.none(), st.floats(600.0, 60000.0)),
        vmax_down_bits_s=st.one_of(st.none(), st.floats(50.0, 800.0)),
        # the following-error governor: from a hair (fires on every period a drive lags)
        # to never; its deceleration from gentle to a whole A T a period
        governor_bits=st.one_of(st.none(), st.floats(0.5, 100.0)),
    ).flatmap(
        lambda tr: st.just(tr) if tr.governor_bits is None else st.builds(
            dataclasses.replace, st.just(tr),
            governor_decel_bits_s2=st.floats(10.0, 5000.0),
        )
    ),
)
shapers = st.one_of(
    st.none(),
    st.none(),
    st.builds(ShaperSpec, st.sampled_from(SHAPERS), st.floats(1.0, 8.0), st.floats(0.0, 0.3)),
)

effects = st.builds(
    HardwareEffects,
    saturation=st.booleans(),
    current_limit=st.booleans(),
    deadzone=st.booleans(),
    friction=st.booleans(),
    gravity=st.sampled_from(("off", "constant", "linkage")),
    integer_pwm=st.booleans(),
    integer_bits=st.booleans(),
    delay=st.booleans(),
    correction=st.sampled_from((1.0, 1.5, 0.7)),
    stall_stop_s=st.one_of(st.none(), st.floats(0.05, 0.5)),
    # issue 13: the Lagrange arm or the thesis's printed one; the self-locking jack or not
    moment_arm=st.sampled_from((None, "lagrange", "thesis-eq-3.18")),
    back_drivable=st.sampled_from((None, True, False)),
).filter(
    # the oracle (frozen) limits the current at its stall value; the kernel's armature
    # circuit (issue 24) shifts the limit with the back-EMF: where the limit can bind (no
    # saturation at +-255 in front of it) the two differ by design, and the circuit is tested
    # by its own properties (tests/test_armature.py)
    lambda fx: fx.saturation or not fx.current_limit
)


@st.composite
def disturbances(draw):
    kw = {}
    if draw(st.booleans()):
        kw["load_kg"] = draw(st.floats(0.0, 20.0))
        kw["load_at"] = draw(st.sampled_from(("reflector", "feedhorn")))
    if draw(st.booleans()):
        kw["wind_m_s"] = draw(st.floats(0.0, 20.0))
        kw["gust_m_s"] = draw(st.sampled_from((0.0, 0.0, 3.0)))
        kw["gust_period_s"] = draw(st.floats(0.2, 5.0))
    kw["onset_s"] = draw(st.sampled_from((0.0, 0.0, 0.2)))
    if draw(st.integers(0, 3)) == 0:
        n = draw(st.integers(1, 4))
        t0 = draw(st.floats(-0.2, 0.5))
        gaps = draw(st.lists(st.floats(0.01, 0.4), min_size=n - 1, max_size=n - 1))
        kw["force_time_s"] = tuple(np.cumsum([t0, *gaps]).tolist())
        kw["force_n"] = tuple(draw(st.lists(st.floats(-800, 800), min_size=n, max_size=n)))
    return Disturbances(**kw)


@st.composite
def scenarios(draw):
    start = draw(st.one_of(st.integers(int(LO) + 1, int(HI) - 1), st.floats(LO, HI)))
    move = draw(st.sampled_from((0, 1, 5, 40, 300, 2000)))
    target = min(max(float(start) + draw(st.sampled_from((-1, 1))) * move, LO), HI)
    return Scenario(
        start_bits=float(start),
        target_bits=float(target),
        controller=draw(controllers()),
        trajectory=draw(trajectories),
        plant=draw(st.sampled_from(("actuator", "linearized", "nonlinear", "flexible"))),
        effects=draw(effects),
        disturbances=draw(disturbances()),
        duration_s=draw(st.sampled_from((0.05, 0.2, 0.6, 1.5))),
        plant_dt_s=draw(st.sampled_from((None, None, 0.005, 0.0025))),
        shaper=draw(shapers),
    )


@settings(max_examples=500, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(sc=scenarios(), band=st.sampled_from((2.0, 5.0)), script=st.data())
def test_the_kernel_equals_the_oracle_bit_for_bit(sc, band, script):
    # the whole run (with the fixed-point exit and the pose cache) ...
    got, ref = SIM.run(sc, band_pct=band), ORACLE.run(sc, band_pct=band)
    for name in SERIES:
        assert _same(getattr(got, name), getattr(ref, name)), name
    assert _same(got.stroke_m, ref.stroke_m)
    assert not oracle_mismatches(got.metrics, ref.metrics, sc.plant)
    # ... and the loop driven period by period, retargeted and stopped mid-move
    a, b = SIM.loop(sc), ORACLE.loop(sc)
    n = got.time_s.size
    k_cmd = script.draw(st.integers(0, n), label="retarget at")
    k_stop = script.draw(st.integers(0, n), label="stop at")
    new = script.draw(st.floats(LO, HI), label="new target")
    for k in range(n + 5):
        if k == k_cmd:
            a.command(new)
            b.command(new)
        if k == k_stop:
            assert _same(a.stop(), b.stop())
        sa, sb = a.step(), b.step()
        for name in (*SIGNAL_NAMES[:10], "saturated", "stalled"):
            assert _same(getattr(sa, name), getattr(sb, name)), (k, name)
        assert a.moving == b.moving and _same(a.position_bits, b.position_bits)
    assert _same(a.stalled_at_s, b.stalled_at_s) and _same(a.target_bits, b.target_bits)


def test_a_speed_change_with_the_command_equals_the_oracle_replacing_the_spec():
    from dataclasses import replace

    sc = Scenario(2000, 2000, ControllerSpec("pi", kp=2.4, ki=5), TrajectorySpec(350, 350))
    a, b = SIM.loop(sc), ORACLE.loop(sc)
    a.command(4000, vmax_bits_s=175.0)
    b.trajectory.spec = replace(b.trajectory.spec, vmax_bits_s=175.0)
    b.command(4000)
    for _ in range(400):
        assert _same(a.step().position_bits, b.step().position_bits)
    assert a.trajectory.spec.vmax_bits_s == 175.0


def test_the_fixed_point_exit_fills_the_rest_of_a_long_hold_exactly():
    # at rest on target in stiction for a minute: the run ends early and is still exact
    hold = Scenario(3000, 3000, ControllerSpec("pi"), plant="nonlinear", duration_s=60)
    got, ref = SIM.run(hold), ORACLE.run(hold)
    assert _same(got.position_bits, ref.position_bits)
    assert not oracle_mismatches(got.metrics, ref.metrics, hold.plant)
    assert math.isfinite(got.metrics.settling_time_s)


class _Command:
    """The oracle's loop driven from outside: its controller returns the given command."""

    u_bits = 0.0

    def step(self, error: float) -> float:
        return self.u_bits

    def reset(self) -> None:
        pass


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    sc=scenarios(),
    u=st.lists(
        st.one_of(st.integers(-400, 400).map(float), st.floats(-300.0, 300.0)),
        min_size=1,
        max_size=120,
    ),
)
def test_an_external_controller_drives_the_kernel_as_the_oracle(sc, u):
    # ClosedLoop.step(u_bits=...) (the firmware's PIL and emulator): the controller output
    # comes from outside; stall stop, integer PWM, saturation, delay, current limit,
    # correction gain, friction and end stops act on it as in the oracle with its controller
    # replaced by the same command
    # the oracle's control law (and anything around it) replaced by the command
    plain = ControllerSpec("p", kp=1.0, fixed_point=sc.controller.fixed_point)
    a, b = SIM.loop(sc), ORACLE.loop(sc.replace(controller=plain))
    b.controller = _Command()
    for k, v in enumerate(u):
        b.controller.u_bits = v
        sa, sb = a.step(u_bits=v), b.step()
        for name in (*SIGNAL_NAMES[:10], "saturated", "stalled"):
            if name == "accumulated_error_bits":
                continue  # the law's state: not advanced by an external command
            assert _same(getattr(sa, name), getattr(sb, name)), (k, name)
        assert _same(a.position_bits, b.position_bits)


def test_an_external_command_must_be_a_finite_number():
    import pytest

    from vsatctl.errors import ConfigError

    loop = SIM.loop(Scenario(2000, 2000))
    for bad in (math.nan, math.inf, True, "5", 1e12):
        with pytest.raises(ConfigError, match="u_bits must be a finite number"):
            loop.step(u_bits=bad)
    assert loop.k == 0


@st.composite
def beyond_scenarios(draw):
    """Issue 14's blocks always on: feed-forward, an anti-windup that acts (a PI or PID that
    saturates), an S-curve or a trapezoid, a shaper, on moves long enough to use them."""
    sc = draw(scenarios())
    fixed = draw(st.booleans())
    aw = draw(st.sampled_from(("none", "conditional", "back-calculation")))
    ctrl = ControllerSpec(
        draw(st.sampled_from(("pi", "pid", "pi-notch"))), kp=draw(st.floats(1.0, 12.0)),
        ki=draw(st.floats(0.5, 10.0)), fixed_point=fixed, anti_windup=aw,
        feedforward=draw(st.sampled_from((0.0, 1.0, 0.8))),
    )  # fmt: skip
    start = draw(st.floats(LO + 10, HI - 10))
    move = draw(st.sampled_from((3.0, 60.0, 500.0, 2500.0))) * draw(st.sampled_from((-1, 1)))
    return sc.replace(
        controller=ctrl,
        start_bits=start,
        target_bits=min(max(start + move, LO), HI),
        trajectory=draw(st.one_of(trajectories.filter(lambda t: t is not None))),
        shaper=draw(st.one_of(st.none(), shapers.filter(lambda s: s is not None))),
        effects=draw(effects).replace(saturation=True),
        duration_s=draw(st.sampled_from((1.0, 3.0))),
    )


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(sc=beyond_scenarios(), script=st.data())
def test_the_issue_14_blocks_equal_the_oracle_bit_for_bit(sc, script):
    got, ref = SIM.run(sc), ORACLE.run(sc)
    for name in SERIES:
        assert _same(getattr(got, name), getattr(ref, name)), name
    assert not oracle_mismatches(got.metrics, ref.metrics, sc.plant)
    a, b = SIM.loop(sc), ORACLE.loop(sc)
    n = got.time_s.size
    k_cmd = script.draw(st.integers(0, n), label="retarget at")
    k_stop = script.draw(st.integers(0, n), label="stop at")
    new = script.draw(st.floats(LO, HI), label="new target")
    for k in range(n + 5):
        if k == k_cmd:
            a.command(new)
            b.command(new)
        if k == k_stop:
            assert _same(a.stop(), b.stop())
        sa, sb = a.step(), b.step()
        for name in (*SIGNAL_NAMES[:10], "saturated", "stalled"):
            assert _same(getattr(sa, name), getattr(sb, name)), (k, name)
        assert a.moving == b.moving
