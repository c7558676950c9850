"""How every command ends: signals, a closed pipe, closed or narrow standard streams.

:func:`vsatctl.cli.main.main` calls :func:`prepare` first, runs the command inside
:func:`signals` and ends with :func:`flush_stdout`.  A command's own code never deals with
these: :func:`vsatctl.cli.outputs.guard` turns a ``KeyboardInterrupt`` (Ctrl-C, or SIGTERM /
SIGHUP raised as :class:`Interrupted`) or a ``BrokenPipeError`` inside a command into an
:class:`Escape`, which typer does not catch (it would print nothing and exit 130, or exit 1 on
a closed pipe).  An output being written when the signal came is left as it was: the atomic
writer (:mod:`vsatctl.fileio`) removes its temporary file on the way out.
"""

from __future__ import annotations

import os
import signal
import sys
from collections.abc import Iterator
from contextlib import contextmanager

#: the signals that end a command cleanly; exit status 128 + the signal's number
SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class Interrupted(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised where the program is, like Ctrl-C's KeyboardInterrupt (so
    every ``finally`` and ``except KeyboardInterrupt`` runs: a recording is kept, a
    temporary file removed)."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


class Escape(BaseException):  # noqa: N818 - not an error: the way out of typer
    """The command ends now with ``code`` and, unless None, one line on stderr."""

    def __init__(self, code: int, message: str | None = None, *, broken_pipe: bool = False):
        super().__init__(code, message)
        self.code = code
        self.message = message
        self.broken_pipe = broken_pipe

    @classmethod
    def from_interrupt(cls, err: BaseException | None) -> Escape:
        signum = getattr(err, "signum", None) or pending() or signal.SIGINT
        name = signal.Signals(signum).name
        note = getattr(err, "note", None)  # what the command kept (record's partial log)
        return cls(
            128 + int(signum), f"vsatctl: interrupted ({name})" + (f"; {note}" if note else "")
        )

    @classmethod
    def closed_pipe(cls) -> Escape:
        return cls(0, broken_pipe=True)

    def finish(self) -> int:
        if self.broken_pipe:
            silence_stdout()
        if self.message:
            try:
                print(self.message, file=sys.stderr, flush=True)
            except (OSError, ValueError, AttributeError):
                pass
        return self.code


def silence_stdout() -> None:
    """Point stdout at /dev/null: the reader is gone, and the interpreter's last flush must
    not print 'Exception ignored ... BrokenPipeError'."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):
        pass


def _fd_open(fd: int) -> bool:
    try:
        os.fstat(fd)
        return True
    except OSError:
        return False


def prepare() -> int | None:
    """Set up the process for a command; an exit status when it must not run.

    * stdout closed (``>&-``): refused with one line and exit 2 — the next file opened would
      get descriptor 1 and the command's printing would land in it.
    * stdout and stderr write a character their encoding lacks (``PYTHONIOENCODING=ascii``,
      a profile named in Latin letters with accents) as a backslash escape, never an error.
    * ``MPLBACKEND``: figures are files drawn with Agg; any other value (even an unknown one,
      which would stop matplotlib's import) is replaced by Agg for this process.
    """
    if sys.stderr is None or not _fd_open(2) and _is_real(sys.stderr):
        sys.stderr = open(os.devnull, "w")  # noqa: SIM115 - for the process's lifetime
    if sys.stdout is None or not _fd_open(1) and _is_real(sys.stdout):
        print(
            "vsatctl: error: stdout is closed; redirect it (>/dev/null, >FILE) instead of "
            "closing it",
            file=sys.stderr,
        )
        return 2
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.reconfigure(errors="backslashreplace")
        except (AttributeError, ValueError, OSError):
            pass
    if os.environ.get("MPLBACKEND", "agg").lower() != "agg":
        os.environ["MPLBACKEND"] = "agg"
    return None


def _is_real(stream) -> bool:
    """A stream on a file descriptor of this process (not a test's capture)."""
    try:
        return stream.fileno() in (1, 2)
    except (AttributeError, ValueError, OSError):
        return False


#: the signals received while a command ran (the last one decides the exit status)
_received: list[int] = []


def pending() -> int | None:
    """The last signal received, or None: an interrupt whose exception was swallowed where
    Python cannot raise it (a ctypes callback inside numba's compiler, typer's parsing) still
    ends the command with its status."""
    return _received[-1] if _received else None


def _raise(signum, _frame):
    _received.append(signum)
    raise Interrupted(signum)


def _unraisable(hook):
    """An :class:`Interrupted` that could not be raised is remembered (:func:`pending`), not
    printed as 'Exception ignored ...' with its traceback."""

    def quiet(unraisable) -> None:
        if not isinstance(unraisable.exc_value, Interrupted):
            hook(unraisable)

    return quiet


@contextmanager
def signals() -> Iterator[None]:
    """SIGINT, SIGTERM and SIGHUP raise :class:`Interrupted` (a KeyboardInterrupt) while the
    block runs; a signal the parent ignored (``nohup``, a shell's background
    job) stays ignored."""
    old = {}
    _received.clear()
    for sig in SIGNALS:
        try:
            current = signal.getsignal(sig)
            if sig == signal.SIGINT:
                if current is not signal.default_int_handler:
                    continue
            elif current is not signal.SIG_DFL:
                continue
            old[sig] = signal.signal(sig, _raise)
        except (ValueError, OSError):  # not the main thread
            continue
    hook = sys.unraisablehook
    sys.unraisablehook = _unraisable(hook)
    try:
        yield
    finally:
        sys.unraisablehook = hook
        for sig, handler in old.items():
            try:
                signal.signal(sig, handler)
            except (ValueError, OSError):
                pass


def flush_stdout(code: int) -> int:
    """Flush stdout before the interpreter does; a reader gone by then is not an error."""
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        silence_stdout()
    except (OSError, ValueError, AttributeError):
        pass
    return code
