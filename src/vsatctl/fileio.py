"""Bounded, checked file access for every file a user names (profiles, scenarios, outputs).

A path on the command line may be anything: a FIFO, ``/dev/zero``, a directory, a file in
``/proc``.  Inputs are read only from regular files and only up to a stated size; outputs are
tried (the file, or a temporary sibling, is created) before any long work, so a run never ends
on an unwritable path.  Every refusal is a :class:`~vsatctl.errors.VsatctlError` of one line.
"""

from __future__ import annotations

import os
import stat
import tomllib
from pathlib import Path
from typing import Any

from .errors import ConfigError, VsatctlError

#: Largest TOML file read (profiles, scenario and spread files are a few kB).
TOML_MAX_BYTES = 1 << 20


def _reason(err: OSError) -> str:
    return err.strerror or type(err).__name__


def check_regular_file(
    path: str | Path, what: str, error: type[VsatctlError] = ConfigError, *, expected: str = "file"
) -> os.stat_result:
    """Stat ``path`` and refuse anything but an existing regular file (FIFO, device, folder).

    Stat before open: opening a FIFO blocks, reading a device never ends.
    """
    p = Path(path)
    name = f"{what} {p}" if what else str(p)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise error(f"{name}: file not found") from None
    except OSError as err:
        raise error(f"{name}: cannot read ({_reason(err)})") from None
    if stat.S_ISDIR(st.st_mode):
        raise error(f"{name}: is a directory, expected a {expected}") from None
    if not stat.S_ISREG(st.st_mode):
        raise error(f"{name}: not a regular file (a device, FIFO or socket), expected a {expected}")
    return st


def read_bounded_text(
    path: str | Path,
    what: str,
    *,
    max_bytes: int = TOML_MAX_BYTES,
    error: type[VsatctlError] = ConfigError,
    expected: str = "TOML file",
) -> str:
    """The UTF-8 text of a regular file of at most ``max_bytes`` bytes."""
    p = Path(path)
    check_regular_file(p, what, error, expected=expected)
    try:
        with open(p, "rb") as fh:
            raw = fh.read(max_bytes + 1)
    except OSError as err:
        raise error(f"{what} {p}: cannot read ({_reason(err)})") from None
    if len(raw) > max_bytes:
        raise error(
            f"{what} {p}: larger than {max_bytes // 1024} KiB, the most read for a {expected}"
        )
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise error(f"{what} {p}: not UTF-8 text (byte {err.start})") from None


def read_toml(
    path: str | Path,
    what: str,
    *,
    max_bytes: int = TOML_MAX_BYTES,
    error: type[VsatctlError] = ConfigError,
) -> dict[str, Any]:
    """Parse a bounded TOML file (see :func:`read_bounded_text`)."""
    text = read_bounded_text(path, what, max_bytes=max_bytes, error=error)
    return loads_toml(text, f"{what} {path}", error=error)


#: Deepest nesting of tables and arrays read from a TOML file (a profile has 2 levels, a
#: scenario or spread file 3 or 4): a file nested a thousand levels deep overflows the parser.
TOML_MAX_DEPTH = 16


def _depth(value: Any) -> int:
    """How deeply ``value`` nests dicts and lists (iteratively: it may be deep)."""
    deepest, stack = 0, [(value, 0)]
    while stack:
        v, d = stack.pop()
        deepest = max(deepest, d)
        if deepest > TOML_MAX_DEPTH:
            break
        if isinstance(v, dict):
            stack.extend((x, d + 1) for x in v.values())
        elif isinstance(v, list):
            stack.extend((x, d + 1) for x in v)
    return deepest


def loads_toml(text: str, name: str, *, error: type[VsatctlError] = ConfigError) -> dict[str, Any]:
    """Parse TOML ``text`` (``name``: the file, for the message), refusing invalid TOML and
    tables or arrays nested deeper than :data:`TOML_MAX_DEPTH`."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise error(f"{name}: invalid TOML ({err})") from None
    except RecursionError:
        data = None
    if data is None or _depth(data) > TOML_MAX_DEPTH:
        raise error(
            f"{name}: tables or arrays nested more than {TOML_MAX_DEPTH} levels deep; "
            "a vsatctl file nests a few"
        )
    return data


def read_toml_file(path: str | Path, what: str, keys: str) -> dict[str, Any]:
    """A study file (scenario, spread, ...): :func:`read_toml`, refusing top-level keys other
    than those ``keys`` names, e.g. ``"title, [defaults], [[run]]"`` (the error message's
    own words: brackets mark tables, double brackets arrays of tables)."""
    p = Path(path)
    data = read_toml(p, what)
    names = {k.strip("[] ") for k in keys.split(",")}
    extra = set(data) - names
    if extra:
        raise ConfigError(
            f"{what} {p}: unknown key(s) {', '.join(sorted(extra))}; expected {keys}"
        )
    for k in keys.split(","):
        k = k.strip()
        if k.startswith("[[") and k[2:-2] in data:
            v = data[k[2:-2]]
            if not isinstance(v, list) or not all(isinstance(r, dict) for r in v):
                raise ConfigError(f"{what} {p}: {k[2:-2]} must be {k} tables, not {v!r:.40}")
        elif k.startswith("[") and k[1:-1] in data and not isinstance(data[k[1:-1]], dict):
            raise ConfigError(f"{what} {p}: {k[1:-1]} must be a table, not {data[k[1:-1]]!r:.40}")
    return data


def check_writable_output(path: str | Path, what: str) -> Path:
    """Make sure ``path`` can be written as a file, before the work that produces it.

    The parent folder is created if needed; then the file itself is opened for appending (an
    existing file is not truncated) or, when absent, created and removed again.  Any
    ``OSError`` becomes one :class:`ConfigError` line naming the option and the reason.
    """
    p = Path(path)
    if str(p) == "":
        raise ConfigError(f"{what}: empty path")
    if p.is_dir():
        raise ConfigError(f"{what} {p} is a directory, expected a file path")
    parent = p.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ConfigError(f"{what} {p}: cannot create {parent} ({_reason(err)})") from None
    if not parent.is_dir():
        raise ConfigError(f"{what} {p}: {parent} is not a directory")
    existed = p.exists()
    try:
        with open(p, "ab"):
            pass
    except OSError as err:
        raise ConfigError(f"{what} {p}: cannot write ({_reason(err)})") from None
    if not existed:
        try:
            p.unlink()
        except OSError:
            pass
    return p


def check_writable_dir(path: str | Path, what: str) -> Path:
    """Make sure ``path`` is (or can be made) a folder in which files can be created."""
    p = Path(path)
    if str(p) == "":
        raise ConfigError(f"{what}: empty path")
    if p.exists() and not p.is_dir():
        raise ConfigError(f"{what} {p} is an existing file, expected a folder")
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ConfigError(f"{what} {p}: cannot create the folder ({_reason(err)})") from None
    probe = p / f".vsatctl-write-check-{os.getpid()}"
    try:
        with open(probe, "wb"):
            pass
        probe.unlink()
    except OSError as err:
        raise ConfigError(f"{what} {p}: cannot write in the folder ({_reason(err)})") from None
    return p


def describe_os_error(err: OSError) -> str:
    """One line for an OSError that escaped the checks (a disk filled up during the run)."""
    name = err.filename if err.filename is not None else ""
    where = f" {name}" if name else ""
    return f"cannot access{where}: {_reason(err)}"


__all__ = [
    "TOML_MAX_BYTES",
    "TOML_MAX_DEPTH",
    "check_regular_file",
    "check_writable_dir",
    "check_writable_output",
    "describe_os_error",
    "loads_toml",
    "read_bounded_text",
    "read_toml",
]
