"""The result types of :mod:`vsatctl.kinematics`: a position and a velocity solution.

:class:`LinkagePose` (what :meth:`~vsatctl.kinematics.ElevationLinkage.pose` returns) and
:class:`LinkageRates` (what :meth:`~vsatctl.kinematics.ElevationLinkage.rates` returns) are
frozen dataclasses whose fields are floats for a scalar stroke and arrays otherwise, with a
JSON-ready :meth:`to_dict`.  :data:`Limits` names the two admitted ranges.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from .jsonable import fields_dict

Limits = Literal["operating", "mechanical"]


class _JsonFields:
    """Mixin of the result dataclasses: :meth:`to_dict`."""

    def to_dict(self) -> dict:
        """JSON-ready: every field, arrays as lists.

        Returns
        -------
        dict
        """
        return fields_dict(self)


@dataclass(frozen=True)
class LinkagePose(_JsonFields):
    """Position solution of the linkage (:meth:`ElevationLinkage.pose`).

    Every field is a float for a scalar stroke, an array of the stroke's shape otherwise.

    Parameters
    ----------
    stroke_m : float or ndarray
        Actuator stroke LS [m].
    bits : float or ndarray
        The potentiometer reading at that stroke [BITS] (exact, not rounded).
    elevation_deg : float or ndarray
        Elevation angle of the reflector's boresight [deg].
    crank_deg : float or ndarray
        Crank angle theta1 [deg].
    coupler_deg : float or ndarray
        Actuator (coupler) angle thetaA [deg].
    transmission_deg : float or ndarray
        Transmission angle mu = 180 - (theta1 - thetaA) [deg].
    in_range : bool or ndarray of bool
        The stroke lies in the operating range.
    """

    stroke_m: np.ndarray
    bits: np.ndarray
    elevation_deg: np.ndarray
    crank_deg: np.ndarray
    coupler_deg: np.ndarray
    transmission_deg: np.ndarray
    in_range: np.ndarray


@dataclass(frozen=True)
class LinkageRates(_JsonFields):
    """Velocity solution for a stroke rate (:meth:`ElevationLinkage.rates`; SPEC 3, thesis 2.2).

    Every field is a float for a scalar stroke, an array of the stroke's shape otherwise.

    Parameters
    ----------
    crank_rate_deg_s : float or ndarray
        Crank rate omega1 [deg/s].
    coupler_rate_deg_s : float or ndarray
        Actuator (coupler) rate omegaA [deg/s].
    elevation_rate_deg_s : float or ndarray
        Elevation rate [deg/s] (equal to omega1).
    endpoint_vx_m_s, endpoint_vy_m_s : float or ndarray
        Velocity components of the end point at ``radius_m`` from the crank joint [m/s].
    endpoint_speed_m_s : float or ndarray
        Its speed R |omega1| [m/s].
    endpoint_direction_deg : float or ndarray
        Its direction atan2(VY, VX) [deg].
    """

    crank_rate_deg_s: np.ndarray  # omega1 = elevation rate
    coupler_rate_deg_s: np.ndarray  # omegaA
    elevation_rate_deg_s: np.ndarray
    endpoint_vx_m_s: np.ndarray
    endpoint_vy_m_s: np.ndarray
    endpoint_speed_m_s: np.ndarray
    endpoint_direction_deg: np.ndarray
