"""Base attitude compensation (issue 6, part 2): look angles -> commands in the base's frame.

A VSAT on a vehicle, a trailer or an unlevelled tripod does not stand level.  Its azimuth
axis is the base's own vertical, its azimuth zero is the base's forward direction, and its
feed rotator turns about the beam.  Given the base's attitude, this module turns the true
azimuth, elevation and skew of a satellite into the azimuth, elevation and feed-rotation
commands the antenna needs in its own frame — by an exact rotation, not a small-angle sum.

Frames and signs
----------------
The base frame is the aircraft convention: x forward (azimuth command 0), y to the right,
z down.  Its attitude is the Z-Y-X Euler sequence from local north-east-down: **heading**
(true, clockwise from north: the bearing of the forward axis), then **pitch** (forward end up
positive), then **roll** (right side down positive).  ``R = Rz(heading) Ry(pitch) Rx(roll)``
carries base components to NED components.  Base azimuth is clockwise from the forward axis
seen from above (like a compass on the base), base elevation is above the base's plane.

Inclinometer roll vs Euler roll
-------------------------------
A two-axis inclinometer (or an accelerometer read as tilt) gives the angle of each base axis
above the horizontal plane.  For the forward axis that *is* the Euler pitch.  For the lateral
axis it is not the Euler roll: the right axis dips by ``asin(cos(pitch) sin(roll_euler))``, so

    roll_euler = asin(sin(roll_inclinometer) / cos(pitch)).

The two agree when the pitch is zero and differ at second order otherwise: pitch 10 deg with
an inclinometer roll of 10 deg is an Euler roll of 10.156 deg; 20 and 20 give 21.34 deg; an
inclinometer can never read |roll| + |pitch| > 90 deg.  :class:`BaseAttitude` takes the
inclinometer reading by default (``roll_source="inclinometer"``); pass ``"euler"`` for the
roll of an attitude and heading reference system (AHRS) or a GNSS compass.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..errors import ConfigError, OutOfRangeError, one_of, require_finite, require_in_range
from ..units import _out
from .geometry import _ArrayFields, signed_angle_about, wrap_skew_deg

RollSource = Literal["inclinometer", "euler"]
TILT_LIMIT_DEG = 85.0  #: largest base pitch or roll admitted [deg]


@dataclass(frozen=True)
class BaseAttitude:
    """The attitude of the antenna base (scalars, or arrays that broadcast).

    Parameters
    ----------
    heading_deg : float or array_like
        True heading of the base's forward axis, clockwise from true north [deg], within
        -720..720 (wrapped).
    pitch_deg : float or array_like
        Forward end up positive, -85..85 [deg] (inclinometer and Euler pitch are the same).
    roll_deg : float or array_like
        Right side down positive, -85..85 [deg]; an inclinometer reading unless
        ``roll_source="euler"`` (see the module notes for the difference).
    roll_source : {"inclinometer", "euler"}
        What ``roll_deg`` is.

    Examples
    --------
    >>> round(BaseAttitude(0.0, 10.0, 10.0).euler_roll_deg, 3)
    10.156
    """

    heading_deg: float | np.ndarray = 0.0
    pitch_deg: float | np.ndarray = 0.0
    roll_deg: float | np.ndarray = 0.0
    roll_source: RollSource = "inclinometer"

    def __post_init__(self) -> None:
        one_of("roll_source", self.roll_source, ("inclinometer", "euler"))
        # any heading is wrapped by the rotation, but beyond 720 deg it is a typo, and near
        # 1e15 no digit of its wrap survives double precision
        require_in_range("heading_deg", self.heading_deg, -720.0, 720.0, unit="deg")
        lim = TILT_LIMIT_DEG
        p = require_in_range("pitch_deg", self.pitch_deg, -lim, lim, unit="deg")
        r = require_in_range("roll_deg", self.roll_deg, -lim, lim, unit="deg")
        if self.roll_source == "inclinometer":
            bad = np.abs(r) + np.abs(p) > 90.0 + 1e-12
            if np.any(bad):
                pb, rb = np.broadcast_arrays(p, r)
                raise OutOfRangeError(
                    f"roll_deg {float(rb[bad].ravel()[0]):g} with pitch_deg "
                    f"{float(pb[bad].ravel()[0]):g} is not an inclinometer reading "
                    "(|roll| + |pitch| must be at most 90 deg); is it an Euler roll "
                    "(roll_source='euler')?"
                )

    @property
    def euler_roll_deg(self):
        """The Z-Y-X Euler roll [deg] (equal to ``roll_deg`` when ``roll_source="euler"``)."""
        r = np.radians(np.asarray(self.roll_deg, dtype=float))
        if self.roll_source == "euler":
            return _out(np.degrees(r))
        p = np.radians(np.asarray(self.pitch_deg, dtype=float))
        return _out(np.degrees(np.arcsin(np.clip(np.sin(r) / np.cos(p), -1.0, 1.0))))

    @property
    def inclinometer_roll_deg(self):
        """The lateral tilt an inclinometer would read [deg]."""
        if self.roll_source == "inclinometer":
            return _out(np.asarray(self.roll_deg, dtype=float))
        p, r = np.radians(np.asarray(self.pitch_deg, float)), np.radians(self.roll_deg)
        return _out(np.degrees(np.arcsin(np.cos(p) * np.sin(r))))

    def matrix_enu(self) -> np.ndarray:
        """Rotation matrix from base (forward, right, down) components to local east, north, up.

        Returns
        -------
        ndarray, shape (..., 3, 3)
            Its columns are the base's forward, right and down axes in ENU; ``R.T @ v_enu``
            gives a vector's base components.
        """
        psi, th, ph = np.broadcast_arrays(
            np.radians(np.asarray(self.heading_deg, float)),
            np.radians(np.asarray(self.pitch_deg, float)),
            np.radians(np.asarray(self.euler_roll_deg, float)),
        )
        cps, sps, cth, sth, cph, sph = (
            np.cos(psi),
            np.sin(psi),
            np.cos(th),
            np.sin(th),
            np.cos(ph),
            np.sin(ph),
        )
        # Columns of Rz(psi) Ry(theta) Rx(phi) in NED (n, e, d) ...
        fwd = (cps * cth, sps * cth, -sth)
        right = (cps * sth * sph - sps * cph, sps * sth * sph + cps * cph, cth * sph)
        down = (cps * sth * cph + sps * sph, sps * sth * cph - cps * sph, cth * cph)

        # ... re-expressed in ENU: (e, n, u) = (e, n, -d).
        def enu(v):
            return np.stack([v[1], v[0], -v[2]], axis=-1)

        return np.stack([enu(fwd), enu(right), enu(down)], axis=-1)

    def __repr__(self) -> str:
        def f(x):
            return f"{float(x):g}" if np.ndim(x) == 0 else f"array{np.shape(x)}"

        return (
            f"<BaseAttitude heading={f(self.heading_deg)} pitch={f(self.pitch_deg)} "
            f"roll={f(self.roll_deg)} deg ({self.roll_source})>"
        )


@dataclass(frozen=True)
class BaseFrameCommands(_ArrayFields):
    """Commands in the base's own frame.  Floats or arrays of one shape.

    Attributes
    ----------
    azimuth_cmd_deg : azimuth command, clockwise from the base's forward axis, [0, 360) [deg];
        NaN when the target is along the base's vertical
    elevation_cmd_deg : elevation above the base's plane [deg]
    skew_cmd_deg : feed rotation from the antenna's own reference, (-90, 90] [deg], positive
        clockwise seen from behind the dish; NaN where undefined
    skew_correction_deg : ``skew_cmd_deg - skew_deg`` wrapped to (-90, 90] [deg]: what the
        base's tilt adds to the feed rotation
    """

    azimuth_cmd_deg: np.ndarray
    elevation_cmd_deg: np.ndarray
    skew_cmd_deg: np.ndarray
    skew_correction_deg: np.ndarray


def _unit_los_enu(azimuth_deg, elevation_deg) -> np.ndarray:
    az, el = np.broadcast_arrays(np.radians(azimuth_deg), np.radians(elevation_deg))
    return np.stack([np.cos(el) * np.sin(az), np.cos(el) * np.cos(az), np.sin(el)], axis=-1)


def base_frame_commands(
    azimuth_deg, elevation_deg, skew_deg, attitude: BaseAttitude
) -> BaseFrameCommands:
    """Azimuth, elevation and feed rotation commands in a tilted base's frame.

    Vectorised over the look angles and the attitude's fields.

    Parameters
    ----------
    azimuth_deg, elevation_deg : float or array_like
        True azimuth (clockwise from true north) and elevation of the target [deg]
        (:class:`~vsatctl.pointing.LookAngles`).  A NaN azimuth is admitted at the zenith.
    skew_deg : float or array_like
        Polarisation skew in the level frame [deg] (NaN where undefined).
    attitude : BaseAttitude

    Returns
    -------
    BaseFrameCommands
    """
    if not isinstance(attitude, BaseAttitude):
        raise ConfigError(f"attitude must be a BaseAttitude, got {type(attitude).__name__}")
    el = require_in_range("elevation_deg", elevation_deg, -90.0, 90.0, unit="deg")
    az = np.asarray(azimuth_deg, dtype=float)
    sk = np.asarray(skew_deg, dtype=float)
    if np.any(np.isnan(az) & (np.abs(el) < 90.0 - 1e-6)):
        raise OutOfRangeError("azimuth_deg must be a finite number below the zenith, got nan")
    az = np.where(np.isnan(az), 0.0, az)  # at the zenith any azimuth gives the same direction
    k = _unit_los_enu(az, el)
    up = np.broadcast_to([0.0, 0.0, 1.0], k.shape)
    # Rebuild the polarisation direction: the level reference (vertical across the beam)
    # turned right-handedly about the beam by the skew.
    ref = up - np.sum(up * k, axis=-1, keepdims=True) * k
    norm = np.linalg.norm(ref, axis=-1, keepdims=True)
    ref = ref / np.where(norm > 0, norm, 1.0)
    s = np.radians(sk)[..., None]
    pol = np.cos(s) * ref + np.sin(s) * np.cross(k, ref)

    rot = attitude.matrix_enu()
    kb = np.einsum("...ji,...j->...i", rot, k)  # R.T @ k
    polb = np.einsum("...ji,...j->...i", rot, pol)
    upb = np.broadcast_to([0.0, 0.0, -1.0], kb.shape)  # base "up" is -z (down) in the base
    horiz = np.hypot(kb[..., 0], kb[..., 1])
    az_cmd = np.where(
        horiz < 1e-10, np.nan, np.mod(np.degrees(np.arctan2(kb[..., 1], kb[..., 0])), 360.0)
    )
    el_cmd = np.degrees(np.arctan2(-kb[..., 2], horiz))
    skew_cmd = np.asarray(wrap_skew_deg(np.degrees(signed_angle_about(kb, upb, polb))))
    skew_cmd = np.where(np.isnan(np.broadcast_to(sk, skew_cmd.shape)), np.nan, skew_cmd)
    return BaseFrameCommands(
        azimuth_cmd_deg=_out(az_cmd),
        elevation_cmd_deg=_out(el_cmd),
        skew_cmd_deg=_out(skew_cmd),
        skew_correction_deg=_out(np.asarray(wrap_skew_deg(skew_cmd - sk))),
    )


def world_from_base(azimuth_cmd_deg, elevation_cmd_deg, attitude: BaseAttitude):
    """Where an antenna on a tilted base points, for given base-frame commands.

    The inverse of the azimuth and elevation part of :func:`base_frame_commands`.

    Returns
    -------
    (azimuth_deg, elevation_deg) : tuple of float or ndarray
        True azimuth in [0, 360) and elevation [deg] of the beam.
    """
    a = np.radians(require_finite("azimuth_cmd_deg", azimuth_cmd_deg))
    e = np.radians(
        require_in_range("elevation_cmd_deg", elevation_cmd_deg, -90.0, 90.0, unit="deg")
    )
    kb = np.stack(np.broadcast_arrays(np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), -np.sin(e)), -1)
    k = np.einsum("...ij,...j->...i", attitude.matrix_enu(), kb)
    az = np.mod(np.degrees(np.arctan2(k[..., 0], k[..., 1])), 360.0)
    el = np.degrees(np.arctan2(k[..., 2], np.hypot(k[..., 0], k[..., 1])))
    return _out(az), _out(el)
