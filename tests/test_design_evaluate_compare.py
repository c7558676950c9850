"""vsatctl.design.compare: candidates judged on the same plants and samples (the report's
verdict, issue 15 item 3)."""

from dataclasses import replace

import numpy as np
import pytest

from vsatctl.design.compare import (
    VERDICT_PLANTS,
    Candidate,
    CandidateVerdict,
    Comparison,
    Judgement,
    compare_candidates,
    sample_rows,
    worst_runs,
)
from vsatctl.design.evaluate import REPRESENTATIVE_MOVES_DEG, MovesOutcome, SampleOutcome, _run
from vsatctl.design.space import BASELINE, loop_from_params
from vsatctl.design.specs import CORE_SPECS, PhysicalSpecs, SpecEvaluation
from vsatctl.errors import ConfigError
from vsatctl.profile import load_profile

N = 64  # one Monte-Carlo block: a few seconds per candidate and plant


# --- the rule on synthetic outcomes (no simulation) -------------------------------------------
def _judgement(plant: str, failed_runs: int, n: int, tx_s: float) -> Judgement:
    fails = np.zeros((n, len(CORE_SPECS)), dtype=bool)
    fails[:failed_runs, 1] = True  # overshoot
    fails[: failed_runs // 2, 3] = True  # and some of them also settling: counted once
    m = len(REPRESENTATIVE_MOVES_DEG)
    metrics = {"time_to_transmit_s": np.full(m, tx_s)} | {
        k: np.zeros(m) for k in ("settling_abs_s", "overshoot_deg", "final_error_deg")
    }
    ev = SpecEvaluation(metrics, np.zeros((len(REPRESENTATIVE_MOVES_DEG), 4), bool), CORE_SPECS,
                        np.zeros(len(REPRESENTATIVE_MOVES_DEG), bool))  # fmt: skip
    moves = MovesOutcome(REPRESENTATIVE_MOVES_DEG, ev, np.full(len(REPRESENTATIVE_MOVES_DEG), 20.0))
    sample = SampleOutcome(n, 1, CORE_SPECS, fails, np.zeros(n, bool), {})
    return Judgement(plant, sample, moves)


def _synthetic(rows) -> Comparison:
    """rows: (label, {plant: (failed runs of 1000, time to transmit)})"""
    verdicts = tuple(
        CandidateVerdict(
            Candidate(label, BASELINE),
            {p: _judgement(p, f, 1000, t) for p, (f, t) in on.items()},
        )
        for label, on in rows
    )
    return Comparison(verdicts, ("nonlinear", "flexible"), 1000, 1, 0.01, PhysicalSpecs())


def test_recommends_only_a_candidate_that_passes_on_every_plant():
    cmp_ = _synthetic(
        [
            ("fast, fails everywhere", {"nonlinear": (500, 1.0), "flexible": (500, 1.0)}),
            ("fast, fails on flexible", {"nonlinear": (5, 1.5), "flexible": (11, 1.5)}),
            ("slow, passes", {"nonlinear": (10, 4.0), "flexible": (0, 4.5)}),
            ("slower, passes", {"nonlinear": (0, 6.0), "flexible": (0, 6.0)}),
        ]
    )
    assert cmp_.passing() == ["slow, passes", "slower, passes"]
    assert cmp_.failing() == ["fast, fails everywhere", "fast, fails on flexible"]
    assert cmp_.recommended == "slow, passes"  # the fastest that passes, on its slower plant
    assert cmp_["slow, passes"].objective_s == 4.5
    assert cmp_["fast, fails on flexible"].failing_plants(0.01) == ["flexible"]


def test_recommends_nothing_when_nothing_passes():
    cmp_ = _synthetic([("a", {"nonlinear": (11, 1.0), "flexible": (0, 1.0)})])
    assert cmp_.recommended is None and cmp_.passing() == []
    assert cmp_.to_dict()["recommended"] is None


def test_failure_counts_are_per_spec_and_any_never_summed():
    j = _judgement("nonlinear", 40, 1000, 1.0)
    bs = j.sample.by_spec()
    assert bs["overshoot"] == 40 and bs["settling"] == 20
    assert bs["any"] == 40  # a run failing two specs counts once
    assert bs["any"] != sum(v for k, v in bs.items() if k != "any")


# --- the real comparison on the SF1200 ---------------------------------------------------------
@pytest.fixture(scope="module")
def real():
    tuned = loop_from_params(
        {
            "controller": "pid",
            "kp": 12.0,
            "ki": 0.3,
            "kd": 1.0,
            "trajectory": "trapezoid",
            "vmax_bits_s": 300.0,
            "accel_bits_s2": 2000.0,
            "decel_bits_s2": 1000.0,
        }  # fmt: skip
    )
    cands = [Candidate("thesis", BASELINE), Candidate("same loop again", BASELINE),
             Candidate("other", tuned)]  # fmt: skip
    return compare_candidates(cands, n=N, seed=3, workers=1)


def test_every_candidate_on_every_plant_with_the_same_samples(real):
    assert real.plants == VERDICT_PLANTS == ("nonlinear", "flexible")
    for v in real.verdicts:
        assert list(v.on) == list(VERDICT_PLANTS)
        for p, j in v.on.items():
            assert j.plant == p and j.sample.n == N
    a, b = real["thesis"], real["same loop again"]
    for p in real.plants:  # common random numbers: the same loop gives the same runs
        assert np.array_equal(a.on[p].sample.fails, b.on[p].sample.fails)
        np.testing.assert_array_equal(
            a.on[p].sample.metrics["overshoot_deg"], b.on[p].sample.metrics["overshoot_deg"]
        )
    # ... and the two plants are really two models (the feedhorn mode changes the runs)
    x = a.on["nonlinear"].sample.metrics["overshoot_deg"]
    y = a.on["flexible"].sample.metrics["overshoot_deg"]
    assert not np.array_equal(x, y)
    for v in real.verdicts:
        for j in v.on.values():
            bs = j.sample.by_spec()
            per = [bs[s] for s in j.sample.names]
            assert max(per) <= bs["any"] <= min(sum(per), N)
            assert bs["any"] == int(np.count_nonzero(j.sample.fails.any(axis=1)))


def test_a_worst_case_re_simulated_from_its_sampled_row_gives_the_same_metrics(real):
    """The worst-case table's parameters are really the run's: re-run run i from
    sample_rows and judge it again."""
    prof = load_profile()
    j = real["other"].on["flexible"]
    i = worst_runs(j, 1)[0]
    (row,) = sample_rows(BASELINE, [i], n=N, seed=3, profile=prof)
    cols = {k: np.array([v]) for k, v in row.items()}
    ev, _ = _run(replace(real["other"].candidate.loop, plant="flexible"), prof, cols, 10.0,
                 real.specs)  # fmt: skip
    for k in ("overshoot_deg", "final_error_deg", "time_to_transmit_s"):
        np.testing.assert_allclose(ev.metrics[k][0], j.sample.metrics[k][i], rtol=0, atol=1e-12)


def test_worst_runs_are_failed_runs_largest_first(real):
    j = real["thesis"].on["nonlinear"]
    idx = worst_runs(j, 3)
    os_ = j.sample.metrics["overshoot_deg"]
    assert all(j.sample.failed[i] for i in idx)
    assert list(os_[idx]) == sorted(os_[j.sample.failed], reverse=True)[:3]


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"candidates": []}, "at least one candidate"),
        ({"candidates": [Candidate("a", BASELINE), Candidate("a", BASELINE)]}, "unique"),
        ({"plants": ("rigid",)}, "plant must be one of"),
        ({"plants": ()}, "at least one plant"),
        ({"n": 0}, "n must be an integer"),
        ({"seed": -1}, "seed must be"),
        ({"max_failure_rate": 1.5}, "max_failure_rate"),
    ],
)
def test_bad_input_is_one_clear_error(kw, match):
    args = {"candidates": [Candidate("a", BASELINE)], "n": 1, "seed": 0} | kw
    with pytest.raises(ConfigError, match=match):
        compare_candidates(args.pop("candidates"), **args)


def test_sample_rows_rejects_a_run_outside_the_sample():
    with pytest.raises(ConfigError, match="run index"):
        sample_rows(BASELINE, [N], n=N, seed=3)
