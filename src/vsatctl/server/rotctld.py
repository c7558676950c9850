"""The rotctld wire protocol of Hamlib 4.5, without I/O: parser, command table, replies.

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
"""

from __future__ import annotations

import math
import re
import struct
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

from . import locator as loc

# --- Hamlib constants -------------------------------------------------------------------------
PROTOCOL_VERSION = 1  # ROTCTLD_PROT_VER of Hamlib 4.5
DEFAULT_PORT = 4533
MAXARGSZ = 127  # rotctld's argument buffers hold 127 characters
MAXNAMSIZ = 32  # long command names: at most 32 characters are kept
SEND_CMD_LINE = MAXARGSZ - 1  # fgets(arg1, MAXARGSZ, ...) reads at most 126 characters
MAX_NUMBER_CHARS = 32  # vsatctl: longer numeric arguments are refused (RPRT -1)

RIG_OK = 0
RIG_EINVAL = 1  # Invalid parameter
RIG_ECONF = 2
RIG_ENIMPL = 4
RIG_EIO = 6  # IO error
RIG_EPROTO = 8
RIG_ENAVAIL = 11  # Feature not available

ROT_MOVE_UP, ROT_MOVE_DOWN, ROT_MOVE_LEFT, ROT_MOVE_RIGHT = 2, 4, 8, 16
ROT_MOVE_CCW, ROT_MOVE_CW = ROT_MOVE_LEFT, ROT_MOVE_RIGHT
ROT_SPEED_NOCHANGE = -1
MOVE_NAMES = {
    "LEFT": ROT_MOVE_LEFT,
    "CCW": ROT_MOVE_CCW,
    "RIGHT": ROT_MOVE_RIGHT,
    "CW": ROT_MOVE_CW,
    "UP": ROT_MOVE_UP,
    "DOWN": ROT_MOVE_DOWN,
}

# rot_status_t bits, in the order rotctld prints them
STATUS_FLAGS = (
    (1 << 0, "BUSY"),
    (1 << 1, "MOVING"),
    (1 << 2, "MOVING_AZ"),
    (1 << 3, "MOVING_LEFT"),
    (1 << 4, "MOVING_RIGHT"),
    (1 << 5, "MOVING_EL"),
    (1 << 6, "MOVING_UP"),
    (1 << 7, "MOVING_DOWN"),
    (1 << 8, "LIMIT_UP"),
    (1 << 9, "LIMIT_DOWN"),
    (1 << 10, "LIMIT_LEFT"),
    (1 << 11, "LIMIT_RIGHT"),
    (1 << 12, "OVERLAP_UP"),
    (1 << 13, "OVERLAP_DOWN"),
    (1 << 14, "OVERLAP_LEFT"),
    (1 << 16, "OVERLAP_RIGHT"),
)
STATUS = {name: bit for bit, name in STATUS_FLAGS}


def format_status(flags: int) -> str:
    """rot_sprintf_status(): each set flag's name followed by a space."""
    return "".join(f"{name} " for bit, name in STATUS_FLAGS if flags & bit)


# --- the command table (Hamlib's test_list[], in its order) -----------------------------------
ARG_IN1, ARG_OUT1, ARG_IN2, ARG_OUT2 = 0x01, 0x02, 0x04, 0x08
ARG_IN3, ARG_OUT3, ARG_IN4, ARG_OUT4 = 0x10, 0x20, 0x40, 0x80
ARG_IN_LINE = 0x4000
ARG_NONE = 0
ARG_IN = ARG_IN1 | ARG_IN2 | ARG_IN3 | ARG_IN4
ARG_OUT = ARG_OUT1 | ARG_OUT2 | ARG_OUT3 | ARG_OUT4
_IN_BITS = (ARG_IN1, ARG_IN2, ARG_IN3, ARG_IN4)


@dataclass(frozen=True)
class CommandEntry:
    """One rotctld command: its character code, long name, argument flags and labels."""

    code: int
    name: str
    flags: int
    labels: tuple[str, ...] = ()

    @property
    def n_args(self) -> int:
        """How many input arguments rotctld reads for it."""
        return sum(1 for i, bit in enumerate(_IN_BITS) if self.flags & bit and i < len(self.labels))

    @property
    def reads_line(self) -> bool:
        return bool(self.flags & ARG_IN_LINE)

    def label(self, i: int) -> str:
        return self.labels[i]


COMMANDS: tuple[CommandEntry, ...] = (
    CommandEntry(ord("P"), "set_pos", ARG_IN, ("Azimuth", "Elevation")),
    CommandEntry(ord("p"), "get_pos", ARG_OUT, ("Azimuth", "Elevation")),
    CommandEntry(ord("K"), "park", ARG_NONE),
    CommandEntry(ord("S"), "stop", ARG_NONE),
    CommandEntry(ord("R"), "reset", ARG_IN, ("Reset",)),
    CommandEntry(ord("M"), "move", ARG_IN, ("Direction", "Speed")),
    CommandEntry(ord("V"), "set_level", ARG_IN, ("Level", "Level Value")),
    CommandEntry(ord("v"), "get_level", ARG_IN1 | ARG_OUT2, ("Level", "Level Value")),
    CommandEntry(ord("U"), "set_func", ARG_IN, ("Func", "Func Status")),
    CommandEntry(ord("u"), "get_func", ARG_IN1 | ARG_OUT2, ("Func", "Func Status")),
    CommandEntry(ord("X"), "set_parm", ARG_IN, ("Parm", "Parm Value")),
    CommandEntry(ord("x"), "get_parm", ARG_IN1 | ARG_OUT2, ("Parm", "Parm Value")),
    CommandEntry(ord("C"), "set_conf", ARG_IN, ("Token", "Value")),
    CommandEntry(ord("_"), "get_info", ARG_OUT, ("Info",)),
    CommandEntry(ord("s"), "get_status", ARG_OUT, ("Status flags",)),
    CommandEntry(ord("w"), "send_cmd", ARG_IN1 | ARG_IN_LINE | ARG_OUT2, ("Cmd", "Reply")),
    CommandEntry(ord("1"), "dump_caps", ARG_NONE),
    CommandEntry(0x8F, "dump_state", ARG_OUT),
    CommandEntry(
        ord("L"),
        "lonlat2loc",
        ARG_IN1 | ARG_IN2 | ARG_IN3 | ARG_OUT1,
        ("Longitude", "Latitude", "Loc Len [2-12]", "Locator"),
    ),
    CommandEntry(
        ord("l"), "loc2lonlat", ARG_IN1 | ARG_OUT1 | ARG_OUT2, ("Locator", "Longitude", "Latitude")
    ),
    CommandEntry(
        ord("D"),
        "dms2dec",
        ARG_IN1 | ARG_IN2 | ARG_IN3 | ARG_IN4 | ARG_OUT1,
        ("Degrees", "Minutes", "Seconds", "S/W", "Dec Degrees"),
    ),
    CommandEntry(
        ord("d"),
        "dec2dms",
        ARG_IN1 | ARG_OUT1 | ARG_OUT2 | ARG_OUT3 | ARG_OUT4,
        ("Dec Degrees", "Degrees", "Minutes", "Seconds", "S/W"),
    ),
    CommandEntry(
        ord("E"),
        "dmmm2dec",
        ARG_IN1 | ARG_IN2 | ARG_IN3 | ARG_OUT1,
        ("Degrees", "Dec Minutes", "S/W", "Dec Deg"),
    ),
    CommandEntry(
        ord("e"),
        "dec2dmmm",
        ARG_IN1 | ARG_OUT1 | ARG_OUT2 | ARG_OUT3,
        ("Dec Deg", "Degrees", "Dec Minutes", "S/W"),
    ),
    CommandEntry(
        ord("B"),
        "qrb",
        ARG_IN1 | ARG_IN2 | ARG_IN3 | ARG_IN4 | ARG_OUT1 | ARG_OUT2,
        ("Lon 1", "Lat 1", "Lon 2", "Lat 2", "QRB Distance", "QRB Azimuth"),
    ),
    CommandEntry(ord("A"), "a_sp2a_lp", ARG_IN1 | ARG_OUT1, ("Short Path Deg", "Long Path Deg")),
    CommandEntry(ord("a"), "d_sp2d_lp", ARG_IN1 | ARG_OUT1, ("Short Path km", "Long Path km")),
    CommandEntry(0x8C, "pause", ARG_IN, ("Seconds",)),
)
BY_CODE = {c.code: c for c in COMMANDS}
BY_NAME = {c.name: c for c in COMMANDS}


def usage_text() -> str:
    """What rotctld prints for the ``?`` command (reached as ``??`` since ``?`` is a prefix)."""
    lines = ["Commands (some may not be available for this rotator):\n"]
    for c in COMMANDS:
        ch = chr(c.code) if 0x20 <= c.code < 0x7F else "?"
        args = [c.labels[i] for i in range(min(4, len(c.labels))) if c.flags & _IN_BITS[i]]
        lines.append(f"{ch}: {c.name:<12s}({', '.join(args)})\n")
    lines.append(
        "\n\nIn interactive mode prefix long command names with '\\', e.g. '\\dump_state'\n\n"
        "The special command '-' is used to read further commands from standard input\n"
        "Commands and arguments read from standard input must be white space separated,\n"
        "comments are allowed, comments start with the # character and continue to the\n"
        "end of the line.\n"
    )
    return "".join(lines)


# --- parsed input ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Command:
    """A complete command: its entry, the arguments as typed (None = not read), the mode."""

    entry: CommandEntry
    args: tuple[str | None, ...] = ()
    extended: bool = False
    separator: str = "\n"

    def arg(self, i: int) -> str:
        """Argument i as rotctld passes it (a missing one is the empty string)."""
        a = self.args[i] if i < len(self.args) else None
        return "" if a is None else a


@dataclass(frozen=True)
class Unknown:
    """An unknown command (no reply; rotctld logs ``Command 'Z' not found!``)."""

    code: int
    name: str | None = None


@dataclass(frozen=True)
class Blank:
    """A skipped newline / carriage return, or a comment: no reply."""


@dataclass(frozen=True)
class Usage:
    """The ``?`` command: the list of commands (no RPRT line)."""


@dataclass(frozen=True)
class Quit:
    """``q`` or ``Q``: close the connection without a reply."""


@dataclass(frozen=True)
class End:
    """The input ended (EOF) inside or before a command: close without a reply."""


Event = Command | Unknown | Blank | Usage | Quit | End

_SPACE = frozenset(b" \t\n\v\f\r")  # C isspace()
_PUNCT = frozenset(b"!\"#$%&'()*+,-./:;<=>?@[\\]^_`{|}~")  # C ispunct() in the C locale
_NAME = frozenset(b"abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_")
_LF, _CR = 0x0A, 0x0D


class _NeedMore(Exception):
    pass


class _Eof(Exception):
    pass


class _Cursor:
    __slots__ = ("buf", "pos", "eof")

    def __init__(self, buf: bytearray, eof: bool):
        self.buf, self.pos, self.eof = buf, 0, eof

    def getc(self) -> int:
        if self.pos >= len(self.buf):
            raise _Eof if self.eof else _NeedMore
        ch = self.buf[self.pos]
        self.pos += 1
        return ch

    def token(self) -> str:
        """scanf("%s"): skip whitespace (newlines too), read up to the next whitespace."""
        buf, n = self.buf, len(self.buf)
        pos = self.pos
        while pos < n and buf[pos] in _SPACE:
            pos += 1
        if pos >= n:
            raise _Eof if self.eof else _NeedMore
        start = pos
        while pos < n and buf[pos] not in _SPACE:
            pos += 1
        if pos >= n and not self.eof:
            raise _NeedMore  # the token may go on
        self.pos = pos
        return buf[start:pos].decode("latin-1")

    def line(self, limit: int) -> str | None:
        """fgets(buf, limit + 1): up to ``limit`` characters, or through the newline."""
        buf, n = self.buf, len(self.buf)
        pos = self.pos
        end = min(n, pos + limit)
        nl = buf.find(b"\n", pos, end)
        if nl >= 0:
            stop = nl + 1
        elif end - pos >= limit:
            stop = end
        elif self.eof:
            if end == pos:
                raise _Eof
            stop = end
        else:
            raise _NeedMore
        self.pos = stop
        return buf[pos:stop].decode("latin-1")


class RotctldParser:
    """Incremental parser of one connection's input, exactly as rotctld reads it.

    ``feed()`` bytes as they arrive (``feed_eof()`` at the end), then call :meth:`next` until
    it returns None (more input is needed).  A command is only returned once complete, so a
    command split over several TCP segments waits; :attr:`pending` is the number of bytes
    held back (the server drops a client whose pending input grows past its limit).
    """

    def __init__(self) -> None:
        self._buf = bytearray()
        self._eof = False
        self._last_was_ret = True  # rotctld's `last_was_ret` (per connection here)

    def feed(self, data: bytes) -> None:
        self._buf += data

    def feed_eof(self) -> None:
        self._eof = True

    @property
    def pending(self) -> int:
        return len(self._buf)

    @property
    def partial_command(self) -> bool:
        """True while the held-back bytes hold more than whitespace: a command has begun."""
        return bool(self._buf) and bool(bytes(self._buf).strip())

    def next(self) -> Event | None:
        """The next event from the buffered input, or None if more input is needed."""
        if not self._buf:
            return End() if self._eof else None
        cur = _Cursor(self._buf, self._eof)
        try:
            event, last = self._parse(cur)
        except _NeedMore:
            return None
        except _Eof:
            self._buf.clear()
            return End()
        del self._buf[: cur.pos]
        self._last_was_ret = last
        return event

    def _parse(self, c: _Cursor) -> tuple[Event, bool]:
        last = self._last_was_ret
        extended, sep = False, "\n"
        name = None
        while True:
            ch = c.getc()
            if ch == ord("+"):
                extended = True
                ch = c.getc()
            if ch not in (ord("\\"), ord("_"), ord("#")) and ch in _PUNCT:
                extended, sep = True, chr(ch)
                ch = c.getc()
            if ch == ord("\\"):
                name = self._name(c)
                entry = BY_NAME.get(name)
                code = entry.code if entry is not None else 0
                break
            if ch in (_LF, _CR):
                if last:
                    return Blank(), last
                last = True
                continue
            code = ch
            break
        last = False
        if code == ord("#"):
            while ch not in (_LF, _CR):
                ch = c.getc()
            return Blank(), last
        if code in (ord("q"), ord("Q")):
            return Quit(), last
        if code == ord("?"):
            return Usage(), last
        entry = BY_CODE.get(code)
        if entry is None:
            return Unknown(code, name), last
        args: list[str | None] = [None, None, None, None]
        n = entry.n_args
        if entry.reads_line:
            text = c.line(SEND_CMD_LINE)
            if text == "\n":
                text = c.line(SEND_CMD_LINE)
            text = text.split("\n", 1)[0]  # chomp
            args[0] = text[1:] if text.startswith(" ") else text
        elif n >= 1:
            args[0] = c.token()
        if args[0] is not None and not args[0].startswith("?"):
            for i in range(1, n):
                args[i] = c.token()
        return Command(entry, tuple(args[: max(n, 1)]), extended, sep), last

    @staticmethod
    def _name(c: _Cursor) -> str:
        """A long command name: [A-Za-z0-9_]*, at most 32 kept; the terminator is consumed."""
        chars = []
        ch = c.getc()
        budget = MAXNAMSIZ
        while budget > 0 and ch in _NAME:
            budget -= 1
            chars.append(ch)
            ch = c.getc()
        return bytes(chars).decode("ascii")


# --- numbers as sscanf() reads them ---------------------------------------------------------
_FLOAT_RE = re.compile(
    r"[ \t\n\v\f\r]*([+-]?(?:0[xX](?:[0-9a-fA-F]+\.?[0-9a-fA-F]*|\.[0-9a-fA-F]+)"
    r"(?:[pP][+-]?[0-9]+)?"
    r"|(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"
    r"|[iI][nN][fF](?:[iI][nN][iI][tT][yY])?|[nN][aA][nN](?:\([0-9A-Za-z_]*\))?))"
)
_INT_RE = re.compile(r"[ \t\n\v\f\r]*([+-]?[0-9]+)")
INT_MIN, INT_MAX = -(2**31), 2**31 - 1


class ArgumentError(ValueError):
    """An argument rotctld would refuse, or vsatctl refuses for safety: RPRT -1."""


def _check_length(text: str) -> str:
    if len(text) > MAX_NUMBER_CHARS:
        raise ArgumentError(f"numeric argument longer than {MAX_NUMBER_CHARS} characters")
    return text


def scan_double(text: str) -> float:
    """sscanf("%lf"): the longest number at the start of ``text`` (trailing junk ignored).

    Refuses (ArgumentError) what does not start with a number, NaN and infinities, and
    arguments longer than :data:`MAX_NUMBER_CHARS`.
    """
    m = _FLOAT_RE.match(_check_length(text))
    if m is None:
        raise ArgumentError(f"not a number: {text!r}")
    s = m.group(1)
    body = s.lstrip("+-").lower()
    if body.startswith(("nan", "inf")):
        raise ArgumentError(f"not a finite number: {text!r}")
    value = float.fromhex(s) if body.startswith("0x") else float(s)
    if not math.isfinite(value):
        raise ArgumentError(f"not a finite number: {text!r}")
    return value


def to_float32(value: float) -> float:
    """C ``float`` rounding (rotctld reads set_pos with "%f"); overflow gives infinity."""
    try:
        return struct.unpack("f", struct.pack("f", value))[0]
    except OverflowError:
        return math.copysign(math.inf, value)


def scan_float(text: str) -> float:
    """sscanf("%f"): like :func:`scan_double`, rounded to a C float (finite only)."""
    value = to_float32(scan_double(text))
    if not math.isfinite(value):
        raise ArgumentError(f"number out of the float range: {text!r}")
    return value


def scan_int(text: str) -> int:
    """sscanf("%d"): an optionally signed decimal integer at the start (C int range only)."""
    m = _INT_RE.match(_check_length(text))
    if m is None:
        raise ArgumentError(f"not an integer: {text!r}")
    value = int(m.group(1))
    if not INT_MIN <= value <= INT_MAX:
        raise ArgumentError(f"integer out of range: {text!r}")
    return value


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


def _set_level(cmd, rot, out, opt):
    name = cmd.arg(0)
    if name == "?":
        out.parts.append("".join(f"{n} " for n in _LEVELS) + "\n")
        return RIG_OK
    if name != "SPEED":
        return -RIG_ENAVAIL
    return rot.set_speed(scan_int(cmd.arg(1)))


def _get_level(cmd, rot, out, opt):
    name = cmd.arg(0)
    if name == "?":
        out.parts.append("".join(f"{n} " for n in _LEVELS) + "\n")
        return RIG_OK
    if name != "SPEED":
        return -RIG_EINVAL
    out.parts.append(f"{rot.get_speed()}\n")  # levels always end in \n, without a label
    return RIG_OK


def _no_settings(set_code: int, get_code: int):
    """set/get_func and set/get_parm: this rotator has none (``?`` lists nothing)."""

    def setter(cmd, rot, out, opt):
        if cmd.arg(0) == "?":
            out.parts.append("\n")
            return RIG_OK
        return -set_code

    def getter(cmd, rot, out, opt):
        if cmd.arg(0) == "?":
            out.parts.append("\n")
            return RIG_OK
        return -get_code

    return setter, getter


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
