"""The compiled-block helpers the control blocks use: :func:`vsatctl._jit.njit` (one
definition for the whole package) and the firmware's rounding from :mod:`.fixedpoint`."""

from __future__ import annotations

from .._jit import HAVE_NUMBA, njit
from .fixedpoint import round_half_away

#: C's lround (halves away from zero), callable from compiled primitives
round_fw = round_half_away

__all__ = ["HAVE_NUMBA", "njit", "round_fw"]
