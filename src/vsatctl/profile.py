"""Antenna profiles: a validated, immutable description of one antenna's elevation axis.

A profile is a TOML file (the built-in one is ``profiles/sf1200.toml``).  Loading validates
every field (type, sign, range) and the geometry: the linkage must close over the operating
range and that range must stay clear of the mechanical lock (SPEC section 2 and 3).
"""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path
from typing import Any, ClassVar, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from . import linkage_math as lm
from . import profile_rules as rules
from .errors import ProfileError
from .linkage_math import LinkageGeometry
from .profile_rules import BUILTIN_PROFILE, format_validation_error

_FROZEN = ConfigDict(frozen=True, extra="forbid", strict=False)

Pos = Field(gt=0, allow_inf_nan=False)
NonNeg = Field(ge=0, allow_inf_nan=False)


class _Section(BaseModel):
    model_config = _FROZEN
    #: (low field, high field, strict) triples: low must be below high (strict) or not above it
    _order: ClassVar[tuple[tuple[str, str, bool], ...]] = ()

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

    @model_validator(mode="after")
    def _ordered(self) -> _Section:
        for lo_key, hi_key, strict in self._order:
            lo, hi = getattr(self, lo_key), getattr(self, hi_key)
            if lo >= hi if strict else lo > hi:
                rel = "must be below" if strict else "must not exceed"
                raise ValueError(f"{lo_key} ({lo:g}) {rel} {hi_key} ({hi:g})")
        return self


class Meta(_Section):
    name: str = Field(min_length=1)  # plain text: it reaches the C, the Makefile, the daemon
    description: str = ""

    _name = field_validator("name")(rules.check_name)
    _description = field_validator("description")(rules.check_description)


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
    winding_temp_rise_max_c: float = Field(default=60.0, gt=0, le=500, allow_inf_nan=False)

    _order = (("elevation_min_deg", "elevation_max_deg", True),)


class Sensor(_Section):
    adc_resolution_bits: int = Field(ge=8, le=24)
    counts_per_in: float = Pos
    noise_counts_sigma: float = Field(0.5, ge=0, le=100, allow_inf_nan=False)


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
    # the winding's first-order I^2 R heating (assumptions: the profile's comments)
    winding_thermal_resistance_c_per_w: float = Field(2.0, gt=0, le=1e3, allow_inf_nan=False)
    winding_thermal_time_constant_s: float = Field(600.0, gt=0, le=1e6, allow_inf_nan=False)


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
    mcu: str = "ATmega64"  # an avr-gcc -mmcu name (profile_rules.AVR_MCUS)
    clock_hz: float = Pos
    fixed_point_scale: int = Field(gt=0)

    _mcu = field_validator("mcu")(rules.check_mcu)


class Disturbance(_Section):
    reflector_load_lever_m: float = Field(ge=-5, le=5, allow_inf_nan=False)
    feedhorn_load_lever_m: float = Field(ge=-5, le=5, allow_inf_nan=False)
    wind_drag_coefficient: float = Pos
    wind_area_m2: float = Pos
    air_density_kg_m3: float = Pos
    # issue 13: wind as a torque about the elevation axis (see plant/wind.py)
    wind_lever_m: float = Field(default=0.14, ge=-5, le=5, allow_inf_nan=False)
    wind_model: Literal["physical", "thesis-4.13"] = "physical"


class Dynamics(_Section):
    """Rigid-body dynamics of the elevation axis (plant/lagrange.py, plant/friction.py).

    ``moment_arm``: "lagrange" (the virtual-work arm dtheta1/dx = 1/(L1 sin(theta1 - thetaA)),
    SPEC 5.3) or "thesis-eq-3.18" (the thesis's printed arm L1 cos(theta_a + theta_b), singular
    near 137 deg; kept to reproduce its figures).  ``deadzone_position_bits``: where the dead
    zone of [friction] was measured (P-control stall test); friction there = dead zone minus
    gravity.  ``back_drivable`` false: a self-locking screw jack that holds any static load up
    to ``holding_force_n`` with no drive."""

    moment_arm: Literal["lagrange", "thesis-eq-3.18"] = "lagrange"
    deadzone_position_bits: float = Field(default=2100.0, ge=0, allow_inf_nan=False)
    back_drivable: bool = False
    holding_force_n: float = Field(default=5560.0, gt=0, le=1e6, allow_inf_nan=False)


#: the thesis's tuned loop (SPEC 10, thesis 4.3) as ``[loop]`` keys (PI 2.4/5, trapezoid 350)
THESIS_LOOP: dict[str, Any] = {
    "controller": "pi", "kp": 2.4, "ki": 5.0, "feedforward": 0.0, "anti_windup": None,
    "trajectory": "trapezoid", "vmax_bits_s": 350.0, "accel_bits_s2": 350.0,
    "jerk_bits_s3": None, "vmax_down_bits_s": None, "governor_bits": None,
    "governor_decel_bits_s2": None, "speed_margin": None, "shaper": None, "shaper_zeta": None,
    "shaper_freq_hz": None,
}  # fmt: skip


class Loop(_Section):
    """The default closed loop of every command (simulate, montecarlo, point --simulate, serve,
    tune, report, firmware), as plain data: :func:`vsatctl.loop.resolve_loop` makes the one
    :class:`~vsatctl.loop.ResolvedLoop` of it (and names a key that does not make a loop).

    Field names are those of :class:`~vsatctl.control.pid.ControllerSpec` (``controller`` is its
    ``kind``), :class:`~vsatctl.control.trajectory.TrajectorySpec` (``trajectory`` "trapezoid",
    "scurve" or "none"), the plant model (``plant``) and
    :class:`~vsatctl.plant.effects.HardwareEffects`.  Unset gains take the kind's thesis values.
    Built-in: the beyond-PI loop (PI 16/10 + feed-forward, conditional integration, S-curve
    with its governor, MZV shaper; :data:`THESIS_LOOP` is the thesis's)."""

    controller: Literal["p", "lead", "pi", "pid", "pi-notch", "pid-lpf", "notch"] = "pi"
    kp: float | None = Field(default=None, allow_inf_nan=False)
    ki: float | None = Field(default=None, allow_inf_nan=False)
    kd: float | None = Field(default=None, allow_inf_nan=False)
    acc_limit: float | None = Field(default=None, allow_inf_nan=False)
    lead: tuple[float, float, float] | None = None  # K, z, p
    notch: tuple[float, float] | None = None  # wn [rad/s], zeta
    notch_poles: tuple[float, float] | None = None  # n1, n2 [rad/s]
    lpf: tuple[float, float] | None = None  # wc [rad/s], zeta
    method: Literal["backward_euler", "forward_euler", "tustin", "zoh", "foh"] = "backward_euler"
    fixed_point: bool = False
    # issue 14: feed-forward gain (0: off), anti-windup (None: clamp-sum with acc_limit, else
    # none), back-calculation Kt [1/s]; S-curve jerk and down speed; input shaper (None: off;
    # its mode None: the profile's feedhorn)
    feedforward: float = Field(default=0.0, allow_inf_nan=False)
    anti_windup: Literal["none", "clamp-sum", "conditional", "back-calculation"] | None = None
    kt: float | None = Field(default=None, allow_inf_nan=False)
    jerk_bits_s3: float | None = Field(default=None, allow_inf_nan=False)
    vmax_down_bits_s: float | None = Field(default=None, allow_inf_nan=False)
    governor_bits: float | None = Field(default=None, allow_inf_nan=False)
    governor_decel_bits_s2: float | None = Field(default=None, allow_inf_nan=False)
    speed_margin: float | None = Field(default=None, allow_inf_nan=False)
    shaper: Literal["zv", "zvd", "mzv", "ei", "2hump-ei"] | None = None
    shaper_freq_hz: float | None = Field(default=None, allow_inf_nan=False)
    shaper_zeta: float | None = Field(default=None, allow_inf_nan=False)
    trajectory: Literal["trapezoid", "scurve", "none"] = "trapezoid"
    vmax_bits_s: float = Field(default=350.0, allow_inf_nan=False)
    accel_bits_s2: float = Field(default=350.0, allow_inf_nan=False)
    decel_bits_s2: float | None = Field(default=None, allow_inf_nan=False)
    stop_rule: Literal["exact", "thesis"] = "exact"
    plant: Literal["actuator", "linearized", "nonlinear", "flexible"] = "actuator"
    saturation: bool = True
    current_limit: bool = True
    deadzone: bool = True
    friction: bool = True
    gravity: Literal["off", "constant", "linkage"] = "linkage"
    integer_pwm: bool = True
    integer_bits: bool = True
    delay: bool = False
    noise: bool = False
    end_stops: bool = True
    correction: float = Field(default=1.5, allow_inf_nan=False)
    stall_stop_s: float | None = Field(default=None, allow_inf_nan=False)
    #: the absolute settling band of every command's metrics (settling_abs_s) [deg]
    band_deg: float = Field(default=0.1, gt=0, le=10, allow_inf_nan=False)


class Azimuth(_Section):
    """Azimuth axis of ``vsatctl serve``.  ASSUMPTION: the source covers the elevation axis
    only; this is an ideal rate- and acceleration-limited servo (a trapezoid on degrees)
    turning within min_deg..max_deg (no wrap through the gap).  Defaults = built-in profile."""

    min_deg: float = Field(default=0.0, ge=-360, le=720, allow_inf_nan=False)
    max_deg: float = Field(default=360.0, ge=-360, le=720, allow_inf_nan=False)
    max_rate_deg_s: float = Field(default=3.0, gt=0, le=360, allow_inf_nan=False)
    accel_deg_s2: float = Field(default=2.0, gt=0, le=3600, allow_inf_nan=False)
    decel_deg_s2: float = Field(default=2.0, gt=0, le=3600, allow_inf_nan=False)

    _order = (("min_deg", "max_deg", True),)


class Park(_Section):
    """Park position of ``vsatctl serve`` (K / \\park); also where the antenna starts.  Must
    lie within the azimuth limits and the operating elevation range (checked by the server)."""

    azimuth_deg: float = Field(default=180.0, ge=-360, le=720, allow_inf_nan=False)
    elevation_deg: float = Field(default=20.0, ge=-90, le=180, allow_inf_nan=False)


#: [server] keys of the first release whose loop is now the profile's [loop] (refused with
#: the key to set instead: a daemon that silently ignored them would run another loop)
_SERVER_MOVED = {
    "controller_kp": "[loop] kp", "controller_ki": "[loop] ki",
    "correction": "[loop] correction", "plant": "[loop] plant",
}  # fmt: skip


#: [firmware] keys that duplicated a [loop] key (issue 28: one resolved loop, so the firmware
#: cannot run another stop rule or stall stop than the simulator)
_FIRMWARE_MOVED = {
    "trajectory_stop_rule": "[loop] stop_rule", "stall_stop_s": "[loop] stall_stop_s",
}  # fmt: skip


def _refuse_moved(data: Any, moved: dict[str, str], why: str) -> Any:
    """Refuse the keys of ``moved`` (key -> the [loop] key to set instead)."""
    if isinstance(data, dict):
        for key, where in moved.items():
            if key in data:
                raise ValueError(
                    f"@{key}: is no longer read: {why} like every command; set {where} instead"
                )
    return data


class _MovedToLoop(_Section):
    """A section some of whose keys moved to ``[loop]`` (issue 28): ``_moved`` (key -> the
    [loop] key to set instead) are refused, saying what ``_runs``."""

    _moved: ClassVar[dict[str, str]] = {}
    _runs: ClassVar[str] = ""

    @model_validator(mode="before")
    @classmethod
    def _moved_to_loop(cls, data: Any) -> Any:
        return _refuse_moved(data, cls._moved, cls._runs)


class Server(_MovedToLoop):
    """``vsatctl serve``: its network limits, and the trajectory its stops use when the
    profile's ``[loop]`` has none (the loop it runs is ``[loop]``, as every command's)."""

    trajectory_vmax_bits_s: float = Field(default=350.0, gt=0, le=1e5, allow_inf_nan=False)
    trajectory_accel_bits_s2: float = Field(default=350.0, gt=0, le=1e5, allow_inf_nan=False)
    trajectory_decel_bits_s2: float = Field(default=350.0, gt=0, le=1e5, allow_inf_nan=False)
    max_clients: int = Field(default=32, ge=1, le=1024)
    idle_timeout_s: float = Field(default=300.0, gt=0, le=86400, allow_inf_nan=False)
    rate_limit_per_s: float = Field(default=50.0, gt=0, le=1e6, allow_inf_nan=False)
    rate_burst: int = Field(default=100, ge=1, le=1000000)
    max_pending_bytes: int = Field(default=1024, ge=64, le=65536)
    command_timeout_s: float = Field(default=10.0, gt=0, le=3600, allow_inf_nan=False)

    _moved: ClassVar[dict[str, str]] = _SERVER_MOVED
    _runs: ClassVar[str] = "`vsatctl serve` runs the profile's [loop]"


class Firmware(_MovedToLoop):
    """``vsatctl firmware``: the generated ATmega64 controller.  ASSUMPTION (the source does
    not say how the 13-bit potentiometer reaches the MCU): an external 13-bit SPI ADC read by
    the ATmega64's SPI master, one 16-bit frame per period, MSB first, 13-bit count."""

    sensor_interface: str = Field(default="spi-adc", pattern="^spi-adc$")
    sensor_spi_clock_hz: float = Field(default=1e6, gt=0, le=8e6, allow_inf_nan=False)
    flash_budget_bytes: int = Field(default=32768, gt=0, le=65536)
    ram_budget_bytes: int = Field(default=2048, gt=0, le=4096)
    cpu_budget_pct: float = Field(default=10.0, gt=0, le=100, allow_inf_nan=False)
    # fault handling (vsat_faults.c): the bounds that are judgements, not derived quantities
    following_error_max_bits: float = Field(default=400.0, gt=0, le=8192, allow_inf_nan=False)
    open_loop_timeout_s: float = Field(default=10.0, gt=0, le=600, allow_inf_nan=False)
    service_timeout_s: float = Field(default=120.0, gt=0, le=3600, allow_inf_nan=False)

    _moved: ClassVar[dict[str, str]] = _FIRMWARE_MOVED
    _runs: ClassVar[str] = "the firmware runs the profile's [loop]"


class Specs(_Section):
    """Pointing specs in physical units (``vsatctl tune``, :mod:`vsatctl.design.specs`) and the
    beam model that turns a pointing error into dB of loss.  ASSUMPTION: the source gives the
    dish diameter (1.2 m) but no frequencies; the Tx/Rx bands are typical Ku-band VSAT ones
    (Tx 14.0-14.5 GHz, Rx 10.7-12.75 GHz).  Defaults = built-in profile."""

    dish_diameter_m: float = Field(default=1.2, gt=0, le=100, allow_inf_nan=False)
    tx_freq_low_ghz: float = Field(default=14.0, gt=0, le=300, allow_inf_nan=False)
    tx_freq_high_ghz: float = Field(default=14.5, gt=0, le=300, allow_inf_nan=False)
    rx_freq_low_ghz: float = Field(default=10.7, gt=0, le=300, allow_inf_nan=False)
    rx_freq_high_ghz: float = Field(default=12.75, gt=0, le=300, allow_inf_nan=False)
    beamwidth_factor_deg: float = Field(default=70.0, gt=0, le=200, allow_inf_nan=False)
    loss_coefficient_db: float = Field(default=12.0, gt=0, le=100, allow_inf_nan=False)
    final_error_max_deg: float = Field(default=0.1, gt=0, le=90, allow_inf_nan=False)
    overshoot_max_deg: float = Field(default=0.2, gt=0, le=90, allow_inf_nan=False)
    transmit_error_deg: float = Field(default=0.2, gt=0, le=90, allow_inf_nan=False)
    transmit_inhibit_deg: float = Field(default=0.5, gt=0, le=90, allow_inf_nan=False)
    settling_band_deg: float = Field(default=0.05, gt=0, le=90, allow_inf_nan=False)
    windup_u_bits: float = Field(default=255.0, gt=0, le=1e6, allow_inf_nan=False)

    _order = (
        ("tx_freq_low_ghz", "tx_freq_high_ghz", False),
        ("rx_freq_low_ghz", "rx_freq_high_ghz", False),
        ("transmit_error_deg", "transmit_inhibit_deg", False),
    )


class Profile(_Section):
    """A validated antenna profile (a TOML file, one table per section).  Immutable; build
    variants with :meth:`replace`.  Load one with :func:`load_profile`.

    Every section is validated field by field (ranges in the section classes) and the whole
    profile for its geometry (the linkage closes over the operating range, short of the lock)
    and its dead zone.

    Parameters
    ----------
    meta : Meta
        ``name`` and ``description``.
    linkage : Linkage
        The elevation linkage's lengths [m] and angles [deg], stroke range and lock margin [m].
    limits : Limits
        Operating elevation range [deg], drive saturation ``u_max_bits`` [bits], current limit
        [A].
    sensor : Sensor
        Potentiometer: ADC resolution [bits of the ADC word] and counts per inch of stroke.
    amplifier : Amplifier
        Drive gain [V per PWM bit].
    actuator : Actuator
        Thrust constant [N/A], armature resistance [ohm], the identified model gain c and pole
        a [1/s], effective mass [kg] and damping [N s/m], gravity correction [m/s^2].
    friction : Friction
        Dead zone up/down [PWM bits], viscous [N s/m] and coulomb [N] friction.
    antenna : Antenna
        Masses [kg], radius [m], feedhorn mode (frequency [rad/s], damping).
    controller : Controller
        The controller period T [s] (1e-4..1), the MCU and its clock [Hz], the firmware's
        fixed-point scale.
    disturbance : Disturbance
        Load lever arms [m] and the wind's drag coefficient and area.
    azimuth : Azimuth, optional
        The azimuth servo of ``vsatctl serve`` (default: the built-in profile's).
    park : Park, optional
        The park position of ``vsatctl serve``.
    server : Server, optional
        ``vsatctl serve``'s network limits and stop trajectory.
    dynamics : Dynamics, optional
        Rigid-body dynamics options (moment arm, back-drivability, holding force [N]).
    loop : Loop, optional
        The default closed loop of every command (controller, trajectory, shaper, plant,
        effects, settling band [deg]).
    firmware : Firmware, optional
        ``vsatctl firmware``'s generated ATmega64 controller.
    specs : Specs, optional
        Pointing specs [deg] and the beam model.

    Raises
    ------
    ProfileError
        A field is missing or invalid (named by its dotted path), or the geometry does not
        close.
    """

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
    dynamics: Dynamics = Field(default_factory=Dynamics)
    loop: Loop = Field(default_factory=Loop)
    firmware: Firmware = Firmware()
    specs: Specs = Specs()

    @model_validator(mode="after")
    def _geometry(self) -> Profile:
        _check_geometry(self)
        _check_deadzone_position(self)
        return self

    @property
    def name(self) -> str:
        """The profile's name (``meta.name``), e.g. ``SF1200``."""
        return self.meta.name

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """Sections of fields; unset optional fields (None) are left out, as in TOML.

        Returns
        -------
        dict of str to dict
        """
        return self.model_dump(exclude_none=True)

    def replace(self, **sections: dict[str, Any]) -> Profile:
        """Return a new validated profile with some fields changed.

        ``profile.replace(actuator={"model_gain_c": 1.4})`` changes one field of one section.

        Parameters
        ----------
        **sections : dict
            Section name -> the fields to change in it (the other fields keep their values).

        Returns
        -------
        Profile

        Raises
        ------
        ProfileError
            An unknown section, or a changed field that is invalid.
        """
        data = self.model_dump(exclude_none=True)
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


def _check_deadzone_position(p: Profile) -> None:
    """The dead zone's measurement position must be a reading inside the operating range."""
    pos = p.dynamics.deadzone_position_bits
    bpm = p.sensor.counts_per_in * 100.0 / 2.54  # Kin Kpot (units.py imports this module)
    g = linkage_geometry(p)
    lo, hi = (
        float(lm.stroke_from_elevation_m(g, math.radians(e))) * bpm
        for e in (p.limits.elevation_min_deg, p.limits.elevation_max_deg)
    )
    if not lo <= pos <= hi:
        raise ValueError(
            f"dynamics.deadzone_position_bits = {pos:g} must lie in the operating range "
            f"{lo:.1f}..{hi:.1f} BITS"
        )


def profile_from_dict(data: dict[str, Any], *, source: str = "<dict>") -> Profile:
    """Validate a nested dict (as read from TOML) into a :class:`Profile`."""
    try:
        return Profile.model_validate(data)
    except ValidationError as err:
        raise ProfileError(format_validation_error(err, source)) from None


def builtin_profile_text() -> str:
    """The text of the built-in SF1200 profile (with its comments)."""
    return resources.files("vsatctl.profiles").joinpath(BUILTIN_PROFILE).read_text("utf-8")


def load_profile(path: str | Path | None = None) -> Profile:
    """Load and validate an antenna profile.

    Parameters
    ----------
    path : str or Path, optional
        A TOML profile file.  ``None`` loads the built-in SF1200 profile.

    Returns
    -------
    Profile

    Raises
    ------
    ProfileError
        The file is missing, is not valid TOML, leaves out a section or field of the built-in
        profile (:func:`profile_from_toml`), or a field is invalid (named by its dotted path).
    """
    if path is None:
        text, source = builtin_profile_text(), "SF1200 (built-in)"
    else:
        from .fileio import read_bounded_text

        source = str(Path(path))
        text = read_bounded_text(path, "profile", error=ProfileError)
    if path is None:
        return profile_from_dict(rules.loads_profile_toml(text, source), source=source)
    return profile_from_toml(text, source=source)


def profile_from_toml(text: str, *, source: str = "<text>") -> Profile:
    """Validate the text of a profile file, as :func:`load_profile` does a file: it states
    every section and field of the built-in profile (or names those taking their defaults in
    ``defaults = [...]``) and ends with a line break (:mod:`vsatctl.profile_rules`)."""
    data = rules.check_stated(text, rules.loads_profile_toml(text, source), source)
    return profile_from_dict(data, source=source)
