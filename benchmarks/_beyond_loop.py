"""Prototype wiring of the issue-14 blocks into today's reference engine, for the benchmark.

Until engineer A's shared kernel calls the step primitives, this module substitutes the
:class:`~vsatctl.sim.engine.ClosedLoop`'s trajectory and controller objects (duck typing, no
change to sim/): the reference passes through the S-curve (or the trapezoid) and the shaper,
the controller adds the feed-forward of the shaped reference's velocity and acceleration and
updates its integrator with the anti-windup rule after saturating at +/-u_max.  The engine then
rounds to integer PWM, saturates, delays and drives the plant as it always does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vsatctl.control.antiwindup import AntiWindupSpec, pi_step
from vsatctl.control.feedforward import FeedForwardSpec, feedforward_step
from vsatctl.control.scurve import SCurveSpec, SCurveTrajectory
from vsatctl.control.shaper import InputShaper, ShaperSpec
from vsatctl.control.trajectory import TrajectorySpec, TrapezoidTrajectory
from vsatctl.plant.effects import HardwareEffects
from vsatctl.sim.engine import Simulator
from vsatctl.sim.scenario import Scenario


class _Reference:
    """Trajectory (S-curve or trapezoid) -> shaper, with the shaped velocity/acceleration."""

    def __init__(self, traj, shaper: ShaperSpec | None, dt_s: float):
        self.traj, self.dt = traj, dt_s
        self.sh = None if shaper is None else [InputShaper(shaper, dt_s) for _ in range(3)]
        self.spec = TrajectorySpec()  # for ClosedLoop.stop (unused here)
        self.velocity = self.acceleration = 0.0
        self.position = 0.0

    def reset(self, start, target):
        self.traj.reset(start, target)
        if self.sh:
            self.sh[0].reset(start)
            self.sh[1].reset(0.0)
            self.sh[2].reset(0.0)
        self.position, self._n_after = float(start), 0

    @property
    def done(self):
        return self.traj.done and (self.sh is None or self._n_after > self.sh[0].taps[-1])

    def step(self):
        p = self.traj.step()
        v, a = self.traj.velocity, self.traj.acceleration
        if self.sh:
            p, v, a = self.sh[0].step(p), self.sh[1].step(v), self.sh[2].step(a)
            self._n_after = self._n_after + 1 if self.traj.done else 0
        self.position, self.velocity, self.acceleration = p, v, a
        return p


class _Controller:
    """PI + feed-forward + anti-windup through the step primitives."""

    def __init__(self, kp, ki, dt_s, ref, ff: FeedForwardSpec, aw: AntiWindupSpec, u_max):
        self.ref, self.kp, self.kit, self.u_max = ref, kp, ki * dt_s, u_max
        self.ffc = ff.coefficients()
        self.aw = aw.parameters(kp, ki, dt_s, u_max)
        self.state = np.zeros(2)

    def reset(self):
        self.state[:] = 0.0

    @property
    def acc(self):
        return float(self.state[0])

    def step(self, e):
        uff = feedforward_step(self.ref.velocity, self.ref.acceleration, *self.ffc, False)
        return float(pi_step(self.state, e, uff, self.kp, self.kit, self.u_max, *self.aw, False))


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


@dataclass(frozen=True)
class Move:
    settling_abs_s: float
    overshoot_deg: float
    final_error_bits: float
    feedhorn_residual_mm: float
    planned_s: float


def run_move(
    loop: Loop,
    start,
    target,
    *,
    plant="actuator",
    band_deg=0.05,
    duration_s=15.0,
    effects: HardwareEffects | None = None,
    sim: Simulator | None = None,
) -> Move:
    sim = sim or Simulator()
    prof = sim.profile
    fx = effects or HardwareEffects(correction=1.5, delay=True)
    sc = Scenario.tuned(start, target, plant=plant, effects=fx, duration_s=duration_s)
    cl = sim.loop(sc)
    dt = cl.T
    if loop.trajectory == "scurve":
        traj = SCurveTrajectory(
            SCurveSpec(loop.vmax, loop.accel, loop.jerk, vmax_down_bits_s=loop.vmax_down), dt
        )
    else:
        traj = TrapezoidTrajectory(TrajectorySpec(loop.vmax, loop.accel), dt)
    kw = {} if loop.shaper_zeta is None else {"zeta": loop.shaper_zeta}
    shp = None if loop.shaper is None else ShaperSpec.from_profile(prof, loop.shaper, **kw)
    ref = _Reference(traj, shp, dt)
    ref.reset(start, target)
    # dead-zone compensation only where there is a dead zone (else it is a force step)
    ff = FeedForwardSpec.from_profile(
        prof, gain=loop.feedforward, correction=fx.correction, deadzone_compensation=fx.deadzone
    )
    aw = AntiWindupSpec(loop.anti_windup)
    cl.trajectory = ref
    cl.controller = _Controller(loop.kp, loop.ki, dt, ref, ff, aw, cl.p.u_max_bits)
    n = int(round(duration_s / dt)) + 1
    t, pos, defl = np.empty(n), np.empty(n), np.empty(n)
    plan_end = math.nan
    for k in range(n):
        s = cl.step()
        t[k], pos[k], defl[k] = s.time_s, s.position_bits, s.feedhorn_deflection_mm
        if math.isnan(plan_end) and ref.done:
            plan_end = s.time_s
    lk = sim.linkage
    el = lk.elevation_from_bits(np.clip(pos, 0, 8191), limits="mechanical")
    el_t = float(lk.elevation_from_bits(target))
    err = el - el_t
    out = np.flatnonzero(np.abs(err) > band_deg)
    settle = math.nan if out.size and out[-1] == n - 1 else (t[out[-1] + 1] if out.size else 0.0)
    sgn = 1.0 if target > start else -1.0
    over = max(0.0, float(np.max(sgn * err)))
    win = (t >= plan_end) & (t <= plan_end + 3.0)
    resid = float(np.abs(defl[win]).max()) if win.any() else math.nan
    return Move(float(settle), over, float(target - pos[-1]), resid, float(plan_end))
