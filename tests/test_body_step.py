"""plant.body.advance_body's first branch (a moving body still moving the same way at the end of
the step, taken before the general loop) against the general loop alone: bit for bit."""

import math
import struct

from hypothesis import given, settings
from hypothesis import strategies as st

from vsatctl.plant.body import advance_body


def general_loop(x, v, mass, damping, force, dt, bu, bd, cu, visc, cd, sticky, decay_dt):
    """The body advance without its first branch (the form before it): the oracle."""
    b = damping + visc
    rate = b / mass
    t_left = dt
    for _ in range(4):
        if v == 0.0:
            if sticky and bd <= force <= bu:
                return x, 0.0
            if force == 0.0:
                return x, 0.0
            sgn = 1.0 if force > 0.0 else -1.0
            if (force - sgn * (cu if sgn > 0 else cd)) * sgn <= 0.0:
                return x, 0.0
        else:
            sgn = 1.0 if v > 0.0 else -1.0
        f_net = force - sgn * (cu if sgn > 0 else cd)
        v_inf = f_net / b
        decay = decay_dt if t_left == dt else math.exp(-rate * t_left)
        v_end = v_inf + (v - v_inf) * decay
        if v_end * sgn >= 0.0 or not sticky:
            x += v_inf * t_left + (v - v_inf) * (1.0 - decay) / rate
            return x, v_end
        t_zero = -math.log(v_inf / (v_inf - v)) / rate
        x += v_inf * t_zero + (v - v_inf) * (1.0 - math.exp(-rate * t_zero)) / rate
        v = 0.0
        t_left -= t_zero
        if t_left <= 1e-12:
            break
    return x, v


speed = st.one_of(st.just(0.0), st.floats(-0.02, 0.02, allow_subnormal=False))


@settings(max_examples=3000, deadline=None)
@given(
    x=st.floats(0.0, 0.2),
    v=speed,
    mass=st.floats(50.0, 5000.0),
    damping=st.floats(100.0, 20000.0),
    force=st.floats(-3000.0, 3000.0),
    dt=st.sampled_from([1e-3, 1e-4, 0.01]),
    band=st.tuples(st.floats(0.0, 300.0), st.floats(0.0, 300.0)),
    kinetic=st.tuples(st.floats(0.0, 200.0), st.floats(0.0, 200.0)),
    visc=st.floats(0.0, 500.0),
    sticky=st.booleans(),
)
def test_the_first_branch_changes_no_bit(x, v, mass, damping, force, dt, band, kinetic, visc,
                                         sticky):  # fmt: skip
    decay = math.exp(-((damping + visc) / mass) * dt)
    args = (x, v, mass, damping, force, dt, band[0], -band[1], kinetic[0], visc, kinetic[1],
            sticky, decay)  # fmt: skip
    want = struct.pack("dd", *general_loop(*args))
    assert struct.pack("dd", *advance_body(*args)) == want  # compiled
    plain = getattr(advance_body, "py_func", advance_body)
    assert struct.pack("dd", *plain(*args)) == want  # plain Python too
