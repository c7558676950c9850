"""Plant models of the elevation axis (SPEC 5): one family, one interface."""

from __future__ import annotations

from ..errors import ConfigError
from ..kinematics import ElevationLinkage
from ..profile import Profile
from .actuator import ActuatorPlant
from .base import PlantModel, Stiction
from .body import advance_body
from .disturbances import Disturbances
from .effects import HardwareEffects
from .flexible import FlexiblePlant
from .linearized import LinearizedPlant
from .nonlinear import NonlinearPlant
from .params import AxisParams
from .wind import wind_force_n

PLANTS = {
    "actuator": ActuatorPlant,
    "linearized": LinearizedPlant,
    "nonlinear": NonlinearPlant,
    "flexible": FlexiblePlant,
}


def make_plant(kind: str, profile: Profile, linkage: ElevationLinkage | None = None) -> PlantModel:
    """Build a plant model of the elevation axis (SPEC 5).

    Parameters
    ----------
    kind : {"actuator", "linearized", "nonlinear", "flexible"}
        "actuator": the thesis's actuator-only model BITS(s)/bits(s) = c a / (s (s + a));
        "linearized": the antenna linearised about theta_b = 0 (stroke x_m0); "nonlinear": the full
        Newton-Euler model (eq. 3.18); "flexible": the actuator coupled to a flexible feedhorn.
    profile : Profile
        The antenna profile (masses, friction, actuator and drive constants).
    linkage : ElevationLinkage, optional
        The profile's linkage (default: built from ``profile``; pass one to share it).

    Returns
    -------
    PlantModel
        The model (:class:`ActuatorPlant`, :class:`LinearizedPlant`, :class:`NonlinearPlant`
        or :class:`FlexiblePlant`).

    Raises
    ------
    ConfigError
        An unknown ``kind``.
    """
    if kind not in PLANTS:
        raise ConfigError(f"plant must be one of {', '.join(PLANTS)}; got {kind!r}")
    lk = linkage or ElevationLinkage(profile)
    return PLANTS[kind](AxisParams.from_profile(profile, lk), lk)


__all__ = [
    "PLANTS",
    "ActuatorPlant",
    "AxisParams",
    "Disturbances",
    "FlexiblePlant",
    "HardwareEffects",
    "LinearizedPlant",
    "NonlinearPlant",
    "PlantModel",
    "Stiction",
    "advance_body",
    "make_plant",
    "wind_force_n",
]
