"""numba's ``njit`` for the scalar step primitives of the control blocks, with the same
no-numba fallback as :mod:`vsatctl.sim.kernel` (plain Python, same results), and the
firmware's rounding compiled from its one definition in :mod:`.fixedpoint`."""

from __future__ import annotations

from .fixedpoint import round_half_away

try:  # pragma: no cover - exercised by the environment, not by a test
    from numba import njit

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover
    HAVE_NUMBA = False

    def njit(*args, **kwargs):
        if args and callable(args[0]):
            return args[0]
        return lambda f: f


#: C's lround (halves away from zero), callable from compiled primitives
round_fw = njit(cache=True)(round_half_away)
