"""The boresight error (issue 24): where the beam points, rigid elevation + feedhorn deflection,
converted once (``plant.body.beam_bits``), with its metrics folded in on line by the kernel.

Each check is independent of the code under test: the rigid part against the forward
kinematics of the stroke series, the feedhorn part against the deflection series, the sign
against the physics of the two-mass mode (an accelerated actuator leaves the antenna mass
behind), and the metrics against the series (a second computation, in the test only)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vsatctl import load_profile, resolve_loop
from vsatctl.kinematics import ElevationLinkage
from vsatctl.sim import Scenario, Simulator

PROFILE = load_profile()
LK = ElevationLinkage(PROFILE)
BPM = LK.units.bits_per_m
SIM = Simulator(PROFILE)


def _run(start, target, plant, **opts):
    loop = resolve_loop(PROFILE, options={"plant": plant, "delay": True, **opts})
    return SIM.run(Scenario.from_loop(loop, start_bits=start, target_bits=target))


def _elevation(bits):
    lo, hi = LK.mechanical_stroke_range_m
    return np.asarray(LK.elevation_deg(np.clip(np.asarray(bits) / BPM, lo, hi),
                                       limits="mechanical"), float)  # fmt: skip


@pytest.fixture(scope="module")
def rigid():
    return _run(4000, 1000, "nonlinear")


#: a loop that excites the feedhorn: the default's S-curve without its shaper at jerk 40 000
#: BITS/s^3 (the default loop itself leaves 0.03 deg at the boresight, tests below)
RINGING = {"shaper": "none", "jerk": 40000.0}


@pytest.fixture(scope="module")
def flexible():
    return _run(4000, 1000, "flexible", **RINGING)


def test_on_a_rigid_plant_the_beam_is_the_reflector(rigid):
    # the beam at the end of period k is the stroke at the start of period k + 1
    r = rigid
    el_target = float(_elevation(r.scenario.target_bits))
    np.testing.assert_allclose(
        r.boresight_error_deg[:-1], el_target - r.elevation_deg[1:], rtol=0, atol=1e-9
    )
    np.testing.assert_allclose(r.beam_bits[:-1], r.stroke_m[1:] * BPM, rtol=1e-12)


def test_on_the_flexible_plant_the_beam_adds_the_feedhorn_deflection(flexible):
    r = flexible
    np.testing.assert_allclose(
        r.beam_bits[:-1], (r.stroke_m[1:] + r.feedhorn_deflection_mm[:-1] / 1000) * BPM,
        rtol=1e-12,
    )  # fmt: skip
    assert np.max(np.abs(r.feedhorn_deflection_mm)) > 0.3  # the mode is excited (0.42 mm)


def test_the_sign_the_accelerated_actuator_leaves_the_antenna_behind():
    # 1000 -> 4000 (upward): while the actuator accelerates upward the antenna mass lags
    # (q'' + 2 zeta wn q' + wn^2 q = -x''), so the beam is below the stroke's reading and
    # the boresight error is larger than the rigid error
    r = _run(1000, 4000, "flexible")
    accel = np.diff(r.velocity_bits_s) / np.diff(r.time_s)
    k = int(np.argmax(accel[:200]))
    assert accel[k] > 100.0
    assert r.feedhorn_deflection_mm[k] < 0.0
    assert r.beam_bits[k] < r.stroke_m[k + 1] * BPM
    el_target = float(_elevation(r.scenario.target_bits))
    assert r.boresight_error_deg[k] > el_target - r.elevation_deg[k + 1]


def _series_metrics(r):
    """The boresight metrics recomputed from the series (the test's own computation)."""
    t, m = r.scenario.target_bits, r.metrics
    err = r.boresight_error_deg
    up = float(_elevation(t + 1.0) - _elevation(t)) > 0  # elevation grows with BITS
    sgn_el = math.copysign(1.0, r.scenario.target_bits - r.scenario.start_bits)
    sgn_el = sgn_el if up else -sgn_el
    beyond = max(0.0, float(np.max(-err * sgn_el)))
    deg_per_bit = abs(float(_elevation(t + 0.5) - _elevation(t - 0.5)))
    band_bits = m.settling_band_deg / deg_per_bit
    out_reading = np.flatnonzero(np.abs(r.position_bits - t) > band_bits)
    after = err[out_reading[-1] + 1 :] if out_reading.size else err
    out_beam = np.flatnonzero(np.abs(r.beam_bits - t) > band_bits)
    settle = (out_beam[-1] + 1) * float(r.time_s[1] - r.time_s[0]) if out_beam.size else 0.0
    return beyond, float(np.max(np.abs(after))), settle


@pytest.mark.parametrize("fixture", ["rigid", "flexible"])
def test_the_kernels_boresight_metrics_equal_the_series(fixture, request):
    r = request.getfixturevalue(fixture)
    m = r.metrics
    beyond, residual, settle = _series_metrics(r)
    assert m.boresight_overshoot_deg == pytest.approx(beyond, abs=1e-9)
    assert m.boresight_residual_deg == pytest.approx(residual, abs=1e-9)
    assert m.boresight_settling_s == pytest.approx(settle, abs=1e-9)


def test_the_feedhorn_rings_at_the_boresight_where_the_rigid_figure_is_quiet(flexible):
    # issue 24's finding (SF1200, 4000 -> 1000 with the delay, a loop without its shaper): no
    # rigid overshoot, the boresight rings 0.22 deg after the reading has settled
    m = flexible.metrics
    assert m.overshoot_deg < 0.05
    assert m.boresight_residual_deg > 5 * m.overshoot_deg
    assert m.boresight_settling_s > m.settling_abs_s
    s = flexible.summary()
    assert s["boresight_residual_db"] == pytest.approx(
        flexible.beam.loss_db(m.boresight_residual_deg)
    )


def test_the_default_loop_is_quiet_at_the_boresight():
    # issue 24: planned within the actuator, shaped against the feedhorn (was 0.33 deg)
    m = _run(4000, 1000, "flexible").metrics
    assert m.boresight_overshoot_deg < 0.05 and m.boresight_residual_deg < 0.05


def test_a_rigid_plant_has_no_feedhorn_figures_but_a_boresight(rigid):
    d = rigid.to_dict()["metrics"]
    for key in ("residual_deflection_mm", "feedhorn_residual_mm", "feedhorn_residual_deg"):
        assert d[key] is None, key
    assert d["boresight_overshoot_deg"] is not None
    assert d["boresight_settling_s"] is not None


def test_a_move_of_no_length_has_no_overshoot_but_a_residual():
    r = _run(3000, 3000, "flexible")
    assert math.isnan(r.metrics.boresight_overshoot_deg)
    assert r.metrics.boresight_residual_deg == pytest.approx(_series_metrics(r)[1], abs=1e-9)
