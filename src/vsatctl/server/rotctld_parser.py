"""The input side of the rotctld protocol: the byte-stream parser and sscanf-style numbers.

:class:`RotctldParser` turns the bytes of one connection into events (:class:`Command`,
:class:`Unknown`, :class:`Blank`, :class:`Usage`, :class:`Quit`, :class:`End`) the way
Hamlib 4.5's ``rotctl_parse()`` reads them; :func:`scan_double`, :func:`scan_float` and
:func:`scan_int` read a command's arguments as its ``sscanf()`` calls do, refusing with
:class:`ArgumentError` what vsatctl will not pass on.  See :mod:`.rotctld` for the rules.
"""

from __future__ import annotations

import math
import re
import struct
from dataclasses import dataclass

from .rotctld_table import (
    BY_CODE,
    BY_NAME,
    MAX_NUMBER_CHARS,
    MAXNAMSIZ,
    SEND_CMD_LINE,
    CommandEntry,
)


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
#: "0x" with no hex digit or point after it: sscanf("%f") has read the prefix of a hex float
#: and fails (rotctld: RPRT -1; "0x.", "1e", "1_0" -> 1 and "0b101" -> 0 are read, as there)
_HEX_PREFIX_ONLY = re.compile(r"[ \t\n\v\f\r]*[+-]?0[xX](?![0-9a-fA-F.])")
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
    if m is None or _HEX_PREFIX_ONLY.match(text):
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
