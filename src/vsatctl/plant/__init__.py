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
from .params import AxisParams, wind_force_n

PLANTS = {
    "actuator": ActuatorPlant,
    "linearized": LinearizedPlant,
    "nonlinear": NonlinearPlant,
    "flexible": FlexiblePlant,
}


def make_plant(kind: str, profile: Profile, linkage: ElevationLinkage | None = None) -> PlantModel:
    """Build a plant model of ``kind`` (actuator, linearized, nonlinear, flexible)."""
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
