"""The potential energy of the elevation axis from the forward kinematics, for the proofs.

Independent of the simulator's terms (plant.body): the heights come from linkage_math's
angle form of the kinematics (acos/atan2), not from the trigonometry-free pose, and nothing
here is differentiated by hand; the tests difference it to check gravity (-dU/dx), the load
forces and the energy balance of a free swing.
"""

import numpy as np

from vsatctl import linkage_math as lm
from vsatctl.plant.params import G_M_S2, AxisParams


def heights_m(dyn, stroke_m):
    """Heights above the elevation axis [m] at ``stroke_m`` of the profile of ``dyn`` (a
    NonlinearDynamics): (Ma's, at Ra on the crank body, vertical at x_m0; Mm's, at the
    actuator-crank joint (LR + x) e^(j thetaA) from the actuator pivot, which lies C2 below
    the axis; sin(elevation), the height of a point load per metre of lever, negated)."""
    g = dyn.linkage.geometry
    xs = np.asarray(stroke_m, dtype=float)
    th1 = lm.crank_angle_rad(g, xs)
    tha = lm.coupler_angle_rad(g, th1)
    ref = lm.crank_angle_rad(g, dyn.profile.linkage.lumped_mass_stroke_m)
    ra = AxisParams.from_profile(dyn.profile, dyn.linkage).antenna_radius_m
    y_a = ra * np.sin(th1 + 0.5 * np.pi - ref)
    y_m = (g.actuator_chassis_m + xs) * np.sin(tha) - g.c2
    return y_a, y_m, np.sin(lm.elevation_from_stroke_rad(g, xs))


def potential_energy_j(dyn, stroke_m, load_kg=0.0, lever_m=0.0):
    """U(x) [J] of the lumped masses and an added point load ``load_kg`` at ``lever_m``
    behind the reflector along the boresight (height -lever sin(elevation))."""
    ax = AxisParams.from_profile(dyn.profile, dyn.linkage)
    y_a, y_m, s_el = heights_m(dyn, stroke_m)
    return G_M_S2 * (ax.antenna_mass_kg * y_a + ax.moving_mass_kg * y_m - load_kg * lever_m * s_el)
