"""Hardware effects of the elevation axis, each switchable (SPEC 5 "Hardware effects")."""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from typing import Literal

from ..errors import ConfigError, is_number

GravityMode = Literal["off", "constant", "linkage"]


@dataclass(frozen=True)
class HardwareEffects:
    """Which hardware effects the simulator applies (each switchable).

    The defaults reproduce the SF1200 closed loop of SPEC 10: dead zone, coulomb + viscous
    friction, rounding and saturation on; constant gravity off (the dead zone's +30 / -15
    asymmetry *is* the measured gravity effect; both together make the actuator creep).

    Parameters
    ----------
    saturation : bool, optional
        Clip the control input to +/- ``u_max_bits`` (255 PWM bits).  Default True.
    current_limit : bool, optional
        Clip the motor current to +/- ``current_max_a`` of the profile [A].  Default True.
    deadzone : bool, optional
        Stiction with the asymmetric breakaway of the profile (+30 / -15 bits): a stopped
        actuator stays stopped until the net drive leaves that band.  Default True.
    friction : bool, optional
        Coulomb + viscous friction while moving, F = sgn(v)(mu |v| + F_offset) [N] (eq. 3.25).
        With ``deadzone`` off it is also the (symmetric) breakaway force.  Default True.
    gravity : {"off", "constant", "linkage"}, optional
        "off" (default), "constant" (Jeq g_corr downwards, the actuator-only model's
        correction) or "linkage" (the lumped mass resolved through the linkage, eq. 3.18).
    integer_pwm : bool, optional
        Round the control input to integer PWM counts.  Default True.
    integer_bits : bool, optional
        Round the potentiometer reading to integer counts (and clip to the ADC's 0 .. 2^n - 1).
        Default True.
    delay : bool, optional
        Apply each control input one controller period late (computational delay).
        Default False.
    noise : bool, optional
        The potentiometer's noise on the reading: sigma the profile's
        ``[sensor].noise_counts_sigma`` [counts], a pure function of ``noise_seed`` and the
        period (the same run twice reads the same).  Default False.
    noise_seed : int, optional
        The noise's seed (0..2^53; default 0; each Monte-Carlo run gets its own).
    end_stops : bool, optional
        The actuator stops at the mechanical end of its stroke (never past the lock).  Always
        on in the simulator (False is refused); kept so that it shows in reports.
    correction : float, optional
        Feed-forward correction gain on the applied input (0.1..10; default 1; 1.5
        reproduces the thesis's "corrected simulation").
    stall_stop_s : float, optional
        The original firmware's stall stop [s] (0..3600, exclusive of 0): when the position
        has not changed for this long while off target, the control task zeroes the output.
        Default None: off.
    moment_arm : {"lagrange", "thesis-eq-3.18"}, optional
        "lagrange" (every force through dtheta1/dx, plant/lagrange.py) or "thesis-eq-3.18"
        (the thesis's printed arm, singular near 137 deg).  Default None: the profile's
        ``[dynamics].moment_arm``.
    back_drivable : bool, optional
        False: a self-locking screw jack (holds any static external force up to
        ``[dynamics].holding_force_n`` with no drive); True: back-drivable.  Default None: the
        profile's ``[dynamics].back_drivable``.

    Raises
    ------
    ConfigError
        A value out of its range, or ``end_stops=False``.
    """

    saturation: bool = True
    current_limit: bool = True
    deadzone: bool = True
    friction: bool = True
    gravity: GravityMode = "off"
    integer_pwm: bool = True
    integer_bits: bool = True
    delay: bool = False
    noise: bool = False
    noise_seed: int = 0
    end_stops: bool = True
    correction: float = 1.0
    stall_stop_s: float | None = None
    moment_arm: str | None = None
    back_drivable: bool | None = None

    def __post_init__(self):
        if self.gravity not in ("off", "constant", "linkage"):
            raise ConfigError(f"gravity must be off, constant or linkage; got {self.gravity!r}")
        c = self.correction
        if not (is_number(c) and 0.1 <= c <= 10):
            raise ConfigError(f"correction must be within 0.1..10, got {c!r}")
        s = self.stall_stop_s
        if s is not None and not (is_number(s) and 0 < s <= 3600):
            raise ConfigError(f"stall_stop_s must be within 0..3600 s (exclusive of 0), got {s!r}")
        if self.moment_arm not in (None, "lagrange", "thesis-eq-3.18"):
            raise ConfigError(
                f"moment_arm must be lagrange or thesis-eq-3.18; got {self.moment_arm!r}"
            )
        if self.back_drivable not in (None, True, False):
            raise ConfigError(f"back_drivable must be true or false; got {self.back_drivable!r}")
        ns = self.noise_seed
        if not (isinstance(ns, int) and not isinstance(ns, bool) and 0 <= ns < 2**53):
            raise ConfigError(f"noise_seed must be an integer within 0..2^53, got {ns!r}")
        if not self.end_stops:
            raise ConfigError("end_stops cannot be turned off: the actuator never passes its lock")

    @classmethod
    def ideal(cls) -> HardwareEffects:
        """Every effect off: the linear loop (end stops stay, far from any linear move).

        Returns
        -------
        HardwareEffects
        """
        return cls(
            saturation=False,
            current_limit=False,
            deadzone=False,
            friction=False,
            gravity="off",
            integer_pwm=False,
            integer_bits=False,
            delay=False,
        )

    def replace(self, **changes) -> HardwareEffects:
        """A copy with some fields changed (validated again).

        Parameters
        ----------
        **changes
            Field names and their new values (see :class:`HardwareEffects`).

        Returns
        -------
        HardwareEffects
        """
        return replace(self, **changes)

    def to_dict(self) -> dict:
        """JSON-ready: every field.

        Returns
        -------
        dict
        """
        return asdict(self)
