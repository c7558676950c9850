"""Input shapers (issue 14 item 4)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vsatctl import load_profile
from vsatctl.control.shaper import (
    KINDS,
    InputShaper,
    ShaperSpec,
    compare_shapers,
    continuous_impulses,
    fixed_point_bound,
    residual_vibration,
)
from vsatctl.errors import ConfigError

WD = 16.0  # SPEC 2: feedhorn damped 16 rad/s, zeta 0.0133
Z = 0.0133


@pytest.mark.parametrize("kind", KINDS)
def test_ideal_shapers_sum_to_one_and_cancel_the_nominal_mode(kind):
    a, t = continuous_impulses(kind, WD / (2 * math.pi), Z)
    assert a.sum() == pytest.approx(1.0, abs=1e-12)
    wn = WD / math.sqrt(1 - Z * Z)
    res = residual_vibration(a, t, wn, Z)
    # EI leaves its design tolerance V = 5 % at the nominal frequency (Singhose; exactly 5 %
    # undamped, 4.8 % with the K^i damping weights at zeta 0.0133); the others cancel it
    assert res == pytest.approx(0.05 if kind == "ei" else 0.0, abs=3e-3)


def test_residual_of_an_unshaped_step_is_one():
    assert residual_vibration([1.0], [0.0], 10.0, 0.05) == pytest.approx(1.0)


def test_residual_formula_against_a_simulated_oscillator():
    # oracle: superpose the impulse responses of the damped mode and compare amplitudes
    sp = ShaperSpec("zv", WD / (2 * math.pi), 0.1)
    a, t = sp.impulses()
    wn = 1.1 * sp.wn_rad_s()
    wd = wn * math.sqrt(1 - 0.01)
    tt = t[-1] + np.linspace(0, 2, 4001)
    y = sum(
        ai * np.exp(-0.1 * wn * (tt - ti)) * np.sin(wd * (tt - ti))
        for ai, ti in zip(a, t, strict=True)
    )
    ref = np.exp(-0.1 * wn * (tt - t[0])) * np.sin(wd * (tt - t[0]))
    env = np.exp(-0.1 * wn * (tt - t[-1]))
    ratio = np.abs(y / env).max() / np.abs(ref / np.exp(-0.1 * wn * (tt - t[0]))).max()
    assert ratio == pytest.approx(residual_vibration(a, t, wn, 0.1), rel=2e-3)


def test_the_discrete_shaper_passes_a_step_and_keeps_its_final_value():
    sh = InputShaper(ShaperSpec.from_profile(load_profile(), "zvd"))
    sh.reset(1000.0)
    out = [sh.step(1100.0) for _ in range(60)]
    assert out[0] > 1000 and out[-1] == pytest.approx(1100.0, abs=1e-9)
    assert np.all(np.diff(out) >= 0)


def test_discrete_taps_keep_each_impulse_mean_time():
    sp = ShaperSpec("zvd", WD / (2 * math.pi), Z)
    n, a = sp.discrete(0.01)
    a0, t0 = sp.impulses()
    assert a.sum() == pytest.approx(1.0)
    assert (n * 0.01 * a).sum() == pytest.approx((a0 * t0).sum(), abs=1e-12)


def test_compare_table_orders_robustness_as_the_literature():
    rows = {r.kind: r for r in compare_shapers(WD / (2 * math.pi), Z)}
    assert rows["zv"].duration_s < rows["mzv"].duration_s < rows["zvd"].duration_s
    assert rows["zvd"].worst_within_20_pct < rows["zv"].worst_within_20_pct
    assert rows["2hump-ei"].worst_within_20_pct < rows["zvd"].worst_within_20_pct
    assert all(r.residual_pct < 1.0 for k, r in rows.items() if k != "ei")


@settings(max_examples=100, deadline=None)
@given(st.sampled_from(KINDS), st.lists(st.integers(0, 8191), min_size=1, max_size=80))
def test_fixed_point_within_its_bound_of_the_float_form(kind, refs):
    spec = ShaperSpec.from_profile(load_profile(), kind)
    fl, fx = InputShaper(spec), InputShaper(ShaperSpec(kind, spec.freq_hz, spec.zeta, True))
    fl.reset(refs[0])
    fx.reset(refs[0])
    for r in refs:
        a, b = fl.step(r), fx.step(r)
        assert abs(a - b) <= fixed_point_bound(fx.spec, 8191)
    for _ in range(70):  # a held reference comes out unchanged in fixed point
        out = fx.step(refs[-1])
    assert out == refs[-1]


def test_bad_mode_is_one_clear_error():
    with pytest.raises(ConfigError):
        ShaperSpec("zz")
    with pytest.raises(ConfigError):
        ShaperSpec("zv", -1.0)
    with pytest.raises(ConfigError):
        ShaperSpec("zv", 1.0, 1.0)


def test_cli_shaper_json_and_plot(tmp_path, capsys):
    import json

    from vsatctl.cli.main import main

    f = tmp_path / "s.svg"
    assert main(["shaper", "--json", "--plot", str(f)]) == 0
    d = json.loads(capsys.readouterr().out)
    assert [s["kind"] for s in d["shapers"]] == list(KINDS)
    keys = {"duration_s", "residual_pct", "residual_minus20_pct", "residual_plus20_pct"}
    for s in d["shapers"]:
        assert keys <= set(s)
    assert f.stat().st_size > 0
    assert main(["shaper"]) == 0
    assert "2hump-ei" in capsys.readouterr().out
    assert main(["shaper", "--zeta", "1.5"]) == 2
    err = capsys.readouterr().err
    assert "damping ratio" in err and len(err.strip().splitlines()) == 1
