"""Wind gusts from the Kaimal spectrum (issue 24, item 3): the spectral sum's variance is the
stated sigma, its spectrum falls with frequency as Kaimal's, it is seeded, and the kernel's
wind is the mean plus exactly that sum."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vsatctl import load_profile
from vsatctl.errors import ConfigError
from vsatctl.plant import Disturbances, HardwareEffects
from vsatctl.plant.gusts import BAND_HZ, gust_components, gust_series_m_s, kaimal_psd
from vsatctl.sim import Scenario, Simulator

PROFILE = load_profile()


def test_the_kaimal_spectrum_is_its_formula():
    # S(f) = sigma^2 4 L / V / (1 + 6 f L / V)^(5/3), L = 20 m, V = 10 m/s, sigma 2, f 0.1 Hz
    want = 4.0 * 4 * 20 / 10 / (1 + 6 * 0.1 * 20 / 10) ** (5 / 3)
    assert kaimal_psd(0.1, 2.0, 10.0) == pytest.approx(want, rel=1e-12)
    f = np.geomspace(*BAND_HZ, 50)
    assert np.all(np.diff(kaimal_psd(f, 2.0, 10.0)) < 0)  # falls with frequency


def test_the_sum_has_the_stated_variance_and_is_seeded():
    amp, w, ph = gust_components(3.0, 12.0, seed=5)
    assert np.sum(amp**2) / 2 == pytest.approx(9.0, rel=1e-12)
    t = np.arange(0.0, 2000.0, 0.05)
    g = gust_series_m_s(t, 3.0, 12.0, 5)
    assert g.std() == pytest.approx(3.0, rel=0.05) and abs(g.mean()) < 0.3
    assert np.array_equal(g, gust_series_m_s(t, 3.0, 12.0, 5))
    assert not np.array_equal(g, gust_series_m_s(t, 3.0, 12.0, 6))
    edges = np.geomspace(*BAND_HZ, amp.size + 1)
    density = amp**2 / 2 / np.diff(edges)  # the sum's spectrum: Kaimal's shape, falling
    assert np.all(density[:-1] > density[1:])
    s = kaimal_psd(w / 2 / np.pi, 1.0, 12.0)
    np.testing.assert_allclose(density / density[0], s / s[0], rtol=1e-12)


def _drift(seed, model="kaimal"):
    fx = HardwareEffects(deadzone=False, friction=False, gravity="off", back_drivable=True)
    dist = Disturbances(wind_m_s=10.0, gust_m_s=2.0, gust_model=model, gust_seed=seed)
    loop = Simulator(PROFILE).loop(Scenario(3000, 3000, plant="nonlinear", effects=fx,
                                            duration_s=3.0, disturbances=dist))  # fmt: skip
    return np.array([loop.step(u_bits=0.0).velocity_bits_s for _ in range(300)])


def test_the_kernel_runs_the_seeded_components_of_each_scenario():
    # the kernel's row holds exactly plant.gusts' components (one definition of the sum)
    from vsatctl.plant.gusts import N_COMPONENTS
    from vsatctl.sim.kernel.schema import P
    from vsatctl.sim.kernel.table import pack_scenarios

    dist = Disturbances(wind_m_s=10.0, gust_m_s=2.0, gust_model="kaimal", gust_seed=1)
    sc = Scenario(3000, 3000, plant="nonlinear", duration_s=1.0, disturbances=dist)
    f = pack_scenarios([sc], PROFILE).F[0]
    amp, w, ph = gust_components(2.0, 10.0, 1)
    assert f[P.GUST_N] == N_COMPONENTS
    assert np.array_equal(f[P.GS_AMP0 : P.GS_AMP0 + N_COMPONENTS], amp)
    assert np.array_equal(f[P.GS_W0 : P.GS_W0 + N_COMPONENTS], w)
    assert np.array_equal(f[P.GS_PH0 : P.GS_PH0 + N_COMPONENTS], ph)
    # ... and the force follows: seeded, and not the sine
    a, b, c = _drift(1), _drift(1), _drift(2)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert not np.array_equal(_drift(1, "sine"), a)
    v = [dist.wind_speed_m_s(k * 0.01) for k in range(300)]
    assert not math.isclose(v[0], v[150])


def test_bad_gust_settings_are_refused():
    with pytest.raises(ConfigError, match="gust_model must be sine or kaimal"):
        Disturbances(gust_model="dryden")
    with pytest.raises(ConfigError, match="gust_seed must be an integer within 0..2"):
        Disturbances(gust_seed=-3)
