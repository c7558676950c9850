"""Wind on the reflector as a torque about the elevation axis (SPEC 5, thesis 4.2).

Physical model (``wind_model = "physical"``, the default).  A horizontal wind of speed V blows
onto the reflector face (V > 0: from the direction the antenna points).  The reflector is a
flat plate of area A and drag coefficient c_d; the force normal to it is the dynamic pressure
times c_d times the area projected normal to the wind, which follows the elevation:

    F_n = 1/2 rho V|V| c_d A cos(elevation)         (SF1200 face-on: 57.6 N at 7 m/s, 264.6 N at 15)

It acts through the centre of pressure, ``wind_lever_m`` (a profile assumption) from the
elevation axis perpendicular to the boresight, positive above it; its torque about the axis is

    tau = wind_lever_m * 1/2 rho V|V| c_d A cos(elevation) |cos(elevation)|

(positive raises the elevation: a wind from the front tips the dish towards the sky; beyond the
zenith the same wind reaches its back and pushes it down).  Like every other generalized force
it reaches the actuator as tau * dtheta1/dx (plant/lagrange.py; the terms themselves are
plant.body's wind_pressure and wind_share, the kernel's).

Thesis model (``wind_model = "thesis-4.13"``).  The thesis writes F = c_d A rho V^2 (no 1/2) and
quotes 130 N at 7 m/s and 600 N at 15 m/s, which neither that formula (115 N, 529 N) nor the
physical one gives with A = 1.5 m^2; the option keeps its quoted values (F = 600 N (V / 15)^2,
130.7 N at 7 m/s) and its resolution on the actuator, F cos(90 deg - theta1 - thetaA), with the
force taken perpendicular to the crank and always extending.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError, require_finite
from ..profile import Profile
from .body import wind_pressure, wind_share

#: The thesis's quoted wind force at 15 m/s [N] (thesis 4.2.4) and the V^2 law through it.
THESIS_FORCE_15_N = 600.0
THESIS_COEFF_N_S2_M2 = THESIS_FORCE_15_N / 15.0**2
WIND_MODELS = ("physical", "thesis-4.13")


def half_rho_cd_area(profile: Profile) -> float:
    """1/2 rho c_d A [N s^2/m^2] of the profile's reflector."""
    d = profile.disturbance
    return 0.5 * d.air_density_kg_m3 * d.wind_drag_coefficient * d.wind_area_m2


def _speed(speed_m_s):
    v = require_finite("wind_m_s", speed_m_s)
    if np.any(np.abs(v) > 60):
        raise ConfigError("wind_m_s must be within -60..60 m/s")
    return v


def _out(x):
    return float(x) if np.ndim(x) == 0 else x


def wind_force_n(speed_m_s, profile: Profile, elevation_deg=0.0, *, model: str | None = None):
    """Wind force on the reflector [N], normal to it, for a wind ``speed_m_s`` onto its face.

    Physical: 1/2 rho V|V| c_d A cos(elevation) (``elevation_deg`` 0 = face-on; SF1200: 57.6 N
    at 7 m/s, 264.6 N at 15 m/s).  ``model="thesis-4.13"``: the thesis's quoted values,
    600 N (V / 15)^2 (130.7 N at 7 m/s), independent of the elevation.  ``model`` None takes
    the profile's ``disturbance.wind_model``.
    """
    v = _speed(speed_m_s)
    m = profile.disturbance.wind_model if model is None else model
    if m not in WIND_MODELS:
        raise ConfigError(f"wind model must be one of {', '.join(WIND_MODELS)}; got {m!r}")
    if m == "thesis-4.13":
        return _out(THESIS_COEFF_N_S2_M2 * v * np.abs(v) + 0.0 * np.asarray(elevation_deg))
    el = np.radians(require_finite("elevation_deg", elevation_deg))
    return _out(half_rho_cd_area(profile) * v * np.abs(v) * np.cos(el))


def wind_torque_nm(speed_m_s, elevation_deg, profile: Profile):
    """Torque of the physical wind model about the elevation axis [N m] (positive raises)."""
    v = _speed(speed_m_s)
    el = np.radians(require_finite("elevation_deg", elevation_deg))
    # the kernel's terms (plant.body) elementwise: q V|V| times the lever's share over a unit arm
    share = _py(wind_share)(0, profile.disturbance.wind_lever_m, np.cos(el), 1.0, 0.0)
    return _out(_py(wind_pressure)(half_rho_cd_area(profile), v) * share)


def _py(fn):
    """The plain-Python body of a compiled block (applied to numpy arrays elementwise)."""
    return getattr(fn, "py_func", fn)
