"""Wind gusts from a turbulence spectrum, seeded (issue 24, item 3).

The longitudinal turbulence of the wind is the Kaimal spectrum (IEC 61400-1, the standard
design model of wind loads):

    S(f) = sigma^2 * 4 L / V / (1 + 6 f L / V)^(5/3)        [(m/s)^2 / Hz]

with sigma the turbulence's standard deviation (``gust_m_s``), V the mean speed (``wind_m_s``,
at least 1 m/s here: the spectrum needs a transport speed) and L its integral length scale
(:data:`LENGTH_SCALE_M`).  A time series is its spectral representation (Shinozuka): a sum of
:data:`N_COMPONENTS` cosines at log-spaced frequencies over :data:`BAND_HZ`, each of amplitude
sqrt(2 S(f_i) df_i) and a phase drawn from the seed, scaled so the sum's variance is sigma^2
exactly (the band holds the spectrum's loads on the axis: below it the gust is a slow wind
change, above it the feedhorn's 2.5 Hz and the loop's 100 Hz are passed).  The kernel adds
the sum to the mean wind each period (``plant.body.spectral_gust``); the same seed gives the
same gusts.

ASSUMPTION (the source gives none): L = 20 m, a ground-level site (a VSAT dish 2 m above the
ground; IEC's 340 m is for a turbine's hub height), stated in :data:`LENGTH_SCALE_M`.
"""

from __future__ import annotations

import numpy as np

#: the gust models: a sinusoid of amplitude gust_m_s and period gust_period_s, or Kaimal
GUST_MODELS = ("sine", "kaimal")
#: cosines in the spectral sum
N_COMPONENTS = 16
#: its frequency band [Hz]
BAND_HZ = (0.02, 5.0)
#: the turbulence's integral length scale [m] (ASSUMPTION: ground level)
LENGTH_SCALE_M = 20.0


def kaimal_psd(f_hz, sigma_m_s: float, mean_m_s: float, length_m: float = LENGTH_SCALE_M):
    """The Kaimal spectrum S(f) [(m/s)^2/Hz] (vectorised over ``f_hz``)."""
    v = max(abs(float(mean_m_s)), 1.0)
    f = np.asarray(f_hz, dtype=float)
    return sigma_m_s**2 * 4.0 * length_m / v / (1.0 + 6.0 * f * length_m / v) ** (5.0 / 3.0)


def gust_components(sigma_m_s: float, mean_m_s: float, seed: int):
    """(amplitudes [m/s], angular frequencies [rad/s], phases [rad]) of the spectral sum
    whose variance is ``sigma_m_s``^2, the phases from ``seed``."""
    edges = np.geomspace(*BAND_HZ, N_COMPONENTS + 1)
    f = np.sqrt(edges[:-1] * edges[1:])
    amp = np.sqrt(2.0 * kaimal_psd(f, 1.0, mean_m_s) * np.diff(edges))
    amp *= sigma_m_s * np.sqrt(2.0 / np.sum(amp**2)) if sigma_m_s > 0 else 0.0
    phase = np.random.default_rng(np.random.SeedSequence([int(seed), 24])).uniform(
        0.0, 2 * np.pi, N_COMPONENTS
    )
    return amp, 2.0 * np.pi * f, phase


def gust_series_m_s(t_s, sigma_m_s: float, mean_m_s: float, seed: int):
    """The gust [m/s] at the times ``t_s``: the kernel's own sum (``plant.body.spectral_gust``)
    at each time (for plots, tests and :meth:`Disturbances.wind_speed_m_s`)."""
    from .body import spectral_gust

    amp, w, ph = gust_components(sigma_m_s, mean_m_s, seed)
    t = np.asarray(t_s, dtype=float)
    out = np.array([spectral_gust(x, amp, w, ph, amp.size) for x in t.ravel()])
    return float(out[0]) if t.ndim == 0 else out.reshape(t.shape)


__all__ = [
    "BAND_HZ",
    "GUST_MODELS",
    "LENGTH_SCALE_M",
    "N_COMPONENTS",
    "gust_components",
    "gust_series_m_s",
    "kaimal_psd",
]
