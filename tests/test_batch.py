"""Batch simulator: the same results as the single-scenario run and as the oracle, the
original object engine (issue 8, deliverable 1; issue 12)."""

import math

import numpy as np
import pytest

from _oracle_compare import FEEDHORN_KEYS, oracle_mismatches
from oracle.engine import Simulator as Oracle
from vsatctl.control import ControllerSpec, TrajectorySpec
from vsatctl.errors import ConfigError, OutOfRangeError
from vsatctl.plant import Disturbances, HardwareEffects
from vsatctl.sim import Scenario, Simulator
from vsatctl.sim.kernel.schema import NM
from vsatctl.sim.run.batch import (
    PARAM_FIELDS,
    nominal_params,
    pack_columns,
    pack_scenarios,
    profile_with,
    run_table,
    simulate_batch,
    warm_up,
)

TOL_BITS = 0.01  # issue 8: <= 0.01 BITS on the same scenario
PLANTS = ("actuator", "linearized", "nonlinear", "flexible")
PI = ControllerSpec("pi", kp=2.4, ki=5)
TRAP = TrajectorySpec(350, 350)
CORR = HardwareEffects(correction=1.5)
SERIES = (
    "desired_bits",
    "position_bits",
    "error_bits",
    "accumulated_error_bits",
    "u_calculated_bits",
    "u_applied_bits",
    "velocity_bits_s",
    "feedhorn_deflection_mm",
    "elevation_deg",
)

# (id, scenario factory given the plant, per-scenario plant parameters or None)
CONFIGS = [
    ("pi-trapezoid", lambda pl: Scenario(1000, 4000, PI, TRAP, plant=pl, effects=CORR), None),
    ("pi-no-trajectory", lambda pl: Scenario(1000, 4000, PI, None, plant=pl, duration_s=6), None),
    (
        "delay-gravity-load-wind-gust",
        lambda pl: Scenario(
            5000,
            1200,
            ControllerSpec("pi", kp=2.4, ki=5, acc_limit=700),
            TRAP,
            plant=pl,
            effects=HardwareEffects(delay=True, gravity="linkage", correction=1.5),
            disturbances=Disturbances(load_kg=14, wind_m_s=15, gust_m_s=3),
        ),
        {"moving_mass_kg": 12.0, "antenna_radius_m": 0.2, "coulomb_n": 70.0},
    ),
    (
        "p-stall-stop",
        lambda pl: Scenario(
            2000,
            2100,
            ControllerSpec("p", kp=1),
            plant=pl,
            effects=HardwareEffects(stall_stop_s=1.0),
            duration_s=5,
        ),
        None,
    ),
    (
        "pi-fixed-point-stall-constant-gravity",
        lambda pl: Scenario(
            2000,
            2100,
            ControllerSpec("pi", kp=1.45, ki=2, fixed_point=True),
            plant=pl,
            effects=HardwareEffects(stall_stop_s=2.0, gravity="constant"),
            duration_s=8,
        ),
        {"deadzone_up_bits": 36.0, "deadzone_down_bits": -11.0},
    ),
    (
        "pid-lpf-fixed-point-thesis-stop-feedhorn-load",
        lambda pl: Scenario(
            3000,
            6000,
            ControllerSpec("pid-lpf", fixed_point=True),
            TrajectorySpec(500, 400, 200, "thesis"),
            plant=pl,
            disturbances=Disturbances(load_kg=7, load_at="feedhorn", wind_m_s=7),
            duration_s=12,
        ),
        None,
    ),
    (
        "pid-ideal",
        lambda pl: Scenario(
            3000,
            6000,
            ControllerSpec("pid"),
            TrajectorySpec(500, 400, 200, "thesis"),
            plant=pl,
            effects=HardwareEffects.ideal(),
            duration_s=10,
        ),
        None,
    ),
    (
        "pi-notch-no-deadzone",
        lambda pl: Scenario(
            6000,
            3000,
            ControllerSpec("pi-notch"),
            TRAP,
            plant=pl,
            effects=HardwareEffects(deadzone=False),
            duration_s=12,
        ),
        {"viscous_n_s_per_m": 50.0, "antenna_mass_kg": 30.0},
    ),
    (
        "pi-notch-fixed-point-no-friction-float-bits-2ms",
        lambda pl: Scenario(
            6000,
            3000,
            ControllerSpec("pi-notch", fixed_point=True),
            TRAP,
            plant=pl,
            effects=HardwareEffects(friction=False, integer_bits=False),
            plant_dt_s=0.002,
            duration_s=12,
        ),
        None,
    ),
    (
        "lead",
        lambda pl: Scenario(1000, 1500, ControllerSpec("lead"), plant=pl, duration_s=3),
        {"effective_mass_kg": 12000.0, "effective_damping_n_s_per_m": 200000.0,
         "thrust_constant_n_per_a": 600.0},
    ),
    (
        "lead-tustin-fixed-point",
        lambda pl: Scenario(
            1000,
            1500,
            ControllerSpec("lead", method="tustin", fixed_point=True),
            plant=pl,
            duration_s=3,
        ),
        None,
    ),
    (
        "step-disturbance-onset",
        lambda pl: Scenario(
            3000,
            3000,
            PI,
            plant=pl,
            effects=HardwareEffects(gravity="linkage"),
            duration_s=6,
            disturbances=Disturbances(load_kg=14, wind_m_s=15, gust_m_s=5, onset_s=2.0),
        ),
        None,
    ),
    (
        "notch-only-no-saturation",
        lambda pl: Scenario(
            1000,
            1500,
            ControllerSpec("notch"),
            plant=pl,
            effects=HardwareEffects(saturation=False, current_limit=False),
            duration_s=4,
        ),
        None,
    ),
]


@pytest.fixture(scope="module")
def sim():
    return Simulator()


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, rel=1e-12, abs=1e-9)


def _metrics_equal(a, b) -> bool:
    da, db = a.to_dict(), b.to_dict()
    return da.keys() == db.keys() and all(
        da[k] == db[k] or (math.isnan(da[k]) and math.isnan(db[k])) for k in da
    )


def _matches_oracle(got, ref, plant) -> bool:
    return not oracle_mismatches(got, ref, plant)


def test_the_oracle_comparison_fails_on_a_mutated_metric(sim):
    # the comparison the equality tests rest on must see a one-ulp change and a rigid
    # plant's feedhorn figure that is not NaN
    from dataclasses import replace

    sc = Scenario(1000, 1500, PI, TRAP, plant="nonlinear", duration_s=3)
    got, ref = sim.run(sc).metrics, Oracle().run(sc).metrics
    assert _matches_oracle(got, ref, sc.plant)
    assert math.isfinite(got.final_bits)
    bumped = replace(got, final_bits=math.nextafter(got.final_bits, 1e9))
    assert oracle_mismatches(bumped, ref, sc.plant) == ["final_bits"]
    assert oracle_mismatches(replace(got, feedhorn_residual_mm=0.0), ref, sc.plant) == [
        "feedhorn_residual_mm"
    ]


@pytest.mark.parametrize("plant", PLANTS)
def test_batch_equals_engine_on_every_configuration(sim, plant):
    scenarios = [make(plant) for _, make, _ in CONFIGS]
    params = [prm for _, _, prm in CONFIGS]
    batch = simulate_batch(scenarios, params=params, series=True)
    for (name, _, prm), sc, i in zip(CONFIGS, scenarios, range(len(CONFIGS)), strict=True):
        ref = Oracle(profile_with(sim.profile, prm)).run(sc)
        got = batch.sim_result(i, sc, sim.linkage)
        assert got.time_s.size == ref.time_s.size, name
        assert np.max(np.abs(got.position_bits - ref.position_bits)) <= TOL_BITS, name
        for key in SERIES:
            np.testing.assert_allclose(
                getattr(got, key), getattr(ref, key), rtol=1e-9, atol=1e-9, err_msg=name
            )
        for key, value in ref.metrics.to_dict().items():
            if plant != "flexible" and key in FEEDHORN_KEYS:
                assert math.isnan(getattr(got.metrics, key)), (name, key)  # no feedhorn
            else:
                assert _same(getattr(got.metrics, key), value), (name, key)


def test_batch_is_bit_identical_to_the_engine_on_the_thesis_move(sim):
    sc = Scenario(1000, 4000, PI, TRAP, plant="nonlinear", effects=CORR)
    ref = Oracle().run(sc)
    assert _matches_oracle(sim.run(sc).metrics, ref.metrics, sc.plant)
    got = simulate_batch([sc], series=True).sim_result(0, sc)
    assert np.array_equal(got.position_bits, ref.position_bits)
    assert np.array_equal(got.u_calculated_bits, ref.u_calculated_bits)
    assert _matches_oracle(got.metrics, ref.metrics, sc.plant)


def test_results_do_not_depend_on_workers_chunks_or_order(sim):
    scs = [
        Scenario(1000 + 200 * i, 4000 - 150 * i, PI, TRAP, plant=pl, effects=CORR, duration_s=6)
        for i, pl in enumerate(PLANTS * 3)
    ]
    a = simulate_batch(scs, workers=1, chunk_size=100)
    b = simulate_batch(scs, workers=2, chunk_size=1)
    c = simulate_batch(scs[::-1], workers=2, chunk_size=5)
    for key, v in a.metrics.items():
        np.testing.assert_array_equal(v, b.metrics[key])
        np.testing.assert_array_equal(v, c.metrics[key][::-1])


def test_pack_columns_equals_packing_scenario_by_scenario():
    base = Scenario(plant="nonlinear", controller=PI, trajectory=TRAP, effects=CORR, duration_s=4)
    starts, targets = np.array([500.0, 3000, 7000]), np.array([2500.0, 2900, 1000])
    loads, winds = np.array([0.0, 7, 14]), np.array([15.0, 0, 7])
    mm = np.array([4.5, 9.0, 13.5])
    table = pack_columns(
        base,
        3,
        start_bits=starts,
        target_bits=targets,
        load_kg=loads,
        load_at=["reflector", "feedhorn", "reflector"],
        wind_m_s=winds,
        params={"moving_mass_kg": mm},
    )
    scs = [
        base.replace(
            start_bits=float(s),
            target_bits=float(t),
            disturbances=Disturbances(load_kg=float(ld), load_at=at, wind_m_s=float(w)),
        )
        for s, t, ld, at, w in zip(
            starts, targets, loads, ["reflector", "feedhorn", "reflector"], winds, strict=True
        )
    ]
    ref = pack_scenarios(scs, params=[{"moving_mass_kg": float(v)} for v in mm])
    np.testing.assert_array_equal(table.F, ref.F)
    np.testing.assert_array_equal(table.S, ref.S)
    out, ser = run_table(table)
    assert ser is None and out.shape == (3, NM)  # issue 13 added 9 metrics (schema.METRICS)


def test_external_force_series_is_a_row_input_equal_to_the_oracle(sim):
    push = Disturbances(force_time_s=(0.0, 1.0, 2.0), force_n=(0.0, 400.0, 0.0))
    pull = Disturbances(force_time_s=(0.5, 1.7), force_n=(-300.0, 100.0))
    scs = [
        Scenario(2000, 2500, PI, plant="actuator", disturbances=push, duration_s=3),
        Scenario(2000, 2500, PI, plant="actuator", duration_s=3),
        Scenario(2000, 2500, PI, plant="nonlinear", disturbances=pull, duration_s=3),
        Scenario(3000, 2500, PI, plant="flexible", disturbances=push, duration_s=2),
    ]
    b = simulate_batch(scs, series=True)
    for i, sc in enumerate(scs):
        ref = Oracle().run(sc)
        got = b.sim_result(i, sc)
        assert np.array_equal(got.position_bits, ref.position_bits)
        assert np.array_equal(got.u_applied_bits, ref.u_applied_bits)
        assert _matches_oracle(got.metrics, ref.metrics, sc.plant)
    assert b.metrics["final_bits"][0] != b.metrics["final_bits"][1]  # the push mattered


def test_plant_parameters_per_scenario_change_the_result_as_the_profile_would(sim):
    sc = Scenario(
        1000,
        4000,
        PI,
        TRAP,
        plant="nonlinear",
        effects=HardwareEffects(correction=1.5, gravity="linkage"),
        duration_s=12,
    )
    prms = [None, {"moving_mass_kg": 13.5, "antenna_radius_m": 0.07}]
    b = simulate_batch([sc, sc], params=prms)
    assert b.metrics["peak_u_bits"][0] != b.metrics["peak_u_bits"][1]
    ref = Oracle(profile_with(sim.profile, prms[1])).run(sc)
    assert _matches_oracle(b.step_metrics(1), ref.metrics, sc.plant)


def test_a_scenarios_own_plant_parameters_leave_the_controller_nominal(sim):
    # the Monte-Carlo's worst case: the true plant's dead zone differs, the controller's
    # feed-forward keeps the profile's (the firmware's) model
    from vsatctl.sim.run.defaults import profile_scenario

    sc = profile_scenario(sim.profile, 1000, 1400, duration_s=4.0)
    assert sc.controller.feedforward > 0
    prm = {"deadzone_up_bits": 38.0, "moving_mass_kg": 12.0}
    own = sc.replace(plant_params=prm)
    assert own.plant_params == (("deadzone_up_bits", 38.0), ("moving_mass_kg", 12.0))
    assert own.to_dict()["plant_params"] == prm and "plant_params" not in sc.to_dict()
    a = simulate_batch([own], series=True)
    b = simulate_batch([sc], params=[prm], series=True)
    np.testing.assert_array_equal(a.series["u_applied_bits"], b.series["u_applied_bits"])
    assert _metrics_equal(sim.run(own).metrics, a.step_metrics(0))
    # a profile with that dead zone retunes the feed-forward too: another controller
    other = Simulator(profile_with(sim.profile, prm)).run(sc)
    n = other.u_applied_bits.size
    assert not np.array_equal(other.u_applied_bits, a.series["u_applied_bits"][0][:n])
    with pytest.raises(ConfigError, match="plant_params"):
        Scenario(plant_params={"moving_mass_kg": "heavy"})
    with pytest.raises(ConfigError, match="unknown plant parameter"):
        sim.run(sc.replace(plant_params={"Mm": 3.0}))


def test_profile_with_and_nominal_params_round_trip(profile):
    nom = nominal_params(profile)
    assert set(nom) == set(PARAM_FIELDS)
    assert nom["moving_mass_kg"] == 9.0 and nom["coulomb_n"] == 115.0
    assert profile_with(profile, None) is profile
    p2 = profile_with(profile, {"antenna_radius_m": 0.2})
    assert nominal_params(p2)["antenna_radius_m"] == 0.2
    with pytest.raises(ConfigError, match="unknown plant parameter"):
        profile_with(profile, {"mass": 1})


def test_progress_reports_every_scenario():
    calls = []
    scs = [Scenario(1000, 1100 + i, duration_s=1) for i in range(7)]
    simulate_batch(scs, chunk_size=3, workers=2, progress=lambda d, n: calls.append((d, n)))
    assert calls[-1] == (7, 7) and len(calls) == 3


def test_bad_input_is_refused_with_the_name():
    with pytest.raises(OutOfRangeError, match="target_bits"):
        simulate_batch([Scenario(1000, 9000)])
    with pytest.raises(ConfigError, match="unknown plant parameter"):
        simulate_batch([Scenario()], params=[{"Mm": 3}])
    with pytest.raises(ConfigError, match="one entry per scenario"):
        simulate_batch([Scenario()], params=[None, None])
    with pytest.raises(ConfigError, match="start_bits must be within"):
        pack_columns(Scenario(), 2, start_bits=[1000, 50])
    with pytest.raises(ConfigError, match="length 2"):
        pack_columns(Scenario(), 2, wind_m_s=[1, 2, 3])
    with pytest.raises(ConfigError, match="series=True"):
        simulate_batch([Scenario(duration_s=1)]).sim_result(0, Scenario())


def test_warm_up_is_cheap_once_done():
    warm_up()
    assert warm_up() == 0.0


def test_empty_batch():
    b = simulate_batch([])
    assert len(b) == 0 and b.metrics["final_bits"].size == 0


def test_the_kernel_runs_as_plain_python_too():
    # Without numba the same function runs uncompiled (slowly) with the same results.
    from vsatctl.sim.kernel import step as K

    if not hasattr(K.run_rows, "py_func"):
        pytest.skip("numba missing: the kernel is plain Python already")
    scs = [
        Scenario(
            1000,
            1300,
            PI,
            TRAP,
            plant=pl,
            effects=CORR,
            duration_s=0.6,
            disturbances=Disturbances(load_kg=5, wind_m_s=5),
        )
        for pl in PLANTS
    ]
    compiled, _ = run_table(pack_scenarios(scs))
    table = pack_scenarios(scs)
    plain = np.full_like(compiled, np.nan)
    n = int(table.n_steps.max())
    K.run_rows.py_func(table.F, table.S, table.fext, plain, np.zeros((1, 12, 1)), n, False, True)
    np.testing.assert_array_equal(np.nan_to_num(plain, nan=-1), np.nan_to_num(compiled, nan=-1))


def test_a_run_resumed_period_by_period_equals_the_whole_run():
    from vsatctl.sim.kernel import step as K
    from vsatctl.sim.kernel.schema import NM, NSIG

    sc = Scenario(1000, 1400, PI, TRAP, plant="flexible", effects=CORR, duration_s=2)
    whole = simulate_batch([sc], series=True)
    table = pack_scenarios([sc])
    out = np.full((1, NM), np.nan)
    sig = np.zeros((1, NSIG, 1))
    rows = []
    for _ in range(int(table.n_steps[0])):
        K.run_rows(table.F, table.S, table.fext, out, sig, 1, True, False)
        rows.append(sig[0, :, 0].copy())
    got = np.array(rows).T
    for j, name in enumerate(whole.series):
        assert np.array_equal(got[j], whole.series[name][0]), name
    assert whole.metrics["final_bits"][0] == out[0, 4]


def test_the_batch_result_is_typed_and_serialisable():
    import json

    b = simulate_batch([Scenario(1000, 1100, duration_s=1), Scenario(2000, 2000, duration_s=1)])
    d = b.to_dict()
    json.dumps(d, allow_nan=False)
    assert d["n"] == 2 and d["metrics"]["overshoot_pct"][1] is None
