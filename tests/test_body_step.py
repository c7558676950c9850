"""plant.body.advance_body (its common step, a moving body still moving the same way at the end,
taken before the general loop) against the readable oracle's body advance (tests/oracle, the
general loop only): bit for bit, compiled and as plain Python."""

import math
import struct

from hypothesis import given, settings
from hypothesis import strategies as st

from oracle.base import Stiction
from oracle.base import advance_body as oracle_advance
from vsatctl.plant.body import advance_body

speed = st.one_of(st.just(0.0), st.floats(-0.02, 0.02, allow_subnormal=False))
friction = st.one_of(st.just(0.0), st.floats(0.0, 300.0))


@settings(max_examples=3000, deadline=None)
@given(
    x=st.floats(0.0, 0.2),
    v=speed,
    mass=st.floats(50.0, 5000.0),
    damping=st.floats(100.0, 20000.0),
    force=st.floats(-3000.0, 3000.0),
    dt=st.sampled_from([1e-3, 1e-4, 0.01]),
    band=st.tuples(friction, friction),
    kinetic=st.tuples(friction, friction),
    visc=st.one_of(st.just(0.0), st.floats(0.0, 500.0)),
)
def test_the_body_step_equals_the_oracle_bit_for_bit(x, v, mass, damping, force, dt, band,
                                                     kinetic, visc):  # fmt: skip
    stc = Stiction(band[0], -band[1], kinetic[0], visc, kinetic[1])
    want = struct.pack("dd", *oracle_advance(x, v, mass, damping, force, dt, stc))
    decay = math.exp(-((damping + visc) / mass) * dt)  # the kernel's plant_decay
    args = (x, v, mass, damping, force, dt, band[0], -band[1], kinetic[0], visc, kinetic[1],
            stc.any_friction, decay)  # fmt: skip
    assert struct.pack("dd", *advance_body(*args)) == want  # compiled
    plain = getattr(advance_body, "py_func", advance_body)
    assert struct.pack("dd", *plain(*args)) == want  # plain Python too
