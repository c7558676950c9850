"""``njit`` for the scalar physics primitives: numba's when installed, else plain Python."""

from __future__ import annotations

try:  # pragma: no cover - exercised by the environment, not by a test
    from numba import njit

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover
    HAVE_NUMBA = False

    def njit(*args, **kwargs):
        if args and callable(args[0]):
            return args[0]
        return lambda f: f


__all__ = ["HAVE_NUMBA", "njit"]
