"""The issue-14 step primitives compiled by numba equal their plain-Python form bit for bit
(the no-numba fallback runs the same code), over random inputs."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vsatctl import _jit
from vsatctl.control.antiwindup import integrator_update, pi_step
from vsatctl.control.feedforward import feedforward_step
from vsatctl.control.scurve import scurve_reset, scurve_state, scurve_step
from vsatctl.control.shaper import ShaperSpec, shaper_state, shaper_step

pytestmark = pytest.mark.skipif(not _jit.HAVE_NUMBA, reason="numba not installed")
F = st.floats(-1e4, 1e4, allow_nan=False)


def _py(f):
    return f.py_func


@settings(max_examples=200, deadline=None)
@given(F, F, st.floats(0, 3), st.booleans())
def test_feedforward(v, a, k, fp):
    args = (v, a, 0.44, 0.02, 30.0, -15.0, round(k, 2), (100.0 if fp else 0.0, 100.0))
    assert feedforward_step(*args) == _py(feedforward_step)(*args)


@settings(max_examples=200, deadline=None)
@given(F, F, F, st.integers(0, 3), st.booleans())
def test_integrator_update(acc, e, u, mode, fp):
    sat = max(-255.0, min(255.0, u))
    if fp:  # the fixed point's inputs: x, e on the grid 1/10^4, u whole counts
        acc, e, u = round(acc * 1e4) / 1e4, round(e * 1e4) / 1e4, float(round(u))
        sat = max(-255.0, min(255.0, u))
    args = (acc, e, u, sat, mode, 5100.0 if mode else math.inf, 0.4, (100.0 if fp else 0.0, 100.0))
    assert integrator_update(*args) == _py(integrator_update)(*args)


@settings(max_examples=100, deadline=None)
@given(st.lists(F, min_size=1, max_size=30), st.integers(0, 3), st.booleans())
def test_pi_step(errors, mode, fp):
    s1, s2 = np.zeros(2), np.zeros(2)
    fx = (100.0 if fp else 0.0, 100.0)
    for e in errors:
        a = pi_step(s1, e, 10.0, 2.4, 0.05, 255.0, mode, 5100.0, 0.4, fx)
        b = _py(pi_step)(s2, e, 10.0, 2.4, 0.05, 255.0, mode, 5100.0, 0.4, fx)
        assert a == b and np.array_equal(s1, s2)


@settings(max_examples=20, deadline=None)
@given(st.floats(0, 8000), st.floats(-3000, 3000), st.booleans())
def test_scurve_step(start, dist, fp):
    s1, s2 = scurve_state(10), scurve_state(10)
    scurve_reset(s1, start, start + dist, fp)
    _py(scurve_reset)(s2, start, start + dist, fp)
    for _ in range(400):
        a = scurve_step(s1, 350.0, 380.0, 350.0, 0.01, fp)
        b = _py(scurve_step)(s2, 350.0, 380.0, 350.0, 0.01, fp)
        assert a == b
    assert np.array_equal(s1, s2)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(0, 8191), min_size=1, max_size=60), st.booleans())
def test_shaper_step(refs, fp):
    taps, amps = ShaperSpec("2hump-ei", fixed_point=fp).discrete(0.01)
    s1, s2 = shaper_state(int(taps[-1]), refs[0]), shaper_state(int(taps[-1]), refs[0])
    fx = (100.0 if fp else 0.0, 100.0)
    for r in refs:
        assert shaper_step(s1, r, taps, amps, fx) == _py(shaper_step)(s2, r, taps, amps, fx)
