"""control._state.state_view: a named, documented, read-only float view of a state array."""

import numpy as np
import pytest

from vsatctl.control._state import state_view


class _Block:
    x = state_view(1, "The second element.")
    y = state_view(0, "The first element of _other.", "_other")

    def __init__(self):
        self._s = np.array([1.0, 2.5])
        self._other = np.array([-3.0])


def test_state_view_reads_floats_and_is_read_only():
    b = _Block()
    assert b.x == 2.5 and type(b.x) is float and b.y == -3.0
    b._s[1] = 4.0
    assert b.x == 4.0
    assert _Block.x.__doc__ == "The second element."
    with pytest.raises(AttributeError):
        b.x = 1.0
