"""Issue 12, item 5: the kernel's exact shortcuts change no bit.

The Monte-Carlo path keeps no series, so the rest of a run at an exact fixed point is folded
into the metrics at once (``metrics_kernel.metric_fill``) and the pose's terms are computed
once per pose; the equality test (test_step_equality.py) runs with series.  Here the same rows
run with and without the shortcut, with and without series, and in pieces (resumed), and the
metrics must agree bit for bit; the thesis's wind model and moment arm (profile settings the
hypothesis test does not draw) are checked against the oracle.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from _oracle_compare import oracle_mismatches
from oracle.engine import Simulator as Oracle
from vsatctl import load_profile
from vsatctl.control import ControllerSpec, TrajectorySpec
from vsatctl.control.shaper import ShaperSpec
from vsatctl.plant import Disturbances, HardwareEffects
from vsatctl.sim import Scenario, Simulator
from vsatctl.sim.kernel import step as K
from vsatctl.sim.kernel.schema import NM, NSIG, SIGNAL_NAMES, M
from vsatctl.sim.kernel.table import context_for, pack_columns
from vsatctl.sim.montecarlo.spread import FailureSpecs, SpreadSpec
from vsatctl.sim.montecarlo.sweep import MC_EFFECTS, MonteCarloJob, job_profile, move_time_s, sample
from vsatctl.sim.run.batch import set_metric_options

PROFILE = load_profile()


def _bits(a) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(a, dtype=np.float64)).view(np.int64)


def _chunk(base: Scenario, n: int = 256, seed: int = 3):
    """A Monte-Carlo chunk's rows (the sweep's own sampler and durations)."""
    specs = FailureSpecs().resolve(PROFILE)
    job = MonteCarloJob(
        n=n, seed=seed, base=base, spread=SpreadSpec().resolve(PROFILE), specs=specs,
        profile_json=PROFILE.model_dump_json(), duration_s=None, settle_window_s=10.0,
        band_pct=2.0, n_worst=0, chunk_size=n,
    )  # fmt: skip
    prof, ctx = job_profile(job), context_for(PROFILE)
    s = sample(job, 0, n)
    dur = np.round(move_time_s(job, s["target_bits"] - s["start_bits"], prof) + 10.0, 2)
    table = pack_columns(
        base, n, start_bits=s["start_bits"], target_bits=s["target_bits"],
        duration_s=np.clip(dur, ctx.T, 3600.0), load_kg=s["load_kg"], load_at=s["load_at"],
        wind_m_s=s["wind_m_s"], gust_m_s=s["gust_m_s"],
        params={k: s[k] for k in ("moving_mass_kg", "antenna_radius_m", "coulomb_n")},
        profile=PROFILE, check=False,
    )  # fmt: skip
    set_metric_options(table, 2.0, band_deg=specs.settling_band_deg)
    return table


def _run(table, *, shortcut=True, series=False, pieces=1):
    S = table.S.copy()
    out = np.full((len(table), NM), np.nan)
    n_max = int(table.n_steps.max())
    step = -(-n_max // pieces)
    buf = np.zeros((len(table), NSIG, step) if series else (1, NSIG, 1))
    for _ in range(pieces):
        K.run_rows(table.F, S, table.fext, out, buf, step, series, shortcut)
    return out


LOOPS = {
    "default": Scenario(
        0, 0, ControllerSpec("pi", kp=2.4, ki=5.0), TrajectorySpec(350.0, 350.0),
        plant="actuator", effects=MC_EFFECTS,
    ),
    "beyond-pi": Scenario(
        0, 0,
        ControllerSpec("pi", kp=16, ki=10, feedforward=1.0, anti_windup="conditional"),
        TrajectorySpec(500.0, 2000.0, shape="scurve", jerk_bits_s3=8000.0,
                       vmax_down_bits_s=460.0),
        plant="nonlinear", effects=MC_EFFECTS, shaper=ShaperSpec("mzv", 3.0, 0.05),
    ),
}  # fmt: skip


@pytest.mark.parametrize("loop", sorted(LOOPS))
def test_the_fixed_point_fill_equals_stepping_every_period(loop):
    table = _chunk(LOOPS[loop])
    ref = _run(table, shortcut=False)
    # the current's rms and the winding's rise are folded over a fixed point in closed form
    # (n i^2, the first-order decay to the n-th power): equal to stepping to rounding
    closed = [M.RMS_CURRENT_A, M.WINDING_TEMP_RISE_C]
    exact = [j for j in range(NM) if j not in closed]
    for kw in ({}, {"series": True}, {"pieces": 7}, {"pieces": 3, "series": True}):
        got = _run(table, **kw)
        assert np.array_equal(_bits(got[:, exact]), _bits(ref[:, exact])), kw
        np.testing.assert_allclose(got[:, closed], ref[:, closed], rtol=1e-12, atol=1e-15)
    # the fill is exercised: many rows end at rest with every signal but the time repeating
    n = int(table.n_steps.min())
    buf = np.zeros((len(table), NSIG, n))
    K.run_rows(table.F, table.S.copy(), table.fext, np.full((len(table), NM), np.nan), buf, n,
               True, False)  # fmt: skip
    tail = buf[:, 1:, -50:]
    at_rest = np.all(tail == tail[:, :, -1:], axis=(1, 2))
    assert at_rest.sum() >= 10


@pytest.mark.parametrize("arm", ["lagrange", "thesis-eq-3.18"])
@pytest.mark.parametrize("wind_model", ["physical", "thesis-4.13"])
@pytest.mark.parametrize("plant", ["actuator", "nonlinear", "flexible"])
def test_the_pose_terms_shared_per_pose_equal_the_oracle(arm, wind_model, plant):
    prof = PROFILE.replace(disturbance={"wind_model": wind_model})
    sc = Scenario(
        1200, 5200, ControllerSpec("pi", kp=2.4, ki=5.0), TrajectorySpec(350.0, 350.0),
        plant=plant, duration_s=4.0,
        effects=HardwareEffects(correction=1.5, gravity="linkage", moment_arm=arm),
        disturbances=Disturbances(load_kg=6.0, load_at="feedhorn", wind_m_s=12.0,
                                  gust_m_s=3.0, onset_s=0.5),
    )  # fmt: skip
    got, ref = Simulator(prof).run(sc), Oracle(prof).run(sc)
    for name in SIGNAL_NAMES[1:10]:
        assert np.array_equal(_bits(getattr(got, name)), _bits(getattr(ref, name))), name
    assert not oracle_mismatches(got.metrics, ref.metrics, plant)


finite = st.floats(-1e4, 1e4, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(
    start=st.sampled_from((1000.0, 3000.0)), move=st.sampled_from((0.0, 1.0, -40.0, 2500.0)),
    y_off=st.sampled_from((0.0, 0.4, -3.0, 30.0, -2600.0)), k0=st.integers(0, 400),
    n=st.integers(0, 400), plan_end=st.floats(0.0, 8.0), window=st.sampled_from((0.0, 0.005, 2.0)),
    u=finite, defl=finite, vel=finite, stroke=st.sampled_from((0.01, 0.0, 0.3)),
    acc=st.lists(finite, min_size=6, max_size=6), lo_hi=st.sampled_from((-1.0, 3.0, 50.0)),
)  # fmt: skip
def test_metric_fill_is_metric_update_repeated(
    start, move, y_off, k0, n, plan_end, window, u, defl, vel, stroke, acc, lo_hi
):
    from vsatctl.sim.kernel.metrics import metric_fill, metric_reset, metric_update
    from vsatctl.sim.kernel.schema import NP, NS, SIG, P, S

    f = np.zeros(NP)
    f[P.START_BITS], f[P.TARGET_BITS], f[P.PERIOD_S] = start, start + move, 0.01
    f[P.N_STEPS], f[P.RESIDUAL_WINDOW_S], f[P.PLAN_END_S] = k0 + n + 3, window, plan_end
    f[P.BAND_PCT], f[P.RISE_LO], f[P.RISE_HI] = 2.0, 0.1, 0.9
    f[P.BAND_ABS_BITS], f[P.INHIBIT_ABS_BITS], f[P.U_MAX_BITS] = 2.0, 5.0, 255.0
    f[P.SATURATION], f[P.X_LO_M], f[P.X_HI_M] = 1.0, 0.0, 0.3
    s = np.zeros(NS)
    metric_reset(s)
    if lo_hi >= 0:  # accumulators part-way through a run
        s[S.M_REL_MAX], s[S.M_I_LO], s[S.M_Y_MIN], s[S.M_Y_MAX] = acc[0], lo_hi, acc[1], acc[2]
        s[S.M_PEAK_U], s[S.M_N_SAT], s[S.M_N_INHIBIT] = abs(acc[3]), lo_hi, 7.0
        s[S.M_FH_MAX], s[S.M_DEF_MAX], s[S.M_N_STOP] = abs(acc[4]), abs(acc[5]), 2.0
    sig = np.zeros(NSIG)
    sig[SIG.POSITION_BITS] = start + move + y_off
    sig[SIG.U_CALCULATED_BITS], sig[SIG.U_APPLIED_BITS] = u, max(min(u, 255.0), -255.0)
    sig[SIG.FEEDHORN_DEFLECTION_MM], sig[SIG.VELOCITY_BITS_S] = defl, vel
    sig[SIG.STROKE_M] = stroke
    a, b = s.copy(), s.copy()
    for k in range(k0, k0 + n):
        sig[SIG.TIME_S] = k * f[P.PERIOD_S]
        metric_update(f, a, k, sig)
    metric_fill(f, b, k0, k0 + n, sig)
    assert np.array_equal(_bits(a), _bits(b))
