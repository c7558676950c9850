"""One move of an issue-14 loop on the shared closed-loop step, judged as the issue judges it.

The loop is an ordinary :class:`~vsatctl.sim.run.scenario.Scenario` (the blocks are in the kernel:
``ControllerSpec(feedforward=, anti_windup=)``, ``TrajectorySpec(shape="scurve", jerk_bits_s3=)``
and ``Scenario(shaper=)``), run by :meth:`Simulator.run`, so the figures are those of
``vsatctl simulate``.  The move is judged in degrees: ``settling_abs_s`` is the first time
after which the pointing error (elevation of the reading minus the target's) stays within the
band, the overshoot is the largest excursion beyond the target, the feedhorn residual the
largest |tip deflection| over 3 s after the planned move (the shaped reference's end).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vsatctl.control import ControllerSpec, TrajectorySpec
from vsatctl.control.shaper import ShaperSpec
from vsatctl.plant.effects import HardwareEffects
from vsatctl.sim.run.bound import move_bound
from vsatctl.sim.run.engine import Simulator
from vsatctl.sim.run.scenario import Scenario


@dataclass(frozen=True)
class Loop:
    kp: float = 2.4
    ki: float = 5.0
    feedforward: float = 0.0
    anti_windup: str = "none"
    trajectory: str = "trapezoid"  # or scurve
    vmax: float = 350.0
    vmax_down: float | None = None
    accel: float = 350.0
    jerk: float = 3500.0
    shaper: str | None = None
    shaper_zeta: float | None = None  # None: the profile's feedhorn zeta (at rest)
    label: str = ""
    governor_bits: float | None = None  # the S-curve's following-error governor (None: off)
    governor_decel: float | None = None

    def scenario(self, start, target, *, plant, effects, duration_s, profile) -> Scenario:
        ctrl = ControllerSpec("pi", kp=self.kp, ki=self.ki, feedforward=self.feedforward,
                              anti_windup=self.anti_windup)  # fmt: skip
        if self.trajectory == "scurve":
            tr = TrajectorySpec(self.vmax, self.accel, shape="scurve", jerk_bits_s3=self.jerk,
                                vmax_down_bits_s=self.vmax_down,
                                governor_bits=self.governor_bits,
                                governor_decel_bits_s2=self.governor_decel)  # fmt: skip
        else:
            tr = TrajectorySpec(self.vmax, self.accel)
        kw = {} if self.shaper_zeta is None else {"zeta": self.shaper_zeta}
        shp = None if self.shaper is None else ShaperSpec.from_profile(profile, self.shaper, **kw)
        return Scenario(float(start), float(target), ctrl, tr, plant=plant, effects=effects,
                        duration_s=duration_s, shaper=shp)  # fmt: skip


@dataclass(frozen=True)
class Move:
    settling_abs_s: float
    overshoot_deg: float
    final_error_bits: float
    feedhorn_residual_mm: float
    planned_s: float
    time_optimal_s: float

    @property
    def time_ratio(self) -> float:
        return self.settling_abs_s / self.time_optimal_s


def run_move(
    loop: Loop,
    start,
    target,
    *,
    plant="nonlinear",
    band_deg=0.05,
    duration_s=15.0,
    effects: HardwareEffects | None = None,
    sim: Simulator | None = None,
) -> Move:
    sim = sim or Simulator()
    fx = effects or HardwareEffects(correction=1.5, delay=True)
    sc = loop.scenario(start, target, plant=plant, effects=fx, duration_s=duration_s,
                       profile=sim.profile)  # fmt: skip
    res = sim.run(sc)
    t, pos = res.time_s, res.position_bits
    lk = sim.linkage
    el = lk.elevation_from_bits(np.clip(pos, 0, 8191), limits="mechanical")
    err = el - float(lk.elevation_from_bits(target))
    out = np.flatnonzero(np.abs(err) > band_deg)
    n = t.size
    settle = math.nan if out.size and out[-1] == n - 1 else (t[out[-1] + 1] if out.size else 0.0)
    sgn = 1.0 if target > start else -1.0
    over = max(0.0, float(np.max(sgn * err)))
    moving = np.flatnonzero(res.desired_bits != res.desired_bits[-1])
    plan_end = float(t[moving[-1] + 1]) if moving.size else 0.0
    win = (t >= plan_end) & (t <= plan_end + 3.0)
    resid = float(np.abs(res.feedhorn_deflection_mm[win]).max()) if win.any() else math.nan
    return Move(float(settle), over, float(target - pos[-1]), resid, plan_end,
                move_bound(sc, sim.profile, band_deg=band_deg).band_s)  # fmt: skip
