"""``njit`` for the scalar physics primitives: the package's one definition."""

from __future__ import annotations

from .._jit import HAVE_NUMBA, njit

__all__ = ["HAVE_NUMBA", "njit"]
