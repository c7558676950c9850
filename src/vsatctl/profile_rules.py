"""The rules of a profile file beyond its fields' ranges (issue 30): its text strings, and that
it states every section and field of the built-in profile.

**Strings.**  A profile's strings reach generated C, its Makefile and network replies
(``[meta] name``, ``[controller] mcu``), so they are refused at the profile layer unless
plain: ``name`` is 1..64 printable characters (no control character, no line break, no
``/*``, ``*/``, ``??``, backslash or ``$``); ``description`` up to 500 printable characters;
``mcu`` one of avr-gcc's ``-mmcu`` names (:data:`AVR_MCUS`), kept in its usual spelling.  The
firmware generator escapes them again where it writes them (``firmware/escape.py``).

**Completeness.**  A profile file names every section and every field the built-in profile
names (but those whose default is None, "unset"): a file cut short (a copy that stopped, a
truncated download) would otherwise load, its missing sections silently taking defaults.  A
top-level ``defaults = ["server", ...]`` names the sections whose unstated fields take their
defaults (``vsatctl profile show`` prints them), and the file's last line must end with a
line break (a cut inside the last value would otherwise still read as a number).
"""

from __future__ import annotations

import tomllib
from functools import cache
from importlib import resources
from typing import Any

from pydantic import ValidationError

from .errors import ProfileError
from .fileio import loads_toml

BUILTIN_PROFILE = "sf1200.toml"

#: avr-gcc's -mmcu names of the classic megaAVR and a few tinyAVR/XMEGA parts (lower case);
#: the generated firmware itself targets the ATmega64 (``vsatctl firmware`` refuses others)
AVR_MCUS = frozenset(
    """atmega8 atmega8a atmega16 atmega16a atmega32 atmega32a atmega48 atmega48p atmega64
    atmega64a atmega88 atmega88p atmega128 atmega128a atmega162 atmega164p atmega168
    atmega168p atmega324p atmega328 atmega328p atmega640 atmega644 atmega644p atmega1280
    atmega1281 atmega1284p atmega2560 atmega2561 attiny85 attiny2313 atxmega128a1
    atxmega128a4u""".split()
)
NAME_MAX = 64
DESCRIPTION_MAX = 500
#: sequences that would end or open a C comment, continue a line, or expand in make
_NAME_FORBIDDEN = ("/*", "*/", "\\", "$", "??")


def _printable(value: str) -> str | None:
    """The first character of ``value`` that is not printable, as U+XXXX, else None."""
    for ch in value:
        if not ch.isprintable():
            return f"U+{ord(ch):04X}"
    return None


def check_name(value: Any) -> str:
    """``[meta] name``: 1..64 printable characters, none of ``/* */ \\ $ ??``."""
    if not isinstance(value, str):
        return value  # pydantic names the type
    bad = _printable(value)
    if bad:
        raise ValueError(f"must be printable text (no control character or line break), has {bad}")
    if not 1 <= len(value) <= NAME_MAX or value != value.strip():
        raise ValueError(f"must be 1..{NAME_MAX} characters without leading or trailing spaces")
    for seq in _NAME_FORBIDDEN:
        if seq in value:
            raise ValueError(
                f"must not contain {seq!r} (letters, digits, spaces and .-_+()#,: are fine)"
            )
    return value


def check_description(value: Any) -> str:
    """``[meta] description``: up to 500 printable characters."""
    if not isinstance(value, str):
        return value
    bad = _printable(value)
    if bad:
        raise ValueError(f"must be printable text (no control character or line break), has {bad}")
    if len(value) > DESCRIPTION_MAX:
        raise ValueError(f"must be at most {DESCRIPTION_MAX} characters, has {len(value)}")
    return value


def check_mcu(value: Any) -> str:
    """``[controller] mcu``: an avr-gcc MCU name (case-insensitive), e.g. ``ATmega64``."""
    if not isinstance(value, str):
        return value
    low = value.lower()
    if low not in AVR_MCUS:
        raise ValueError("must be an avr-gcc MCU name such as ATmega64, ATmega128 or ATmega328P")
    return value


@cache
def builtin_keys() -> dict[str, tuple[str, ...]]:
    """Section -> the field names the built-in profile states, in its order."""
    text = resources.files("vsatctl.profiles").joinpath(BUILTIN_PROFILE).read_text("utf-8")
    return {s: tuple(fields) for s, fields in tomllib.loads(text).items()}


@cache
def required_keys() -> dict[str, tuple[str, ...]]:
    """Section -> the fields a profile file must state: the built-in profile's, but those
    whose default is None (unset, "off": TOML cannot state None, e.g. a loop without shaper)."""
    from .profile import Profile  # the model is built by then (profile imports this module)

    out = {}
    for section, keys in builtin_keys().items():
        fields = Profile.model_fields[section].annotation.model_fields
        out[section] = tuple(k for k in keys if fields[k].default is not None)
    return out


def loads_profile_toml(text: str, source: str) -> dict[str, Any]:
    """The TOML of a profile (invalid or too deeply nested TOML: one line naming ``source``)."""
    return loads_toml(text, f"profile {source}", error=ProfileError)


def _clip(value: Any, n: int = 60) -> str:
    r = repr(value)
    return r if len(r) <= n else r[:n] + "..."


def format_validation_error(err: ValidationError, source: str) -> str:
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
    shown = "" if isinstance(value, dict) or not loc else f" = {_clip(value)}"
    where = f"{loc}{shown}: " if loc else ""
    return f"profile {source}: {where}{msg}"


def _listing(names: list[str], noun: str) -> str:
    return f"{noun}{'s' if len(names) > 1 else ''} {', '.join(names)}"


def check_stated(text: str, data: dict[str, Any], source: str) -> dict[str, Any]:
    """Refuse a profile file that leaves out a section or field of the built-in profile.

    ``data`` is the parsed TOML of ``text``; returns it without the top-level ``defaults``
    key (the sections that take their defaults), which :class:`~vsatctl.profile.Profile`
    does not know.
    """
    data = dict(data)
    defaults = data.pop("defaults", [])
    known = required_keys()
    if not isinstance(defaults, list) or not all(isinstance(s, str) for s in defaults):
        raise ProfileError(
            f"profile {source}: defaults must be a list of section names, got {defaults!r:.60}"
        )
    unknown = [s for s in defaults if s not in known]
    if unknown:
        raise ProfileError(
            f"profile {source}: defaults names unknown section(s) {', '.join(unknown)}; "
            f"the sections are {', '.join(known)}"
        )
    strange = [f"[{s}]" for s in data if s not in known]
    sections = [f"[{s}]" for s in known if s not in data and s not in defaults]
    if strange:  # a misspelt section: name it (and what it leaves missing)
        also = f"; missing {_listing(sections, 'section')}" if sections else ""
        raise ProfileError(
            f"profile {source}: unknown {_listing(strange, 'section')}{also} (the sections "
            f"are {', '.join(known)})"
        )
    fields = [
        f"{s}.{k}"
        for s, keys in known.items()
        if s not in defaults and isinstance(data.get(s), dict)
        for k in keys
        if k not in data[s]
    ]
    if sections or fields:
        what = " and ".join(
            x for x in (sections and _listing(sections, "section"),
                        fields and _listing(fields, "field")) if x
        )  # fmt: skip
        raise ProfileError(
            f"profile {source}: missing {what} (a profile states every section and field of "
            "the built-in one, `vsatctl profile export`; or name the sections whose unstated "
            'fields take their defaults in a top-level defaults = ["server", ...])'
        )
    if text and not text.endswith(("\n", "\r")):
        last = text.rsplit("\n", 1)[-1]
        raise ProfileError(
            f"profile {source}: its last line ({last[:40]!r}) does not end with a line break, "
            "as a file cut short; end the file with a newline"
        )
    return data


__all__ = ["AVR_MCUS", "builtin_keys", "check_description", "check_mcu", "check_name",
           "check_stated", "format_validation_error", "loads_profile_toml",
           "required_keys"]  # fmt: skip
