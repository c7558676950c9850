"""The potentiometer's noise (issue 24, item 2): sigma in counts from the profile, added to the
reading before its rounding, a pure function of the seed and the period."""

from __future__ import annotations

import numpy as np
import pytest

from vsatctl import load_profile, resolve_loop
from vsatctl.plant import HardwareEffects
from vsatctl.sim import Scenario, Simulator
from vsatctl.sim.kernel.drive import gaussian, read_sensor

PROFILE = load_profile()
SIM = Simulator(PROFILE)
BPM = 40315.0


def test_the_noise_is_a_standard_normal_and_a_pure_function():
    g = np.array([gaussian(7, k) for k in range(40000)])
    assert abs(g.mean()) < 0.02 and g.std() == pytest.approx(1.0, abs=0.02)
    assert np.mean(np.abs(g) > 1.96) == pytest.approx(0.05, abs=0.005)  # normal, not uniform
    assert gaussian(7, 123) == gaussian(7, 123) != gaussian(8, 123)
    assert gaussian(7, 123) != gaussian(7, 124)


def test_the_reading_adds_sigma_before_rounding():
    x = 3000.3 / BPM
    clean = read_sensor(x, BPM, False, 8191.0)
    noisy = np.array([read_sensor(x, BPM, False, 8191.0, 0.5, 3.0, k) for k in range(20000)])
    assert noisy.mean() == pytest.approx(clean, abs=0.02)
    assert noisy.std() == pytest.approx(0.5, rel=0.03)
    counts = np.array([read_sensor(x, BPM, True, 8191.0, 0.5, 3.0, k) for k in range(200)])
    assert set(np.unique(counts)) <= {2998.0, 2999.0, 3000.0, 3001.0, 3002.0}


def _hold(profile, seed=0, noise=True):
    fx = HardwareEffects(correction=1.5, gravity="linkage", noise=noise, noise_seed=seed)
    sc = Scenario(3000, 3000, plant="nonlinear", effects=fx, duration_s=4.0)
    return Simulator(profile).run(sc)


def test_a_noisy_run_is_repeatable_and_its_seed_matters():
    a, b, c = _hold(PROFILE), _hold(PROFILE), _hold(PROFILE, seed=1)
    assert np.array_equal(a.position_bits, b.position_bits)
    assert not np.array_equal(a.position_bits, c.position_bits)
    assert np.all(_hold(PROFILE, noise=False).position_bits == 3000.0)


def test_sigma_acts_as_its_name_says():
    def spread(prof):
        return float(np.std(_hold(prof).position_bits))

    lo, hi = spread(PROFILE.replace(sensor={"noise_counts_sigma": 0.3})), spread(PROFILE)
    assert 0 < lo < hi
    assert spread(PROFILE.replace(sensor={"noise_counts_sigma": 0.0})) == 0.0


def test_the_noisy_loop_still_never_beats_its_bound():
    loop = resolve_loop(PROFILE, options={"plant": "nonlinear", "noise": True, "delay": True})
    for a, b in ((1000, 4000), (3000, 3100), (3100, 3000)):
        s = SIM.run(Scenario.from_loop(loop, start_bits=a, target_bits=b)).summary()
        assert not s["time_ratio"] < 1.0, (a, b, s["time_ratio"])


def test_bad_seed_is_refused():
    from vsatctl.errors import ConfigError

    with pytest.raises(ConfigError, match="noise_seed must be an integer within 0..2"):
        HardwareEffects(noise_seed=-1)


def test_a_noisy_loop_writes_a_valid_profile_loop():
    # the tuner's [loop] table: the noise switch is a [loop] key, a run's seed is not
    from vsatctl.design.tune import loop_from_table, loop_table

    loop = resolve_loop(PROFILE, options={"noise": True})
    table = loop_table(loop)
    assert table["noise"] is True and "noise_seed" not in table
    assert loop_from_table(table, PROFILE).effects.noise
