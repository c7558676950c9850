"""Antenna profiles: a validated, immutable description of one antenna's elevation axis.

A profile is a TOML file (the built-in one is ``profiles/sf1200.toml``).  Loading validates
every field (type, sign, range) and the geometry: the linkage must close over the operating
range and that range must stay clear of the mechanical lock (SPEC section 2 and 3).
"""

from __future__ import annotations

import math
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from . import linkage_math as lm
from .errors import ProfileError
from .linkage_math import LinkageGeometry

BUILTIN_PROFILE = "sf1200.toml"

_FROZEN = ConfigDict(frozen=True, extra="forbid", strict=False)

Pos = Field(gt=0, allow_inf_nan=False)
NonNeg = Field(ge=0, allow_inf_nan=False)


class _Section(BaseModel):
    model_config = _FROZEN

    @model_validator(mode="before")
    @classmethod
    def _numbers_are_numbers(cls, data: Any) -> Any:
        """TOML ``true`` and ``"2.4"`` are not numbers: refuse them where a number is due
        (pydantic's lax mode would read ``true`` as 1.0)."""
        if isinstance(data, dict):
            for key, value in data.items():
                f = cls.model_fields.get(key)
                if f is None or f.annotation not in (int, float):
                    continue
                if isinstance(value, bool | str):
                    kind = "an integer" if f.annotation is int else "a number"
                    shown = str(value).lower() if isinstance(value, bool) else repr(value)
                    # "@field: ..." is turned into a dotted name by _format_validation_error
                    raise ValueError(f"@{key}: must be {kind}, got {shown}")
        return data


class Meta(_Section):
    name: str = Field(min_length=1)
    description: str = ""


class Linkage(_Section):
    fixed_link_m: float = Pos
    fixed_link_angle_deg: float = Field(ge=-90, le=90, allow_inf_nan=False)
    crank_m: float = Pos
    actuator_chassis_m: float = Pos
    stroke_max_m: float = Pos
    point_angle_deg: float = Field(ge=-360, le=360, allow_inf_nan=False)
    crank_reflector_angle_deg: float = Field(ge=-180, le=180, allow_inf_nan=False)
    lumped_mass_stroke_m: float = NonNeg
    lock_margin_m: float = Field(gt=0, le=0.05, allow_inf_nan=False)


class Limits(_Section):
    elevation_min_deg: float = Field(ge=-90, le=180, allow_inf_nan=False)
    elevation_max_deg: float = Field(ge=-90, le=180, allow_inf_nan=False)
    u_max_bits: int = Field(gt=0, le=32767)
    current_max_a: float = Pos

    @model_validator(mode="after")
    def _ordered(self) -> Limits:
        if self.elevation_min_deg >= self.elevation_max_deg:
            raise ValueError(
                f"elevation_min_deg ({self.elevation_min_deg:g}) must be below "
                f"elevation_max_deg ({self.elevation_max_deg:g})"
            )
        return self


class Sensor(_Section):
    adc_resolution_bits: int = Field(ge=8, le=24)
    counts_per_in: float = Pos


class Amplifier(_Section):
    gain_v_per_bit: float = Pos


class Actuator(_Section):
    thrust_constant_n_per_a: float = Pos
    armature_resistance_ohm: float = Pos
    model_gain_c: float = Pos
    model_pole_a_per_s: float = Pos
    effective_mass_kg: float = Pos
    effective_damping_n_s_per_m: float = Pos
    gravity_corr_m_s2: float = NonNeg


class Friction(_Section):
    deadzone_up_bits: float = Field(ge=0, allow_inf_nan=False)
    deadzone_down_bits: float = Field(le=0, allow_inf_nan=False)
    viscous_n_s_per_m: float = NonNeg
    coulomb_n: float = NonNeg


class Antenna(_Section):
    mass_kg: float = Pos
    moving_mass_kg: float = Pos
    radius_m: float = Pos
    feedhorn_wd_rad_s: float = Pos
    feedhorn_zeta: float = Field(gt=0, lt=1, allow_inf_nan=False)
    feedhorn_zeta_motion: float = Field(gt=0, lt=1, allow_inf_nan=False)


class Controller(_Section):
    # 0.1 ms .. 1 s: far beyond any MCU loop at the fast end, and a simulation of the default
    # 15 s stays within memory (a 1e-12 s period would ask for petabytes)
    period_s: float = Field(ge=1e-4, le=1, allow_inf_nan=False)
    mcu: str = ""
    clock_hz: float = Pos
    fixed_point_scale: int = Field(gt=0)


class Disturbance(_Section):
    reflector_load_lever_m: float = Field(ge=-5, le=5, allow_inf_nan=False)
    feedhorn_load_lever_m: float = Field(ge=-5, le=5, allow_inf_nan=False)
    wind_drag_coefficient: float = Pos
    wind_area_m2: float = Pos
    air_density_kg_m3: float = Pos


class Azimuth(_Section):
    """Azimuth axis of ``vsatctl serve``.  ASSUMPTION: the source covers the elevation axis
    only; this is an ideal rate- and acceleration-limited servo (a trapezoid on degrees)
    turning within min_deg..max_deg (no wrap through the gap).  Defaults = built-in profile."""

    min_deg: float = Field(default=0.0, ge=-360, le=720, allow_inf_nan=False)
    max_deg: float = Field(default=360.0, ge=-360, le=720, allow_inf_nan=False)
    max_rate_deg_s: float = Field(default=3.0, gt=0, le=360, allow_inf_nan=False)
    accel_deg_s2: float = Field(default=2.0, gt=0, le=3600, allow_inf_nan=False)
    decel_deg_s2: float = Field(default=2.0, gt=0, le=3600, allow_inf_nan=False)

    @model_validator(mode="after")
    def _ordered(self) -> Azimuth:
        if self.min_deg >= self.max_deg:
            raise ValueError(f"min_deg ({self.min_deg:g}) must be below max_deg ({self.max_deg:g})")
        return self


class Park(_Section):
    """Park position of ``vsatctl serve`` (K / \\park); also where the antenna starts.  Must
    lie within the azimuth limits and the operating elevation range (checked by the server)."""

    azimuth_deg: float = Field(default=180.0, ge=-360, le=720, allow_inf_nan=False)
    elevation_deg: float = Field(default=20.0, ge=-90, le=180, allow_inf_nan=False)


class Server(_Section):
    """``vsatctl serve``: the elevation loop it runs (default: the thesis's tuned PI 2.4/5 with
    the 350/350 trapezoid and correction 1.5) and its network limits."""

    controller_kp: float = Field(default=2.4, ge=0, le=1e6, allow_inf_nan=False)
    controller_ki: float = Field(default=5.0, ge=0, le=1e6, allow_inf_nan=False)
    trajectory_vmax_bits_s: float = Field(default=350.0, gt=0, le=1e5, allow_inf_nan=False)
    trajectory_accel_bits_s2: float = Field(default=350.0, gt=0, le=1e5, allow_inf_nan=False)
    trajectory_decel_bits_s2: float = Field(default=350.0, gt=0, le=1e5, allow_inf_nan=False)
    correction: float = Field(default=1.5, ge=0.1, le=10, allow_inf_nan=False)
    plant: str = Field(default="actuator", pattern="^(actuator|linearized|nonlinear|flexible)$")
    max_clients: int = Field(default=32, ge=1, le=1024)
    idle_timeout_s: float = Field(default=300.0, gt=0, le=86400, allow_inf_nan=False)
    rate_limit_per_s: float = Field(default=50.0, gt=0, le=1e6, allow_inf_nan=False)
    rate_burst: int = Field(default=100, ge=1, le=1000000)
    max_pending_bytes: int = Field(default=1024, ge=64, le=65536)
    command_timeout_s: float = Field(default=10.0, gt=0, le=3600, allow_inf_nan=False)


class Profile(_Section):
    """A validated antenna profile.  Immutable; build variants with :meth:`replace`."""

    meta: Meta
    linkage: Linkage
    limits: Limits
    sensor: Sensor
    amplifier: Amplifier
    actuator: Actuator
    friction: Friction
    antenna: Antenna
    controller: Controller
    disturbance: Disturbance
    azimuth: Azimuth = Azimuth()
    park: Park = Park()
    server: Server = Server()

    @model_validator(mode="after")
    def _geometry(self) -> Profile:
        _check_geometry(self)
        return self

    @property
    def name(self) -> str:
        return self.meta.name

    def to_dict(self) -> dict[str, dict[str, Any]]:
        return self.model_dump()

    def replace(self, **sections: dict[str, Any]) -> Profile:
        """Return a new validated profile with some fields changed.

        ``profile.replace(actuator={"model_gain_c": 1.4})`` changes one field of one section.
        """
        data = self.model_dump()
        for section, fields in sections.items():
            if section not in data:
                raise ProfileError(f"unknown profile section {section!r}")
            data[section].update(fields)
        return profile_from_dict(data, source=f"{self.name} (modified)")

    def __repr__(self) -> str:
        lk = self.limits
        return (
            f"<Profile {self.name} elevation {lk.elevation_min_deg:g}..{lk.elevation_max_deg:g} deg"
            f" T={self.controller.period_s:g} s>"
        )


def linkage_geometry(p: Profile) -> LinkageGeometry:
    """The :class:`LinkageGeometry` (radians, metres) of a profile's linkage section."""
    lk = p.linkage
    return LinkageGeometry(
        fixed_link_m=lk.fixed_link_m,
        fixed_link_angle_rad=math.radians(lk.fixed_link_angle_deg),
        crank_m=lk.crank_m,
        actuator_chassis_m=lk.actuator_chassis_m,
        point_angle_rad=math.radians(lk.point_angle_deg),
        crank_reflector_angle_rad=math.radians(lk.crank_reflector_angle_deg),
    )


def _check_geometry(p: Profile) -> None:
    lk, lim = p.linkage, p.limits
    g = linkage_geometry(p)
    lock = g.lock_stroke_m
    if g.min_closing_stroke_m > 0:
        raise ValueError(
            f"linkage.actuator_chassis_m ({lk.actuator_chassis_m:g} m) is shorter than "
            f"|fixed_link_m - crank_m| = {abs(lk.fixed_link_m - lk.crank_m):g} m: "
            "the linkage does not close at zero stroke"
        )
    if lock <= lk.lock_margin_m:
        raise ValueError(
            "linkage: actuator_chassis_m must be shorter than fixed_link_m + crank_m - "
            f"lock_margin_m ({lock + lk.actuator_chassis_m - lk.lock_margin_m:g} m), "
            f"got {lk.actuator_chassis_m:g} m"
        )
    top = min(lk.stroke_max_m, lock - lk.lock_margin_m)
    for key in ("elevation_min_deg", "elevation_max_deg"):
        el = getattr(lim, key)
        s = float(lm.stroke_from_elevation_m(g, math.radians(el)))
        back = math.degrees(float(lm.elevation_from_stroke_rad(g, s)))
        on_branch = abs(((back - el) + 180.0) % 360.0 - 180.0) < 1e-6
        if not (0.0 <= s <= top) or not on_branch:
            raise ValueError(
                f"limits.{key} = {el:g} deg needs stroke {s:.4f} m, outside the usable stroke "
                f"0..{top:.4f} m (stroke_max_m {lk.stroke_max_m:g}, lock at {lock:.4f} m "
                f"less lock_margin_m {lk.lock_margin_m:g})"
            )


def _format_validation_error(err: ValidationError, source: str) -> str:
    first = err.errors()[0]
    loc = ".".join(str(x) for x in first["loc"])
    msg = first["msg"]
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, ") :]
    typ = first["type"]
    if typ == "missing":
        return f"profile {source}: missing field {loc}"
    if typ == "extra_forbidden":
        return f"profile {source}: unknown field {loc} (compare with the built-in profile)"
    value = first.get("input")
    if msg.startswith("@") and ": " in msg:  # a field named by a section's own validator
        field, rest = msg[1:].split(": ", 1)
        return f"profile {source}: {loc}.{field} {rest}"
    shown = "" if isinstance(value, dict) or not loc else f" = {value!r}"
    where = f"{loc}{shown}: " if loc else ""
    return f"profile {source}: {where}{msg}"


def profile_from_dict(data: dict[str, Any], *, source: str = "<dict>") -> Profile:
    """Validate a nested dict (as read from TOML) into a :class:`Profile`."""
    try:
        return Profile.model_validate(data)
    except ValidationError as err:
        raise ProfileError(_format_validation_error(err, source)) from None


def builtin_profile_text() -> str:
    """The text of the built-in SF1200 profile (with its comments)."""
    return resources.files("vsatctl.profiles").joinpath(BUILTIN_PROFILE).read_text("utf-8")


def load_profile(path: str | Path | None = None) -> Profile:
    """Load and validate an antenna profile.

    Parameters
    ----------
    path : str or Path, optional
        A TOML profile file.  ``None`` loads the built-in SF1200 profile.

    Raises
    ------
    ProfileError
        The file is missing, is not valid TOML, or a field is invalid (named by its dotted path).
    """
    if path is None:
        text, source = builtin_profile_text(), "SF1200 (built-in)"
    else:
        from .fileio import read_bounded_text

        source = str(Path(path))
        text = read_bounded_text(path, "profile", error=ProfileError)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ProfileError(f"profile {source}: invalid TOML ({err})") from None
    return profile_from_dict(data, source=source)
