"""Bounded, checked file access for every file a user names (profiles, scenarios, outputs).

A path on the command line may be anything: a FIFO, ``/dev/zero``, a directory, a file in
``/proc``.  Inputs are read only from regular files and only up to a stated size; outputs are
tried (the file, or a temporary sibling, is created) before any long work, so a run never ends
on an unwritable path, and are written atomically (:func:`atomic_output`: a temporary file in
the same folder, fsynced and renamed over the target).  Every refusal is a
:class:`~vsatctl.errors.VsatctlError` of one line.
"""

from __future__ import annotations

import os
import stat
import tempfile
import tomllib
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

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


def _kind(mode: int) -> str:
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def check_writable_output(path: str | Path, what: str) -> Path:
    """Make sure ``path`` can be written as a file, before the work that produces it.

    Refused: an empty path, a folder, and anything that exists but is not a regular file — a
    FIFO (opening it would block until a reader came), a device (``/dev/null`` and
    ``/dev/full`` too: an output is written to a temporary file and renamed, which a device
    cannot be) or a socket.  The parent folder is created if needed; an existing file must be
    writable (opened for appending, so it is not truncated) and the folder must take the
    temporary file of :func:`atomic_output`.  Any ``OSError`` becomes one
    :class:`ConfigError` line naming the option and the reason.
    """
    p = Path(path)
    if str(p) == "":
        raise ConfigError(f"{what}: empty path")
    try:
        st = os.stat(p)
    except OSError:
        st = None
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise ConfigError(f"{what} {p} is a directory, expected a file path")
    if st is not None and not stat.S_ISREG(st.st_mode):
        raise ConfigError(
            f"{what} {p}: is {_kind(st.st_mode)}, not a regular file; outputs are written to a "
            "temporary file and renamed, so name a file path (leave the option out to write "
            "nothing)"
        )
    parent = p.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ConfigError(f"{what} {p}: cannot create {parent} ({_reason(err)})") from None
    if not parent.is_dir():
        raise ConfigError(f"{what} {p}: {parent} is not a directory")
    try:
        if st is not None:
            with open(p, "ab"):
                pass
        fd, probe = tempfile.mkstemp(dir=_real(p).parent, prefix=f".{p.name}.", suffix=".check")
        os.close(fd)
        os.unlink(probe)
    except OSError as err:
        raise ConfigError(f"{what} {p}: cannot write ({_reason(err)})") from None
    return p


def _same(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:  # one of them does not exist (yet): compare where they would be
        return os.path.realpath(a) == os.path.realpath(b)


def refuse_output_onto_inputs(
    outputs: dict[str, str | Path], inputs: dict[str, str | Path]
) -> None:
    """Refuse an output that is the same file as an input (or as another output): compared
    by :func:`os.path.samefile` (a symlink or a hard link to the input is the input) or, for a
    file that does not exist yet, by its resolved path.  Keys are the options' names."""
    seen: list[tuple[str, Path]] = []
    for name, out in outputs.items():
        o = Path(out)
        for iname, inp in inputs.items():
            i = Path(inp)
            if i.is_file() and _same(o, i):
                raise ConfigError(
                    f"{name} {o} is the same file as the input {iname} {i}; writing it would "
                    "destroy the input: name another output file"
                )
        for oname, other in seen:
            if _same(o, other):
                raise ConfigError(f"{name} {o} is the same file as {oname} {other}; name two files")
        seen.append((name, o))


def _real(p: Path) -> Path:
    """Where a write to ``p`` lands: through a symlink to its target (the link is kept)."""
    return Path(os.path.realpath(p)) if p.is_symlink() else p


def _mode_for(target: Path) -> int:
    """An existing file keeps its permission bits; a new one gets 0o666 less the umask."""
    try:
        return stat.S_IMODE(os.stat(target).st_mode)
    except OSError:
        mask = os.umask(0o022)
        os.umask(mask)
        return 0o666 & ~mask


def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary file beside ``path`` (same folder, same extension) for a writer that takes
    a file name (matplotlib's ``savefig``, ``scipy.io.savemat``, a compiler's ``-o``).

    When the block ends normally the file is flushed to disk (fsync) and renamed over
    ``path`` in one step, so a reader — or a ``kill -9`` at any moment — sees the old file or
    the complete new one, never a torn one.  When the block raises (an error, Ctrl-C, a
    signal) the temporary file is removed and ``path`` is left as it was.  A symlink at
    ``path`` is written through (its target replaced, the link kept).
    """
    target = _real(Path(path))
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(
        dir=target.parent, prefix=f".{target.name}.", suffix=f".tmp{target.suffix}"
    )
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        os.chmod(tmp, _mode_for(target))
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, target)
    except BaseException as err:
        try:
            tmp.unlink()
        except OSError:
            pass
        if isinstance(err, OSError) and err.errno is not None:
            # the message names the user's file, not the temporary one (disk full, EIO)
            raise OSError(err.errno, err.strerror, str(path)) from None
        raise
    _fsync_dir(target.parent)


@contextmanager
def atomic_output(
    path: str | Path, mode: str = "w", *, encoding: str | None = "utf-8", newline: str | None = None
) -> Iterator[IO[Any]]:
    """An open file (``mode`` ``"w"`` text or ``"wb"`` binary) on :func:`atomic_path`'s
    temporary file: renamed over ``path`` when the block ends normally, removed otherwise."""
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_output mode must be 'w' or 'wb', got {mode!r}")
    with atomic_path(path) as tmp:
        if mode == "wb":
            fh = open(tmp, "wb")
        else:
            fh = open(tmp, "w", encoding=encoding, newline=newline)
        with fh:
            yield fh
            fh.flush()


def write_text_atomic(path: str | Path, text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` through :func:`atomic_output`."""
    with atomic_output(path, "w", encoding=encoding) as fh:
        fh.write(text)
    return Path(path)


def write_bytes_atomic(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` through :func:`atomic_output`."""
    with atomic_output(path, "wb") as fh:
        fh.write(data)
    return Path(path)


def save_figure_atomic(fig: Any, path: str | Path, **kw: Any) -> Path:
    """``fig.savefig`` to ``path`` through :func:`atomic_path` (the format from ``path``'s
    extension, as the temporary file's name does not end in it alone)."""
    p = Path(path)
    fmt = p.suffix.lstrip(".").lower() or None
    with atomic_path(p) as tmp:
        fig.savefig(tmp, format=fmt, **kw)
    return p


def savemat_atomic(path: str | Path, data: dict[str, Any], **kw: Any) -> Path:
    """``scipy.io.savemat`` to ``path`` through :func:`atomic_output` (binary)."""
    from scipy.io import savemat

    with atomic_output(path, "wb") as fh:
        savemat(fh, data, **kw)
    return Path(path)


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
    "atomic_output",
    "atomic_path",
    "check_regular_file",
    "check_writable_dir",
    "check_writable_output",
    "describe_os_error",
    "loads_toml",
    "read_bounded_text",
    "read_toml",
    "refuse_output_onto_inputs",
    "save_figure_atomic",
    "savemat_atomic",
    "write_bytes_atomic",
    "write_text_atomic",
]
