"""numba's ``njit`` for the scalar blocks of the closed loop, or plain Python without numba.

Every block of the closed-loop step (plant body, pose, controllers, filters, trajectory,
drive chain, metrics) is a scalar function compiled with :func:`njit`; the batch kernel calls
them in its loop and the Python classes call the same compiled functions one value at a time.
Without numba the same functions run as plain Python (slowly, with the same results).
"""

from __future__ import annotations

try:  # pragma: no cover - exercised by the environment, not by a test
    from numba import njit as _numba_njit

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover
    HAVE_NUMBA = False
    _numba_njit = None


def njit(fn=None, **kwargs):
    """``numba.njit(cache=True, nogil=True)`` (or the function itself without numba)."""

    def wrap(f):
        if _numba_njit is None:  # pragma: no cover
            return f
        return _numba_njit(**{"cache": True, "nogil": True, **kwargs})(f)

    return wrap(fn) if fn is not None else wrap


__all__ = ["HAVE_NUMBA", "njit"]
