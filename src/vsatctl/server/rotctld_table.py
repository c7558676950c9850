"""The rotctld command table of Hamlib 4.5: protocol constants, error codes and the commands.

The data both sides of :mod:`.rotctld` share: Hamlib's ``rig_errcode_e`` values, the move
directions and ``rot_status_t`` flags, and ``test_list[]`` (each command's character code, long
name, argument flags and labels) with the ``?`` usage text built from it.  No I/O, no parsing.
"""

from __future__ import annotations

from dataclasses import dataclass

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
