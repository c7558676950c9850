"""numba's ``njit`` for the scalar blocks of the closed loop, or plain Python without numba.

Every block of the closed-loop step (plant body, pose, controllers, filters, trajectory,
drive chain, metrics) is a scalar function compiled with :func:`njit`; the batch kernel calls
them in its loop and the Python classes call the same compiled functions one value at a time.
Without numba the same functions run as plain Python (slowly, with the same results).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import time
from pathlib import Path

try:  # pragma: no cover - exercised by the environment, not by a test
    import numba
    from numba import njit as _numba_njit

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover
    HAVE_NUMBA = False
    _numba_njit = None

#: cache directories of other sources older than this are removed [s]
STALE_CACHE_S = 7 * 24 * 3600.0


def source_stamp() -> str:
    """A digest of the package's Python sources.  A compiled block inlines constants of other
    modules (the signal schema's column indices); numba's own cache check looks only at the
    block's own file, so after an edit elsewhere it would load stale machine code.  The cache
    lives in a directory named by this digest instead: any change to any source compiles
    afresh."""
    root = Path(__file__).parent
    h = hashlib.sha256()
    for p in sorted(root.rglob("*.py")):
        h.update(p.relative_to(root).as_posix().encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def _keyed_cache_dir() -> None:
    """Point numba's cache at ``~/.cache/vsatctl/numba/<source_stamp>`` (XDG_CACHE_HOME is
    honoured; a user's NUMBA_CACHE_DIR wins; an unwritable home leaves numba's default) and
    remove the directories of other sources not used for :data:`STALE_CACHE_S`."""
    if not HAVE_NUMBA or os.environ.get("NUMBA_CACHE_DIR"):
        return
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "vsatctl" / "numba"
    here = base / source_stamp()
    try:
        here.mkdir(parents=True, exist_ok=True)
        os.utime(here)
    except OSError:  # pragma: no cover - a read-only home
        return
    numba.config.CACHE_DIR = str(here)
    now = time.time()
    for other in base.iterdir():
        try:
            stale = other != here and now - other.stat().st_mtime > STALE_CACHE_S
        except OSError:  # pragma: no cover - another process removed it
            continue
        if stale:
            shutil.rmtree(other, ignore_errors=True)


_keyed_cache_dir()


def njit(fn=None, **kwargs):
    """``numba.njit(cache=True, nogil=True)`` (or the function itself without numba)."""

    def wrap(f):
        if _numba_njit is None:  # pragma: no cover
            return f
        return _numba_njit(**{"cache": True, "nogil": True, **kwargs})(f)

    return wrap(fn) if fn is not None else wrap


__all__ = ["HAVE_NUMBA", "STALE_CACHE_S", "njit", "source_stamp"]
