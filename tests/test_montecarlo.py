"""Monte-Carlo robustness sweeps (issue 8, deliverable 2): sampling, specs, reproducibility,
worst cases reproducible with the engine, bounded memory."""

import json
import math
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from vsatctl.control import ControllerSpec, TrajectorySpec
from vsatctl.errors import ConfigError
from vsatctl.jsonable import to_jsonable as _jsonable
from vsatctl.plant import HardwareEffects
from vsatctl.sim import Simulator
from vsatctl.sim.montecarlo.sweep import (
    BLOCK,
    KEPT,
    MC_CONTROLLER,
    MC_EFFECTS,
    MC_TRAJECTORY,
    FailureSpecs,
    Relative,
    SpreadSpec,
    Uniform,
    load_spread_file,
    run_montecarlo,
    sample,
)

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "montecarlo_spread.toml"
#: the thesis's loop (run_montecarlo's default is the profile's [loop], the beyond-PI one)
THESIS = dict(controller=MC_CONTROLLER, trajectory=MC_TRAJECTORY, plant="nonlinear",
              effects=MC_EFFECTS, shaper=None)  # fmt: skip


def as_json(result) -> str:
    return json.dumps(_jsonable(result.to_dict()), allow_nan=False, sort_keys=True)


@pytest.fixture(scope="module")
def small():
    return run_montecarlo(600, seed=7)


def test_json_contract_keys(small):
    d = small.to_dict()
    assert {"n", "summary", "failures", "worst"} <= set(d)
    assert d["n"] == 600
    for metric in (
        "overshoot_deg",
        "final_error_deg",
        "overshoot_db",
        "final_error_db",
        "settling_abs_s",
        "overshoot_pct",
        "settling_time_s",
        "steady_state_error_bits",
        "peak_u_bits",
    ):
        s = d["summary"][metric]
        assert {"min", "p50", "p95", "max"} <= set(s)
        assert s["min"] <= s["p50"] <= s["p95"] <= s["max"]
    f = d["failures"]
    assert 0 <= f["count"] <= 600 and f["rate"] == f["count"] / 600
    # issue 15: the physical specs by default, and "any" (a run counts once there)
    assert set(f["by_spec"]) == {"final_error_deg", "overshoot_deg", "settling_deg", "any"}
    assert (
        f["by_spec"]["any"] == f["count"] <= sum(v for k, v in f["by_spec"].items() if k != "any")
    )
    assert f["specs"]["final_error_max_deg"] == 0.1 and f["specs"]["settling_band_deg"] == 0.05
    assert d["windup"] == int(np.count_nonzero(small.values["peak_u_bits"] > 255))
    assert len(d["worst"]) == 5
    w = d["worst"][0]
    assert {"index", "score", "failed", "params", "metrics"} <= set(w)
    assert {
        "moving_mass_kg",
        "antenna_radius_m",
        "coulomb_n",
        "deadzone_up_bits",
        "load_kg",
        "wind_m_s",
        "start_bits",
        "target_bits",
    } <= set(w["params"])
    scores = [x["score"] for x in d["worst"]]
    assert scores == sorted(scores, reverse=True)
    assert json.loads(as_json(small))["n"] == 600  # JSON-clean (NaN -> null)


def test_same_seed_same_result_whatever_the_workers_and_chunks(small):
    again = run_montecarlo(600, seed=7, workers=1, chunk_size=256)
    other = run_montecarlo(600, seed=7, workers=2, chunk_size=300)  # rounded up to 512
    assert as_json(small) == as_json(again) == as_json(other)
    np.testing.assert_array_equal(small.values["overshoot_pct"], again.values["overshoot_pct"])
    assert as_json(run_montecarlo(600, seed=8)) != as_json(small)


def test_a_longer_sweep_extends_a_shorter_one():
    a = run_montecarlo(300, seed=3, duration_s=2.0)
    b = run_montecarlo(700, seed=3, duration_s=2.0)
    for name in KEPT:
        np.testing.assert_array_equal(a.values[name], b.values[name][:300])


def test_worst_cases_reproduce_with_the_reference_engine(small):
    for k in range(2):
        sc, prof = small.worst_scenario(k)
        band_deg = small.failures["specs"]["settling_band_deg"]
        m = Simulator(prof).run(sc, band_pct=2.0, band_deg=band_deg).metrics.to_dict()
        got = small.worst[k]["metrics"]
        for key, v in m.items():
            if key in ("settling_band_pct", "settling_band_deg"):
                continue
            assert (math.isnan(v) and math.isnan(got[key])) or got[key] == pytest.approx(v), key


def test_worst_cases_explain_their_failures(small):
    specs = small.failures["specs"]
    for w in small.worst:
        m = w["metrics"]
        broken = {
            "final_error_deg": abs(m["final_error_deg"]) > specs["final_error_max_deg"],
            "overshoot_deg": m["overshoot_deg"] > specs["overshoot_max_deg"],
            "settling_deg": m["settling_abs_s"] != m["settling_abs_s"],  # NaN: not settled
        }
        # every listed failure is a broken spec, and every broken spec is listed
        assert set(w["failed"]) == {k for k, bad in broken.items() if bad}, w
        assert (w["score"] > 1) == bool(w["failed"])
        assert w["windup"] == (m["peak_u_bits"] > specs["windup_u_bits"])


def test_losses_in_db_follow_the_beam_model(small, profile):
    from vsatctl.beam import BeamModel

    beam = BeamModel.from_profile(profile)
    v = small.values
    np.testing.assert_allclose(v["overshoot_db"], beam.loss_db(v["overshoot_deg"]), rtol=1e-12)
    # 12 (theta / theta_3dB)^2 by hand, theta_3dB = 70 c / (f D) at the top of the Tx band
    bw = (
        70.0
        * 299_792_458.0
        / (profile.specs.tx_freq_high_ghz * 1e9)
        / profile.specs.dish_diameter_m
    )
    np.testing.assert_allclose(v["final_error_db"], 12.0 * (v["final_error_deg"] / bw) ** 2)
    assert small.summary["overshoot_db"]["max"] == pytest.approx(
        beam.loss_db(small.summary["overshoot_deg"]["max"])
    )


def test_the_sweep_agrees_with_the_series_path_of_the_design_layer():
    # oracle: design.evaluate judges the same samples (same sampler, seed) from the series
    # (issue 15's second path, used by `vsatctl tune`); the metrics agree to the kernel's
    # resolution and so do the failure counts on this sample
    from vsatctl.design.evaluate import run_physical_montecarlo

    mc = run_montecarlo(256, seed=1, workers=1, **THESIS)  # the design layer's default loop
    ph = run_physical_montecarlo(256, seed=1, workers=1)
    np.testing.assert_allclose(mc.values["overshoot_deg"], ph.metrics["overshoot_deg"], atol=0.02)
    np.testing.assert_allclose(
        mc.values["final_error_deg"], np.abs(ph.metrics["final_error_deg"]), atol=0.02
    )
    # the kernel's time beyond transmit_inhibit_deg (its BITS at the target) against the
    # series' (elevation through the kinematics, and the slightly different plant run): a
    # period apart typically, at most 0.5 s (measured 0.32 s on this sample)
    d_inh = np.abs(mc.values["inhibit_s"] - ph.metrics["inhibit_s"])
    assert np.median(d_inh) <= 0.02 and d_inh.max() <= 0.5
    assert mc.failures["by_spec"]["overshoot_deg"] == ph.by_spec()["overshoot"]
    assert mc.failures["by_spec"]["any"] == ph.by_spec()["any"]


def test_samples_respect_the_spread(profile):
    r = run_montecarlo(1, seed=0)
    job = r.job
    s = sample(job, 0, 3 * BLOCK)
    sp = job.spread
    for name in (
        "moving_mass_kg",
        "antenna_radius_m",
        "coulomb_n",
        "deadzone_up_bits",
        "deadzone_down_bits",
        "load_kg",
        "wind_m_s",
    ):
        u = sp[name]
        assert isinstance(u, Uniform)
        assert np.all((s[name] >= u.low) & (s[name] <= u.high)), name
    assert sp["moving_mass_kg"] == Uniform(4.5, 13.5)  # Mm 9 kg +/- 50 %
    assert sp["deadzone_down_bits"] == Uniform(-19.5, -10.5)  # -15 +/- 30 %
    assert sp["load_kg"] == Uniform(0.0, 14.0) and sp["wind_m_s"] == Uniform(0.0, 15.0)
    lo, hi = sp["start_bits"].low, sp["start_bits"].high
    for key in ("start_bits", "target_bits"):
        assert np.all((s[key] >= lo) & (s[key] <= hi)) and np.all(s[key] == np.round(s[key]))
    assert np.all(np.abs(s["target_bits"] - s["start_bits"]) >= 100 - 1)
    assert s["start_bits"].min() < lo + 300 and s["start_bits"].max() > hi - 300  # whole range
    assert set(s["load_at"]) == {"reflector"}
    with pytest.raises(ConfigError, match="multiple"):
        sample(job, 5, 10)


def test_spread_from_dict_forms(linkage):
    sp = SpreadSpec.from_dict(
        {
            "moving_mass_kg": 9,
            "antenna_radius_m": [0.1, 0.2],
            "coulomb_n": {"pct": 20},
            "wind_m_s": {"low": 2, "high": 4},
            "load_at": "feedhorn",
            "start_deg": [20, 30],
            "target_deg": 60,
            "min_move_bits": 0,
        },
        linkage=linkage,
    )
    assert sp.moving_mass_kg == 9.0 and sp.antenna_radius_m == Uniform(0.1, 0.2)
    assert sp.coulomb_n == Relative(20) and sp.load_at == ("feedhorn",)
    assert sp.start_bits.low == pytest.approx(float(linkage.bits_from_elevation(20)))
    r = run_montecarlo(50, spread=sp, seed=1, duration_s=3.0)
    assert all(w["params"]["load_at"] == "feedhorn" for w in r.worst)
    assert all(w["params"]["moving_mass_kg"] == 9.0 for w in r.worst)
    assert all(
        w["params"]["target_bits"] == pytest.approx(float(linkage.bits_from_elevation(60)))
        for w in r.worst
    )


@pytest.mark.parametrize(
    "data, match",
    [
        ({"mass": 3}, "unknown key"),
        ({"coulomb_n": "lots"}, "must be a number"),
        ({"coulomb_n": [3, 1]}, "low <= high"),
        ({"coulomb_n": {"pct": 150}}, "pct must be within"),
        ({"start_deg": [5, 30]}, "start_deg"),
        ({"start_bits": 10, "start_deg": 30}, "not both"),
        ({"load_at": ["roof"]}, "load_at"),
        ({"start_deg": {"pct": 5}}, "pct is not allowed"),
    ],
)
def test_spread_errors_name_the_key(data, match, linkage):
    with pytest.raises(ConfigError, match=match):
        SpreadSpec.from_dict(data, linkage=linkage)


@pytest.mark.parametrize(
    "spread, match",
    [
        (SpreadSpec(deadzone_up_bits=Uniform(-5, 10)), "deadzone_up_bits"),
        (SpreadSpec(moving_mass_kg=Uniform(0, 4)), "moving_mass_kg"),
        (SpreadSpec(wind_m_s=Uniform(0, 80)), "wind_m_s"),
        (SpreadSpec(start_bits=Uniform(0, 8000)), "operating range"),
        (SpreadSpec(target_bits=Uniform(1000, 1100), min_move_bits=100), "too narrow"),
    ],
)
def test_spread_resolution_checks_ranges(spread, match):
    with pytest.raises(ConfigError, match=match):
        run_montecarlo(10, spread=spread)


def test_specs_decide_the_failures():
    loose = FailureSpecs(final_error_max_deg=50, overshoot_max_deg=50, settling_band_deg=10)
    r = run_montecarlo(300, seed=2, specs=loose)
    assert r.failures["count"] == 0 and all(w["score"] <= 1 for w in r.worst)
    # the percent specs join when given (and only then)
    tight = loose.__class__(
        final_error_max_deg=50,
        overshoot_max_deg=50,
        settling_band_deg=10,
        max_overshoot_pct=0.01,
        max_settling_s=0.01,
        require_settled=True,
    )
    r = run_montecarlo(300, seed=2, specs=tight, **THESIS)  # it overshoots in every run
    bs = r.failures["by_spec"]
    assert set(bs) == {"final_error_deg", "overshoot_deg", "settling_deg", "overshoot_pct",
                       "settling_pct", "any"}  # fmt: skip
    assert r.failures["count"] == 300 and bs["any"] == 300
    # with a 10 deg band a short move starts in it (settling 0 s): only the others are late
    st = r.values["settling_abs_s"]
    assert 0 < bs["settling_deg"] == int(np.count_nonzero(np.isnan(st) | (st > 0.01))) < 300
    with pytest.raises(ConfigError, match="band_deg must be within 0..10"):
        run_montecarlo(10, specs=FailureSpecs(settling_band_deg=50))
    with pytest.raises(ConfigError, match="max_overshoot_pct"):
        FailureSpecs(max_overshoot_pct=-1)
    with pytest.raises(ConfigError, match="unknown key"):
        FailureSpecs.from_dict({"max_os": 3})


def test_unsettled_runs_fail_and_show_as_not_reached():
    # a P controller with the stall stop stops short of target: never settles
    r = run_montecarlo(
        200,
        seed=4,
        controller=ControllerSpec("p", kp=0.5),
        trajectory=None,
        effects=HardwareEffects(stall_stop_s=0.5),
        duration_s=4.0,
    )
    s = r.summary["settling_abs_s"]
    assert s["not_reached"] > 0
    assert r.failures["by_spec"]["settling_deg"] >= s["not_reached"]
    assert json.loads(as_json(r))["summary"]["settling_abs_s"]["max"] is None


@pytest.mark.parametrize(
    "controller, trajectory",
    [
        (ControllerSpec("pi"), None),
        (ControllerSpec("pi-notch"), TrajectorySpec(350, 350)),
        (ControllerSpec("pid-lpf"), TrajectorySpec(350, 350)),
    ],
)
def test_candidate_controllers_run(controller, trajectory):
    r = run_montecarlo(100, seed=5, controller=controller, trajectory=trajectory)
    assert r.config["controller"]["kind"] == controller.kind
    assert np.all(np.isfinite(r.values["peak_u_bits"]))


def test_without_trajectory_large_moves_saturate():
    with_t = run_montecarlo(200, seed=6)
    without = run_montecarlo(200, seed=6, trajectory=None)
    assert without.summary["saturated_s"]["p50"] > with_t.summary["saturated_s"]["p50"]
    assert without.windup > with_t.windup  # counted, not a failure (issue 15)


def test_working_memory_is_bounded_by_the_chunk():
    def working(n):
        tracemalloc.start()
        try:
            run_montecarlo(n, seed=1, duration_s=0.5, workers=2, chunk_size=512)
            peak = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
        return peak - n * (len(KEPT) * 8 + 4)  # less what is kept per scenario

    # finished chunks are collected and dropped while the sweep runs (a future kept per chunk
    # held every chunk's result to the end: +2.4 MB at 16384 scenarios, growing with n); the
    # one-time costs (compiled code, the profile's context) go first, outside the measure
    run_montecarlo(1024, seed=2, duration_s=0.5, workers=2, chunk_size=512)
    small, big = working(1024), working(16384)
    # at most one more chunk's tables in flight (which one the two threads hold at the peak
    # is a matter of timing): its parameter and state rows
    from vsatctl.sim.kernel.schema import NP, NS

    one_chunk = 512 * (NP + NS) * 8
    assert big < 1.2 * small + one_chunk, (small, big, one_chunk)


def test_progress_and_validation():
    calls = []
    run_montecarlo(
        600,
        seed=1,
        duration_s=1.0,
        chunk_size=256,
        workers=1,
        progress=lambda d, n: calls.append((d, n)),
    )
    assert calls == [(256, 600), (512, 600), (600, 600)]
    for kw, match in [
        ({"n": 0}, "n must be"),
        ({"n": 10, "seed": -1}, "seed"),
        ({"n": 10, "plant": "rigid"}, "plant"),
        ({"n": 10, "workers": 0}, "workers"),
        ({"n": 10, "settle_window_s": 0}, "settle_window_s"),
    ]:
        with pytest.raises(ConfigError, match=match):
            run_montecarlo(**kw)


def test_study_file_example_loads_and_runs(linkage):
    study = load_spread_file(EXAMPLE, linkage=linkage)
    assert study["loop"]["controller"] == "pi"
    assert study["spread"].load_at == ("reflector", "feedhorn")
    specs = FailureSpecs.from_dict(study["specs"])
    r = run_montecarlo(100, spread=study["spread"], specs=specs, seed=1)
    assert r.failures["specs"]["max_settling_s"] == 20.0
    # the study's percent specs join the physical ones
    assert {"overshoot_pct", "steady_state_error_bits", "peak_u_bits"} <= set(r.failures["by_spec"])


def test_study_file_errors(tmp_path):
    with pytest.raises(ConfigError, match="file not found"):
        load_spread_file(tmp_path / "none.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[spread\n")
    with pytest.raises(ConfigError, match="invalid TOML"):
        load_spread_file(bad)
    bad.write_text("[runs]\n")
    with pytest.raises(ConfigError, match="unknown key"):
        load_spread_file(bad)
    bad.write_text("[spread]\ncoulomb_n = [1]\n")
    with pytest.raises(ConfigError, match="coulomb_n"):
        load_spread_file(bad)


@pytest.mark.parametrize(
    "kw, message",
    [
        ({"trajectory": "none"},
         "trajectory must be a TrajectorySpec, None .no trajectory. or \"profile\""),
        ({"controller": "pi"}, "controller must be a ControllerSpec"),
        ({"effects": {"delay": True}}, "effects must be a HardwareEffects"),
        ({"spread": {"load_kg": 3}}, "spread must be a SpreadSpec"),
        ({"chunk_size": 0}, "chunk_size must be an integer >= 1"),
        ({"duration_s": -1.0}, "duration_s must be within"),
    ],
)
def test_wrong_argument_types_are_refused_up_front_not_in_a_worker(kw, message):
    # issue 18: run_montecarlo(2000, trajectory="none") raised AttributeError in a thread
    with pytest.raises(ConfigError, match=message):
        run_montecarlo(2000, **kw)
