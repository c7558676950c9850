"""The rotctld face of a :class:`~.positioner.Positioner`: what ``vsatctl serve`` answers.

:class:`PositionerBackend` is the :class:`~vsatctl.server.rotctld.RotatorBackend` the protocol
drives: it passes commands to the positioner, turns its refusals into Hamlib codes
(``-RIG_EINVAL``) and formats ``dump_caps`` in rotctld's layout with the positioner's limits.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from ..errors import ConfigError, OutOfRangeError
from . import rotctld as proto

if TYPE_CHECKING:
    from .positioner import Positioner


def _hamlib_code(command: Callable[[], object], refused=(OutOfRangeError, ConfigError)) -> int:
    """Run ``command``: RIG_OK, or -RIG_EINVAL when the positioner refuses it."""
    try:
        command()
    except refused:
        return -proto.RIG_EINVAL
    return proto.RIG_OK


class PositionerBackend:
    """The :class:`~vsatctl.server.rotctld.RotatorBackend` of a :class:`Positioner`.

    Maps refusals to Hamlib codes (-RIG_EINVAL).
    """

    rotator_model = 1  # clients ignore it (netrotctl reads and drops line 2 of dump_state)

    def __init__(self, positioner: Positioner):
        self.pos = positioner
        self.min_az, self.max_az, self.min_el, self.max_el = positioner.limits_deg
        p = positioner.profile
        # one line under 64 characters: netrotctl reads get_info into a 64-byte buffer
        self.info = f"vsatctl {p.name} digital twin (simulated el, assumed az)"[:63]

    def get_position(self) -> tuple[float, float]:
        return self.pos.azimuth_deg, self.pos.elevation_deg

    def set_position(self, az: float, el: float) -> int:
        return _hamlib_code(lambda: self.pos.set_position(az, el))

    def stop(self) -> int:
        self.pos.stop()
        return proto.RIG_OK

    def park(self) -> int:
        self.pos.park()
        return proto.RIG_OK

    def reset(self, reset: int) -> int:
        # A simulated positioner has nothing to re-initialise: reset stops both axes.
        self.pos.stop()
        return proto.RIG_OK

    def move(self, direction: int, speed: int) -> int:
        return _hamlib_code(lambda: self.pos.move(direction, speed))

    def get_status(self) -> int:
        return self.pos.status_flags()

    def get_speed(self) -> int:
        return self.pos.speed_pct

    def set_speed(self, speed: int) -> int:
        return _hamlib_code(lambda: self.pos.set_speed(speed), refused=ConfigError)

    def caps_text(self) -> str:
        """dump_caps in rotctld's layout, with this positioner's values."""
        from .. import __version__

        p = self.pos.profile
        flags = (
            "MOVING MOVING_AZ MOVING_LEFT MOVING_RIGHT MOVING_EL MOVING_UP MOVING_DOWN "
            "LIMIT_UP LIMIT_DOWN LIMIT_LEFT LIMIT_RIGHT"
        )
        yn = {
            "Has priv data:\t\t": "N",
            "Has Init:\t\t": "Y",
            "Has Cleanup:\t\t": "Y",
            "Has Open:\t\t": "Y",
            "Has Close:\t\t": "Y",
            "Can set Conf:\t\t": "N",
            "Can get Conf:\t\t": "N",
            "Can set Position:\t": "Y",
            "Can get Position:\t": "Y",
            "Can Stop:\t\t": "Y",
            "Can Park:\t\t": "Y",
            "Can Reset:\t\t": "Y",
            "Can Move:\t\t": "Y",
            "Can get Info:\t\t": "Y",
            "Can get Status:\t\t": "Y",
            "Can set Func:\t": "N",
            "Can get Func:\t": "N",
            "Can set Level:\t": "Y",
            "Can get Level:\t": "Y",
            "Can set Param:\t": "N",
            "Can get Param:\t": "N",
        }
        lines = [
            f"Caps dump for model:\t{self.rotator_model}",
            f"Model name:\t\t{p.name} (simulated)",
            "Mfg name:\t\tvsatctl",
            f"Backend version:\t{__version__}",
            "Backend copyright:\tMIT",
            "Backend status:\t\tAlpha",
            "Rot type:\t\tAz-El",
            "Port type:\t\tNetwork link",
            "Write delay:\t\t0mS, timeout 0mS, 0 retries",
            "Post Write delay:\t0mS",
            f"Status flags: {flags} ",
            "Get functions: ",
            "Set functions: ",
            "Extra functions:",
            "Get level: SPEED(1..100/1) ",
            "Set level: SPEED(1..100/1) ",
            "Extra levels:",
            "Get parameters: ",
            "Set parameters: ",
            "Extra parameters:",
            f"Min Azimuth:\t\t{self.min_az:.2f}",
            f"Max Azimuth:\t\t{self.max_az:.2f}",
            f"Min Elevation:\t\t{self.min_el:.2f}",
            f"Max Elevation:\t\t{self.max_el:.2f}",
            *(k + v for k, v in yn.items()),
            "",
            "Overall backend warnings: 0",
        ]
        return "\n".join(lines) + "\n"
