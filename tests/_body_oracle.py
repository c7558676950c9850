"""Test oracle: the body advance on the Lagrange terms, as the kernel is expected to do it.

Over one plant sub-step the mass M(x), the external force Q(x) (gravity, loads, wind), the
damping B(x) and the velocity-squared force -1/2 M'(x) v^2 are frozen at the step's start, and
M v' = F - B v - sgn(v) f is solved exactly (exponential), stopping exactly where v reaches 0;
the friction band comes from plant.friction.effective_band.
"""

import math

from vsatctl.plant import lagrange as L
from vsatctl.plant.friction import effective_band


def advance(x, v, drive, dt, prm, band, hold, locking):
    """Exact solution of M v' = F - B v - s f over dt with M, B, F frozen; stops exactly."""
    mass, dmass, ext, damp = L.axis_terms(x, prm, True, 0.0, 0.0, 0.0)
    up, down = effective_band(ext, band[0], band[1], hold, locking)
    force = drive + ext - 0.5 * dmass * v * v
    if v == 0.0:
        if down <= force <= up:
            return x, 0.0
        sgn = 1.0 if force > 0 else -1.0
    else:
        sgn = 1.0 if v > 0 else -1.0
    f_net = force - (up if sgn > 0 else down)
    rate, v_inf = damp / mass, f_net / damp
    decay = math.exp(-rate * dt)
    v_end = v_inf + (v - v_inf) * decay
    if v_end * sgn < 0.0:  # stops inside the step
        t0 = -math.log(v_inf / (v_inf - v)) / rate
        return x + v_inf * t0 + (v - v_inf) * (1 - math.exp(-rate * t0)) / rate, 0.0
    return x + v_inf * dt + (v - v_inf) * (1 - decay) / rate, v_end
