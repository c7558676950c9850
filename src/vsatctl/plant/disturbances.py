"""External disturbances on the elevation axis: added load mass, wind, a force time series."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from ..errors import ConfigError, is_number

LoadAt = Literal["reflector", "feedhorn"]


@dataclass(frozen=True)
class Disturbances:
    """Disturbances applied in the simulation: added load, wind and an external force series.

    Parameters
    ----------
    load_kg : float, optional
        Added mass [kg] (0..200; default 0; thesis tests: 14 kg behind the reflector, 7 kg on
        the feedhorn).
    load_at : {"reflector", "feedhorn"}, optional
        Where the load sits; selects the lever arm of the profile's ``[disturbance]`` section
        (an assumption, see the profile).  Default "reflector".
    wind_m_s : float, optional
        Mean wind speed [m/s] (-60..60; default 0; 7 m/s "normal", 15 m/s "strong"), signed:
        > 0 blows onto the reflector's face (from where the dish points), < 0 from behind; the
        force is :mod:`vsatctl.plant.wind`'s, 1/2 rho V|V| c_d A on the reflector, a torque
        about the elevation axis.
    gust_m_s : float, optional
        Amplitude of a sinusoidal gust [m/s] (0..60; default 0):
        V(t) = wind + gust sin(2 pi t / period).
    gust_period_s : float, optional
        Its period [s] (0.05..3600; default 4).
    gust_model : {"sine", "kaimal"}, optional
        "sine" (default: ``gust_m_s`` the sinusoid's amplitude) or "kaimal": turbulence of
        standard deviation ``gust_m_s`` from the Kaimal spectrum about the mean wind
        (:mod:`vsatctl.plant.gusts`), seeded by ``gust_seed``.
    gust_seed : int, optional
        The Kaimal gusts' seed (0..2^32; default 0).
    force_time_s : tuple of float, optional
        Times of an external force series on the actuator [s] (strictly increasing; default
        none).
    force_n : tuple of float, optional
        The force at those times [N], positive extending; linearly interpolated, zero outside
        the series.
    onset_s : float, optional
        The load and the wind act from this time on [s] (0..3600; default 0: throughout): a
        step disturbance.

    Raises
    ------
    ConfigError
        A value out of its range, a force series of unequal lengths, non-finite or not
        increasing in time.
    """

    load_kg: float = 0.0
    load_at: LoadAt = "reflector"
    wind_m_s: float = 0.0
    gust_m_s: float = 0.0
    gust_period_s: float = 4.0
    gust_model: Literal["sine", "kaimal"] = "sine"
    gust_seed: int = 0
    force_time_s: tuple[float, ...] = field(default=())
    force_n: tuple[float, ...] = field(default=())
    onset_s: float = 0.0

    def __post_init__(self):
        _check("onset_s", self.onset_s, 0, 3600, "s")
        _check("load_kg", self.load_kg, 0, 200, "kg")
        _check("wind_m_s", self.wind_m_s, -60, 60, "m/s")
        _check("gust_m_s", self.gust_m_s, 0, 60, "m/s")
        _check("gust_period_s", self.gust_period_s, 0.05, 3600, "s")
        if self.gust_model not in ("sine", "kaimal"):
            raise ConfigError(f"gust_model must be sine or kaimal, got {self.gust_model!r}")
        gs = self.gust_seed
        if not (isinstance(gs, int) and not isinstance(gs, bool) and 0 <= gs < 2**32):
            raise ConfigError(f"gust_seed must be an integer within 0..2^32, got {gs!r}")
        if self.load_at not in ("reflector", "feedhorn"):
            raise ConfigError(f"load_at must be reflector or feedhorn, got {self.load_at!r}")
        t, f = np.asarray(self.force_time_s, float), np.asarray(self.force_n, float)
        if t.shape != f.shape:
            raise ConfigError("force_time_s and force_n must have the same length")
        if t.size and (not np.all(np.isfinite(t)) or not np.all(np.isfinite(f))):
            raise ConfigError("the external force series must be finite numbers")
        if t.size > 1 and np.any(np.diff(t) <= 0):
            raise ConfigError("force_time_s must be strictly increasing")

    @property
    def any(self) -> bool:
        """Whether any disturbance is set (a load, wind, a gust or a force series)."""
        return self.load_kg > 0 or self.wind_m_s != 0 or self.gust_m_s > 0 or len(self.force_n) > 0

    def wind_speed_m_s(self, t_s: float) -> float:
        """The wind speed at a time: the mean plus the gust (``onset_s`` is not applied here).

        Parameters
        ----------
        t_s : float
            Time [s].

        Returns
        -------
        float
            Wind speed [m/s].
        """
        if self.gust_m_s == 0:
            return self.wind_m_s
        if self.gust_model == "kaimal":
            from .gusts import gust_series_m_s

            return self.wind_m_s + float(
                gust_series_m_s(t_s, self.gust_m_s, self.wind_m_s, self.gust_seed)
            )
        from .body import wind_speed

        return wind_speed(t_s, self.wind_m_s, self.gust_m_s, self.gust_period_s)

    def external_force_n(self, t_s: float) -> float:
        """The external force series at a time (linear interpolation, 0 outside the series).

        Parameters
        ----------
        t_s : float
            Time [s].

        Returns
        -------
        float
            Force on the actuator [N], positive extending.
        """
        if not self.force_n:
            return 0.0
        t = self.force_time_s
        if t_s < t[0] or t_s > t[-1]:
            return 0.0
        return float(np.interp(t_s, t, self.force_n))


def _check(name, v, lo, hi, unit):
    if not (is_number(v) and lo <= v <= hi):
        raise ConfigError(f"{name} must be within {lo:g}..{hi:g} {unit}, got {v!r}")
