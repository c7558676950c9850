"""Beam model of the dish: a pointing error in degrees is also a loss in dB.

For a uniformly illuminated-to-tapered parabolic reflector the half-power beamwidth is
theta_3dB ~ k lambda / D with k ~ 70 deg (the usual rule of thumb for VSAT dishes), and the
main lobe is close to Gaussian, so a pointing error theta costs
L = 12 (theta / theta_3dB)^2 dB (3 dB at theta = theta_3dB / 2, the half-power point:
12 * 0.25 = 3).  The rule describes the main lobe only (about theta < theta_3dB, where it
gives up to 12 dB); beyond it the dish is off the satellite and the number only says so (it is
not clipped: a 4 deg overshoot at 14.5 GHz reads 132 dB).  The profile's ``[specs]`` section
holds the dish diameter, the Tx/Rx bands (typical Ku-band values: a profile assumption) and
both coefficients.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import ConfigError, is_number, require_finite
from .profile import Profile, load_profile

#: speed of light in vacuum [m/s] (exact, SI)
C_M_S = 299_792_458.0


def _out(x):
    return float(x) if np.ndim(x) == 0 else x


def wavelength_m(frequency_ghz):
    """Free-space wavelength lambda = c / f for a frequency in GHz (vectorised)."""
    f = require_finite("frequency_ghz", frequency_ghz)
    if np.any(f <= 0):
        raise ConfigError(f"frequency_ghz must be > 0, got {float(np.min(f)):g}")
    return _out(C_M_S / (f * 1e9))


def beamwidth_3db_deg(frequency_ghz, diameter_m, *, factor_deg: float = 70.0):
    """Half-power beamwidth theta_3dB = k lambda / D [deg] (vectorised)."""
    d = require_finite("diameter_m", diameter_m)
    if np.any(d <= 0):
        raise ConfigError(f"diameter_m must be > 0, got {float(np.min(d)):g}")
    if not (is_number(factor_deg) and factor_deg > 0):
        raise ConfigError(f"factor_deg must be a number > 0, got {factor_deg!r}")
    return _out(factor_deg * np.asarray(wavelength_m(frequency_ghz)) / d)


def pointing_loss_db(error_deg, beamwidth_deg, *, coefficient_db: float = 12.0):
    """Pointing loss L = c (theta / theta_3dB)^2 [dB, >= 0] for an error of either sign
    (vectorised).  NaN in (a value not reached) gives NaN out."""
    e = np.asarray(error_deg, dtype=float)
    bw = require_finite("beamwidth_deg", beamwidth_deg)
    if np.any(bw <= 0):
        raise ConfigError(f"beamwidth_deg must be > 0, got {float(np.min(bw)):g}")
    if np.any(np.isinf(e)):
        raise ConfigError("error_deg must be finite (NaN marks a value not reached)")
    return _out(coefficient_db * (e / bw) ** 2)


@dataclass(frozen=True)
class BeamModel:
    """The dish's beam at its Tx and Rx bands.  ``loss_db`` uses the top of the Tx band (the
    narrowest beam, the worst case); ``loss_rx_db`` the top of the Rx band."""

    diameter_m: float
    tx_freq_ghz: tuple[float, float]
    rx_freq_ghz: tuple[float, float]
    factor_deg: float = 70.0
    coefficient_db: float = 12.0

    @classmethod
    def from_profile(cls, profile: Profile | None = None) -> BeamModel:
        s = (profile or load_profile()).specs
        return cls(
            diameter_m=s.dish_diameter_m,
            tx_freq_ghz=(s.tx_freq_low_ghz, s.tx_freq_high_ghz),
            rx_freq_ghz=(s.rx_freq_low_ghz, s.rx_freq_high_ghz),
            factor_deg=s.beamwidth_factor_deg,
            coefficient_db=s.loss_coefficient_db,
        )

    def beamwidth_deg(self, frequency_ghz):
        return beamwidth_3db_deg(frequency_ghz, self.diameter_m, factor_deg=self.factor_deg)

    @property
    def tx_beamwidth_deg(self) -> float:
        """theta_3dB at the top of the Tx band (the narrowest beam)."""
        return self.beamwidth_deg(self.tx_freq_ghz[1])

    @property
    def rx_beamwidth_deg(self) -> float:
        return self.beamwidth_deg(self.rx_freq_ghz[1])

    def loss_db(self, error_deg):
        """Tx pointing loss [dB] of a pointing error [deg] (worst case of the band)."""
        return pointing_loss_db(
            error_deg, self.tx_beamwidth_deg, coefficient_db=self.coefficient_db
        )

    def loss_rx_db(self, error_deg):
        return pointing_loss_db(
            error_deg, self.rx_beamwidth_deg, coefficient_db=self.coefficient_db
        )

    def to_dict(self) -> dict:
        return {
            "diameter_m": self.diameter_m,
            "tx_freq_ghz": list(self.tx_freq_ghz),
            "rx_freq_ghz": list(self.rx_freq_ghz),
            "factor_deg": self.factor_deg,
            "coefficient_db": self.coefficient_db,
            "tx_beamwidth_deg": self.tx_beamwidth_deg,
            "rx_beamwidth_deg": self.rx_beamwidth_deg,
        }


__all__ = ["C_M_S", "BeamModel", "beamwidth_3db_deg", "pointing_loss_db", "wavelength_m"]
