"""One set of defaults (issues 13, 28): vsatctl.loop.resolve_loop maps the profile's [loop]
onto the loop options under the ones given (rules in its docstring); sim/defaults.py the run's
duration."""

import dataclasses

import numpy as np
import pytest

from vsatctl import load_profile
from vsatctl.control import TrajectorySpec
from vsatctl.control.scurve import SCurveTrajectory
from vsatctl.loop import resolve_loop, section_options
from vsatctl.sim import Simulator
from vsatctl.sim.run.defaults import auto_duration_s, planned_move_s
from vsatctl.sim.run.options import scenario_from_options
from vsatctl.sim.run.scenario import Scenario

PROFILE = load_profile()


def test_the_builtin_loop_as_options_is_the_profiles_loop():
    from vsatctl import ElevationLinkage

    sc = scenario_from_options({}, ElevationLinkage(PROFILE))
    f = resolve_loop(PROFILE).scenario_fields()
    assert (sc.controller, sc.trajectory, sc.plant, sc.effects) == (
        f["controller"], f["trajectory"], f["plant"], f["effects"]
    )  # fmt: skip


def test_overrides_drop_what_they_replace():
    d = section_options(PROFILE.loop, {"controller": "pid"})
    assert "kp" not in d and "ki" not in d  # another kind: its own thesis gains
    assert "vmax" not in section_options(PROFILE.loop, {"trajectory": "none"})
    ideal = section_options(PROFILE.loop, {"ideal": True})
    assert "gravity" not in ideal and "saturation" not in ideal and ideal["correction"] == 1.5
    assert resolve_loop(PROFILE, "bare").controller.kp == 2.4  # none of the profile's loop
    assert resolve_loop(PROFILE, "profile", {"kp": 3.0}).controller.kp == 3.0


def test_the_planned_move_and_the_default_duration():
    # the thesis's trapezoid, 3000 BITS at V = A = D = 350: 3000/350 + 350/700 + 350/700 =
    # 9.571 s; + 5 s settle window
    sc = Scenario(1000, 4000, trajectory=TrajectorySpec(350, 350))
    assert abs(planned_move_s(sc) - (3000 / 350 + 1.0)) < 1e-12
    assert abs(auto_duration_s(sc) - (3000 / 350 + 6.0)) < 1e-12
    # 40 BITS is a triangle: 2 sqrt(40 / 350) = 0.676 s
    short = sc.replace(target_bits=1040.0)
    assert abs(planned_move_s(short) - 2 * (40 / 350) ** 0.5) < 1e-12
    assert planned_move_s(sc.replace(trajectory=None)) == 0.0
    # the profile's S-curve without its speed cap (500 up, 540 down, A 2000, window N T =
    # 0.25 s) and MZV shaper (0.30 s at 16 rad/s, T = 0.01 s): D/V + V/A + N T + 0.30 =
    # 6 + 0.25 + 0.25 + 0.30
    prof = Scenario.from_loop(resolve_loop(PROFILE), start_bits=1000, target_bits=4000)
    prof = prof.replace(trajectory=dataclasses.replace(prof.trajectory, speed_margin=None))
    assert planned_move_s(prof) == pytest.approx(6.80, abs=1e-12)
    down = prof.replace(start_bits=4000.0, target_bits=1000.0)
    assert planned_move_s(down) == pytest.approx(3000 / 540 + 540 / 2000 + 0.25 + 0.30)
    # and within 2 periods of the generator's own run (shaper aside)
    tr = prof.trajectory.scurve()
    for d in (1, 40, 100, 3000):
        gen = SCurveTrajectory(tr).duration_s(1000, 1000 + d)
        assert abs(planned_move_s(prof.replace(target_bits=1000.0 + d)) - 0.30 - gen) <= 0.02


@pytest.mark.parametrize("start, target", [(1000, 4000), (4000, 1000), (159, 7546),
                                           (7546, 159), (7400, 6900), (1000, 1100)])  # fmt: skip
def test_the_capped_plan_ends_when_the_reference_arrives(start, target):
    """Planned 20 % below the top speed along the travel (the profile's speed_margin): the
    planned time (the harmonic mean of the capped speed over the move) is within 0.06 s of
    the shaped reference's arrival in the kernel (measured: 0.00-0.05 s)."""
    sc = Scenario.from_loop(resolve_loop(PROFILE), start_bits=start, target_bits=target)
    r = Simulator(PROFILE).run_until_settled(sc)
    off = np.flatnonzero(np.abs(np.asarray(r.desired_bits) - target) > 1e-6)
    arrived_s = (off[-1] + 1) * 0.01
    assert planned_move_s(sc, 0.01, PROFILE) == pytest.approx(arrived_s, abs=0.06)
