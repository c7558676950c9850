"""The oracle's plant family (the object models of the original engine)."""

from vsatctl.kinematics import ElevationLinkage
from vsatctl.plant.params import AxisParams

from .actuator import ActuatorPlant
from .flexible import FlexiblePlant
from .linearized import LinearizedPlant
from .nonlinear import NonlinearPlant

PLANTS = {
    "actuator": ActuatorPlant,
    "linearized": LinearizedPlant,
    "nonlinear": NonlinearPlant,
    "flexible": FlexiblePlant,
}


def make_plant(kind, profile, linkage=None):
    lk = linkage or ElevationLinkage(profile)
    return PLANTS[kind](AxisParams.from_profile(profile, lk), lk)
