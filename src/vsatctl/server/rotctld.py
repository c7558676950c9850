"""The rotctld wire protocol of Hamlib 4.5, without I/O: running commands, formatting replies.

This is the protocol that ``rotctl -m 2`` (the NET rotctl backend) and Gpredict speak to a
rotator daemon, reproduced from Hamlib 4.5.4's ``rotctld`` as observed on the wire
(``../shared/reference/rotctld-protocol.md``) and checked against the real ``rotctld -m 1`` in
the tests.  :class:`RotctldParser` turns the byte stream of one connection into commands the
way ``rotctl_parse()`` reads it, and :func:`execute` runs one command against a
:class:`RotatorBackend` and returns the exact reply bytes (one reply = one write).

How rotctld reads its input (and so this parser):

* It reads a byte stream, not lines.  ``\\n`` and ``\\r`` before a command are skipped (an
  empty line gets no reply).  One character is the command; ``+`` in front asks for the
  extended response with ``\\n`` as separator, any other punctuation character except
  ``\\``, ``_`` and ``#`` for the extended response with that character as separator.
  ``\\name`` is a long (case-sensitive) command name, ``#`` starts a comment to the end of
  the line, ``q``/``Q`` close the connection without a reply.
* Arguments are whitespace-delimited tokens that may span lines (``P 10\\n20\\n`` is one
  set_pos); ``w`` (send_cmd) takes the rest of the line.  Whatever follows a command's
  arguments is parsed as more commands (``p p`` gives two replies).
* **An unknown command gets no reply at all** (rotctld only prints ``Command 'Z' not
  found!`` on its own stderr) and the connection stays open.  This module does the same.

Replies: values one per line (``%.2f`` for get_pos), ``RPRT 0`` after set commands, and
``RPRT -N`` (N from Hamlib's ``rig_errcode_e``) alone when a command fails.  In extended mode
every reply starts with ``name: args`` and ends with ``RPRT N``.

Where vsatctl is stricter than Hamlib (for safety; each is a case where rotctld itself has
undefined or dangerous behaviour): NaN and infinite numbers are refused with ``RPRT -1``
(Hamlib passes a NaN set_pos to the backend); numeric arguments longer than
:data:`MAX_NUMBER_CHARS` characters and integers outside the C ``int`` range are refused
(Hamlib overflows or wraps them); any argument longer than rotctld's 127-character buffer is
refused (rotctld overflows its stack buffer); ``set_conf`` is refused (rotctld would let a
client change the limits); ``\\pause`` is capped and only delays its own connection.

The protocol is three modules: :mod:`.rotctld_table` (constants, error codes, the command
table), :mod:`.rotctld_parser` (the byte-stream parser and the sscanf-style number scanning)
and this one (:func:`execute`, the command routines, ``dump_state``).  Every name of the first
two stays importable from here, as before.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

from . import locator as loc

# Used here, and re-exported: rotctld.NAME keeps working for every table and parser name.
from .rotctld_parser import (  # noqa: F401
    INT_MAX,
    INT_MIN,
    ArgumentError,
    Blank,
    Command,
    End,
    Event,
    Quit,
    RotctldParser,
    Unknown,
    Usage,
    scan_double,
    scan_float,
    scan_int,
    to_float32,
)
from .rotctld_table import (  # noqa: F401
    ARG_IN,
    ARG_IN1,
    ARG_IN2,
    ARG_IN3,
    ARG_IN4,
    ARG_IN_LINE,
    ARG_NONE,
    ARG_OUT,
    ARG_OUT1,
    ARG_OUT2,
    ARG_OUT3,
    ARG_OUT4,
    BY_CODE,
    BY_NAME,
    COMMANDS,
    DEFAULT_PORT,
    MAX_NUMBER_CHARS,
    MAXARGSZ,
    MAXNAMSIZ,
    MOVE_NAMES,
    PROTOCOL_VERSION,
    RIG_ECONF,
    RIG_EINVAL,
    RIG_EIO,
    RIG_ENAVAIL,
    RIG_ENIMPL,
    RIG_EPROTO,
    RIG_OK,
    ROT_MOVE_CCW,
    ROT_MOVE_CW,
    ROT_MOVE_DOWN,
    ROT_MOVE_LEFT,
    ROT_MOVE_RIGHT,
    ROT_MOVE_UP,
    ROT_SPEED_NOCHANGE,
    SEND_CMD_LINE,
    STATUS,
    STATUS_FLAGS,
    CommandEntry,
    format_status,
    usage_text,
)


# --- the backend the protocol drives --------------------------------------------------------
class RotatorBackend(Protocol):
    """What a rotator must offer rotctld (the positioner implements it).

    Commands return 0 or a negative Hamlib error code (``-RIG_EINVAL`` ...).
    """

    min_az: float
    max_az: float
    min_el: float
    max_el: float
    rotator_model: int
    info: str

    def get_position(self) -> tuple[float, float]: ...
    def set_position(self, az: float, el: float) -> int: ...
    def stop(self) -> int: ...
    def park(self) -> int: ...
    def reset(self, reset: int) -> int: ...
    def move(self, direction: int, speed: int) -> int: ...
    def get_status(self) -> int: ...
    def get_speed(self) -> int: ...
    def set_speed(self, speed: int) -> int: ...
    def caps_text(self) -> str: ...


@dataclass(frozen=True)
class Reply:
    """The bytes of one reply (written in one piece), after an optional delay (pause)."""

    data: bytes
    delay_s: float = 0.0
    code: int = 0  # the command's Hamlib result (0 or -RIG_E...)


@dataclass(frozen=True)
class Options:
    """Server-side limits that shape some replies."""

    max_pause_s: float = 10.0


@dataclass
class _Out:
    sep: str
    extended: bool
    parts: list[str] = field(default_factory=list)

    def value(self, label: str, text: str) -> None:
        self.parts.append((f"{label}: " if self.extended else "") + text + self.sep)


def execute(cmd: Command | Usage, rot: RotatorBackend, options: Options | None = None) -> Reply:
    """Run one command and return its reply exactly as rotctld 4.5 formats it."""
    if isinstance(cmd, Usage):
        return Reply(usage_text().encode("latin-1"))
    options = options or Options()
    entry = cmd.entry
    head = ""
    if cmd.extended:
        args = "".join(f" {a[:MAXARGSZ]}" for a in cmd.args if a is not None)
        head = f"{entry.name}:{args}{cmd.separator}"
    out = _Out(cmd.separator, cmd.extended)
    delay = 0.0
    try:
        if any(a is not None and len(a) > MAXARGSZ for a in cmd.args):
            raise ArgumentError("argument longer than rotctld's 127-character buffer")
        routine = _ROUTINES[entry.name]
        result = routine(cmd, rot, out, options)
        if isinstance(result, tuple):
            code, delay = result
        else:
            code = result
    except ArgumentError:
        code = -RIG_EINVAL
    except loc.LocatorError:
        code = -RIG_EINVAL
    tail = ""
    if code != RIG_OK:
        tail = f"RPRT {code}\n"
    elif not (entry.flags & ARG_OUT) and not cmd.extended:
        tail = "RPRT 0\n"
    elif cmd.extended:
        tail = "RPRT 0\n"
    # routines only print once they have succeeded, so a failure is its RPRT line alone
    body = "".join(out.parts)
    return Reply((head + body + tail).encode("latin-1"), delay, code)


def check_limits(az: float, el: float, rot: RotatorBackend) -> bool:
    """rot_set_position()'s inclusive range check, in C float as Hamlib compares."""
    f = to_float32
    return f(rot.min_az) <= az <= f(rot.max_az) and f(rot.min_el) <= el <= f(rot.max_el)


def _set_pos(cmd, rot, out, opt):
    # Hamlib: "Fixing args with an invalid decimal separator" -- the first comma of each
    # argument becomes a point (Gpredict in a comma locale sends "P 200,00 35,50").
    az = scan_float(cmd.arg(0).replace(",", ".", 1))
    el = scan_float(cmd.arg(1).replace(",", ".", 1))
    if not check_limits(az, el, rot):
        return -RIG_EINVAL
    az = min(max(az, rot.min_az), rot.max_az)  # float rounding may step past a limit
    el = min(max(el, rot.min_el), rot.max_el)
    return rot.set_position(az, el)


def _get_pos(cmd, rot, out, opt):
    az, el = rot.get_position()
    out.value("Azimuth", f"{az:.2f}")
    out.value("Elevation", f"{el:.2f}")
    return RIG_OK


def _stop(cmd, rot, out, opt):
    return rot.stop()


def _park(cmd, rot, out, opt):
    return rot.park()


def _reset(cmd, rot, out, opt):
    return rot.reset(scan_int(cmd.arg(0)))


def _move(cmd, rot, out, opt):
    a = cmd.arg(0)
    direction = MOVE_NAMES[a] if a in MOVE_NAMES else scan_int(a)
    speed = scan_int(cmd.arg(1))
    return rot.move(direction, speed)


_LEVELS = ("SPEED",)


def _listed(cmd, out, names: tuple[str, ...]) -> bool:
    """``?`` as the first argument lists ``names`` (each followed by a space) on one line."""
    if cmd.arg(0) != "?":
        return False
    out.parts.append("".join(f"{n} " for n in names) + "\n")
    return True


def _set_level(cmd, rot, out, opt):
    if _listed(cmd, out, _LEVELS):
        return RIG_OK
    if cmd.arg(0) != "SPEED":
        return -RIG_ENAVAIL
    return rot.set_speed(scan_int(cmd.arg(1)))


def _get_level(cmd, rot, out, opt):
    if _listed(cmd, out, _LEVELS):
        return RIG_OK
    if cmd.arg(0) != "SPEED":
        return -RIG_EINVAL
    out.parts.append(f"{rot.get_speed()}\n")  # levels always end in \n, without a label
    return RIG_OK


def _no_settings(set_code: int, get_code: int):
    """set/get_func and set/get_parm: this rotator has none (``?`` lists nothing)."""

    def refusing(code: int):
        def routine(cmd, rot, out, opt):
            return RIG_OK if _listed(cmd, out, ()) else -code

        return routine

    return refusing(set_code), refusing(get_code)


_set_func, _get_func = _no_settings(RIG_ENAVAIL, RIG_EINVAL)
_set_parm, _get_parm = _no_settings(RIG_EINVAL, RIG_EINVAL)


def _set_conf(cmd, rot, out, opt):
    # Refused: rotctld would let any client change e.g. min_az/max_az of the backend.
    return -RIG_EINVAL


def _get_info(cmd, rot, out, opt):
    out.value("Info", rot.info)
    return RIG_OK


def _get_status(cmd, rot, out, opt):
    out.value("Status flags", format_status(rot.get_status()))
    return RIG_OK


def _send_cmd(cmd, rot, out, opt):
    return -RIG_EIO  # no raw command port behind a simulated positioner (as Hamlib's dummy)


def _dump_caps(cmd, rot, out, opt):
    out.parts.append(rot.caps_text())
    return RIG_OK


def dump_state_lines(rot: RotatorBackend, extended: bool = False) -> list[str]:
    """The 9 lines of ``\\dump_state`` (netrotctl reads them on every connect)."""
    if extended:
        tags = (
            "rotctld Protocol Ver: ",
            "Rotor Model: ",
            "Minimum Azimuth: ",
            "Maximum Azimuth: ",
            "Minimum Elevation: ",
            "Maximum Elevation: ",
            "South Zero: ",
        )
    else:
        tags = ("", "", "min_az=", "max_az=", "min_el=", "max_el=", "south_zero=")
    return [
        f"{tags[0]}{PROTOCOL_VERSION}",
        f"{tags[1]}{rot.rotator_model}",
        f"{tags[2]}{rot.min_az:f}",
        f"{tags[3]}{rot.max_az:f}",
        f"{tags[4]}{rot.min_el:f}",
        f"{tags[5]}{rot.max_el:f}",
        f"{tags[6]}0",  # south_zero must be 0: with 1, netrotctl shifts every azimuth by 180
        "rot_type=AzEl",
        "done",
    ]


def _dump_state(cmd, rot, out, opt):
    out.parts.extend(line + cmd.separator for line in dump_state_lines(rot, cmd.extended))
    return RIG_OK


def _lonlat2loc(cmd, rot, out, opt):
    lon, lat = scan_double(cmd.arg(0)), scan_double(cmd.arg(1))
    length = scan_int(cmd.arg(2))
    pairs = int(length / 2)  # C integer division truncates toward zero
    out.value("Locator", loc.longlat_to_locator(lon, lat, pairs))
    return RIG_OK


def _loc2lonlat(cmd, rot, out, opt):
    lon, lat = loc.locator_to_longlat(cmd.arg(0))
    out.value("Longitude", f"{lon:f}")
    out.value("Latitude", f"{lat:f}")
    return RIG_OK


def _dms2dec(cmd, rot, out, opt):
    deg, minutes = scan_int(cmd.arg(0)), scan_int(cmd.arg(1))
    sec, sw = scan_double(cmd.arg(2)), scan_int(cmd.arg(3))
    out.value("Dec Degrees", f"{loc.dms_to_dec(deg, minutes, sec, sw):f}")
    return RIG_OK


def _dec2dms(cmd, rot, out, opt):
    deg, minutes, sec, sw = loc.dec_to_dms(scan_double(cmd.arg(0)))
    out.value("Degrees", f"{deg}")
    out.value("Minutes", f"{minutes}")
    out.value("Seconds", f"{sec:f}")
    out.value("S/W", f"{sw}")
    return RIG_OK


def _dmmm2dec(cmd, rot, out, opt):
    deg, minutes, sw = scan_int(cmd.arg(0)), scan_double(cmd.arg(1)), scan_int(cmd.arg(2))
    # rotctld 4.5 passes the S/W flag in the seconds slot and 0 as the flag
    out.value("Dec Deg", f"{loc.dmmm_to_dec(deg, minutes, float(sw), 0):f}")
    return RIG_OK


def _dec2dmmm(cmd, rot, out, opt):
    deg, minutes, sw = loc.dec_to_dmmm(scan_double(cmd.arg(0)))
    out.value("Degrees", f"{deg}")
    out.value("Dec Minutes", f"{minutes:f}")
    out.value("S/W", f"{sw}")
    return RIG_OK


def _qrb(cmd, rot, out, opt):
    values = [scan_double(cmd.arg(i)) for i in range(4)]
    dist, az = loc.qrb(*values)
    out.value("QRB Distance", f"{dist:f}")
    out.value("QRB Azimuth", f"{az:f}")
    return RIG_OK


def _a_sp2a_lp(cmd, rot, out, opt):
    out.value("Long Path Deg", f"{loc.azimuth_long_path(scan_double(cmd.arg(0))):f}")
    return RIG_OK


def _d_sp2d_lp(cmd, rot, out, opt):
    out.value("Long Path km", f"{loc.distance_long_path(scan_double(cmd.arg(0))):f}")
    return RIG_OK


def _pause(cmd, rot, out, opt):
    seconds = scan_int(cmd.arg(0))
    if not 0 <= seconds <= opt.max_pause_s:
        return -RIG_EINVAL  # vsatctl caps the pause (Hamlib's %u would sleep for ages)
    return RIG_OK, float(seconds)


_ROUTINES: dict[str, Callable] = {
    "set_pos": _set_pos,
    "get_pos": _get_pos,
    "park": _park,
    "stop": _stop,
    "reset": _reset,
    "move": _move,
    "set_level": _set_level,
    "get_level": _get_level,
    "set_func": _set_func,
    "get_func": _get_func,
    "set_parm": _set_parm,
    "get_parm": _get_parm,
    "set_conf": _set_conf,
    "get_info": _get_info,
    "get_status": _get_status,
    "send_cmd": _send_cmd,
    "dump_caps": _dump_caps,
    "dump_state": _dump_state,
    "lonlat2loc": _lonlat2loc,
    "loc2lonlat": _loc2lonlat,
    "dms2dec": _dms2dec,
    "dec2dms": _dec2dms,
    "dmmm2dec": _dmmm2dec,
    "dec2dmmm": _dec2dmmm,
    "qrb": _qrb,
    "a_sp2a_lp": _a_sp2a_lp,
    "d_sp2d_lp": _d_sp2d_lp,
    "pause": _pause,
}
assert set(_ROUTINES) == set(BY_NAME)


__all__ = [
    "BY_CODE",
    "BY_NAME",
    "COMMANDS",
    "DEFAULT_PORT",
    "MAXARGSZ",
    "MAX_NUMBER_CHARS",
    "PROTOCOL_VERSION",
    "STATUS",
    "ArgumentError",
    "Blank",
    "Command",
    "CommandEntry",
    "End",
    "Options",
    "Quit",
    "Reply",
    "RotatorBackend",
    "RotctldParser",
    "Unknown",
    "Usage",
    "check_limits",
    "dump_state_lines",
    "execute",
    "format_status",
    "scan_double",
    "scan_float",
    "scan_int",
    "to_float32",
    "usage_text",
]
