"""The closed-loop simulator of one move (SPEC 5-7, 10).

Each controller period T: read the potentiometer (rounded to integer BITS), take the next
desired position from the trajectory generator (or the target), compute the controller output,
round to integer PWM and saturate, apply it (optionally one period late) through the current
limit and the feed-forward correction gain, and advance the plant over T under the frozen
forces: the exact solution for the actuator and linearised plants, 1 ms sub-steps for the
nonlinear and flexible ones.  Stiction, friction and the end stops act inside the plant step;
the actuator never passes its mechanical end (the lock is beyond it).

:class:`ClosedLoop` is that loop advanced one period at a time (the positioner daemon drives
it in real time); :meth:`Simulator.run` runs a whole :class:`Scenario` with it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vsatctl.kinematics import ElevationLinkage
from vsatctl.plant.wind import THESIS_COEFF_N_S2_M2, half_rho_cd_area
from vsatctl.profile import Profile, load_profile
from vsatctl.sim.run.result import SimResult
from vsatctl.sim.run.scenario import Scenario

from .base import Stiction
from .pid import FeedForwardTerm, IntegratorGuard, build_controller
from .plants import make_plant
from .result import step_metrics
from .trajectory import ReferenceShaper, SCurveGenerator, TrapezoidTrajectory

SUBSTEP_S = 0.001  # default plant step of the nonlinear and flexible models


def gravity_at_deadzone(plant, fx, profile) -> float:
    """Gravity on the actuator where the dead zone was measured, in the gravity mode of
    ``fx`` (what the measured dead zone includes besides friction)."""
    x_dz = profile.dynamics.deadzone_position_bits / plant.p.bits_per_m
    return plant.gravity_force_n(x_dz, fx.gravity)


def stiction_for(p, fx, g_dz: float = 0.0) -> Stiction:
    """Friction of the actuator body for the effects switched on.

    The dead zone (+30 / -15 bits, the input at which an uncompensated P loop stalls) is the
    friction band of the actuator: a stopped actuator breaks away outside it, and a moving one
    feels at least that friction in its direction (this is what makes it stall there); with the
    friction effect the coulomb force (eq. 3.25) is the floor and the viscous term adds.  Without
    the dead zone the coulomb force is a symmetric stiction.  In PWM bits times the applied
    force per bit (so the correction gain scales it like the drive).
    """
    f_bit = p.newtons_per_bit * fx.correction
    coulomb = p.coulomb_n if fx.friction else 0.0
    viscous = p.viscous_n_s_per_m if fx.friction else 0.0
    if fx.deadzone:
        # friction = the dead zone measured at a position minus the gravity there (SPEC 5)
        up, down = p.deadzone_up_bits * f_bit + g_dz, p.deadzone_down_bits * f_bit + g_dz
        return Stiction(up, down, max(up, coulomb), viscous, max(-down, coulomb))
    return Stiction(coulomb, -coulomb, coulomb, viscous)


@dataclass(frozen=True)
class LoopSample:
    """One controller period of the closed loop."""

    time_s: float
    desired_bits: float
    position_bits: float  # the potentiometer reading the controller used
    error_bits: float
    accumulated_error_bits: float
    u_calculated_bits: float
    u_applied_bits: float
    velocity_bits_s: float
    feedhorn_deflection_mm: float
    stroke_m: float
    saturated: bool
    stalled: bool


class ClosedLoop:
    """The elevation axis under closed-loop control, advanced one controller period per
    :meth:`step`.  Configured like a :class:`Scenario` (its start is the initial position).

    :meth:`command` starts a new move from where the axis is (the controller is reset, as the
    firmware starts a new control task); :meth:`stop` decelerates to rest with the trajectory's
    deceleration; :meth:`hold` keeps the current position.
    """

    def __init__(self, sim: Simulator, scenario: Scenario):
        sc = scenario
        sc.check_range(sim.linkage)
        self.sim, self.scenario = sim, sc
        prof = sim.profile
        fx = sc.effects
        self.plant = plant = make_plant(sc.plant, prof, sim.linkage)
        plant.moment_arm = prof.dynamics.moment_arm if fx.moment_arm is None else fx.moment_arm
        d = prof.disturbance
        plant.wind_mode = 0 if d.wind_model == "physical" else 1
        plant.wind_lever_m = d.wind_lever_m
        self.wind_q = half_rho_cd_area(prof) if plant.wind_mode == 0 else THESIS_COEFF_N_S2_M2
        p = self.plant.p
        self.p = p
        self.T = prof.controller.period_s
        if sc.plant_dt_s is not None:
            self.n_sub = max(1, int(round(self.T / sc.plant_dt_s)))
        else:
            self.n_sub = (
                1 if sc.plant in ("actuator", "linearized") else int(round(self.T / SUBSTEP_S))
            )
        self.h = self.T / self.n_sub
        self.controller = build_controller(
            sc.controller, self.T, scale=prof.controller.fixed_point_scale
        )
        self.controller.reset()
        fixed = sc.controller.fixed_point
        tr = sc.trajectory
        if tr is not None and tr.shape == "scurve":
            self.trajectory = SCurveGenerator(tr, self.T, fixed)
        else:
            self.trajectory = TrapezoidTrajectory(tr, self.T, fixed_point=fixed) if tr else None
        self.shaper = None if sc.shaper is None else ReferenceShaper(sc.shaper, self.T, fixed)
        self._beyond_blocks(prof, sc, p)
        fx, dist = sc.effects, sc.disturbances
        self.fx, self.dist = fx, dist
        self.f_bit = p.newtons_per_bit * fx.correction
        g_dz = gravity_at_deadzone(plant, fx, prof) if fx.deadzone else 0.0
        self.stiction = stiction_for(p, fx, g_dz)
        back = prof.dynamics.back_drivable if fx.back_drivable is None else fx.back_drivable
        self.self_locking = not back and self.stiction.any_friction
        self.holding_n = prof.dynamics.holding_force_n
        self.dmass = 0.0
        self.i_lim_bits = p.current_max_a / p.amps_per_bit
        self.lever = (
            prof.disturbance.reflector_load_lever_m
            if dist.load_at == "reflector"
            else prof.disturbance.feedhorn_load_lever_m
        )
        self.wind_on = dist.wind_m_s > 0 or dist.gust_m_s > 0
        self.x_dependent = (
            fx.gravity == "linkage" or dist.load_kg > 0 or self.wind_on or sc.plant == "nonlinear"
        )
        self.variable_mass = sc.plant == "nonlinear"
        self.state = self.plant.initial_state(sc.start_bits / p.bits_per_m)
        self.mass, self.damping = self.plant.mass_damping(self.state[0])
        self.f_static = (
            0.0 if self.x_dependent else self.plant.gravity_force_n(self.state[0], fx.gravity)
        )
        self.k = 0
        self.u_prev = 0.0
        self.target_bits = float(sc.target_bits)
        self._last_meas = None
        self._last_change_t = 0.0
        self.stalled_at_s = math.nan
        self._holding = False
        if self.trajectory is not None:
            self.trajectory.reset(sc.start_bits, sc.target_bits)
            self._ref_prev = self.trajectory.position  # the governor's lead starts at 0
        if self.shaper is not None:
            self.shaper.reset(sc.start_bits, sc.target_bits)

    def _beyond_blocks(self, prof, sc, p) -> None:
        """Issue 14: the feed-forward through the profile's identified model and the
        integrator's anti-windup guard (None when off)."""
        from vsatctl.control.antiwindup import AntiWindupSpec
        from vsatctl.control.feedforward import FeedForwardSpec

        c, fx, scale = sc.controller, sc.effects, prof.controller.fixed_point_scale
        self.ff = None
        if c.feedforward:
            spec = FeedForwardSpec.from_profile(
                prof, gain=c.feedforward, correction=fx.correction,
                deadzone_compensation=fx.deadzone, fixed_point=c.fixed_point,
            )  # fmt: skip
            self.ff = FeedForwardTerm(spec, scale, self.T)
        self.guard = None
        if c.anti_windup in ("conditional", "back-calculation"):
            _, limit, kt_ki = AntiWindupSpec(c.anti_windup, kt_per_s=c.kt).parameters(
                c.kp, c.ki, self.T, p.u_max_bits, fixed_point=c.fixed_point, scale=scale
            )
            self.guard = IntegratorGuard(c.anti_windup, limit, kt_ki, c.fixed_point, scale,
                                         self.T)  # fmt: skip

    # --- commands ----------------------------------------------------------------------------
    @property
    def time_s(self) -> float:
        return self.k * self.T

    @property
    def stroke_m(self) -> float:
        return self.state[0]

    @property
    def position_bits(self) -> float:
        """The potentiometer reading now (rounded if the integer-BITS effect is on)."""
        meas = self.state[0] * self.p.bits_per_m
        if self.fx.integer_bits:
            meas = float(min(max(round(meas), 0.0), self.p.adc_max_bits))
        return meas

    @property
    def velocity_bits_s(self) -> float:
        return self.state[1] * self.p.bits_per_m

    @property
    def moving(self) -> bool:
        return (
            self.state[1] != 0.0
            or (self.trajectory is not None and not self.trajectory.done)
            or (self.shaper is not None and not self.shaper.settled)
        )

    def command(self, target_bits: float) -> None:
        """Start a move to ``target_bits`` (within the operating range) from the current state."""
        self.scenario.replace(target_bits=target_bits).check_range(self.sim.linkage)
        tr = self.trajectory
        moving = isinstance(tr, SCurveGenerator) and not tr.done
        if moving and self.stalled_at_s != self.stalled_at_s:
            tr.target = float(target_bits)  # an S-curve in motion goes on to the new target
            self.target_bits = float(target_bits)
            return
        self.target_bits = float(target_bits)
        self.controller.reset()
        self.stalled_at_s = math.nan
        self._last_meas, self._last_change_t = None, self.time_s
        self._holding = False
        if self.trajectory is not None:
            self.trajectory.reset(self.position_bits, self.target_bits)
            self._ref_prev = self.trajectory.position
        if self.shaper is not None:
            self.shaper.reset(self.position_bits, self.target_bits)

    def stop(self) -> float:
        """Decelerate to rest; returns the stop target [BITS] (clamped to the operating range)."""
        lo, hi = (s * self.p.bits_per_m for s in self.sim.linkage.operating_stroke_range_m)
        if self.trajectory is not None and not self.trajectory.done:
            tr = self.trajectory
            if isinstance(tr, SCurveGenerator):  # where its inner generator can stop
                stop_at = tr.stop_target()
            else:
                v = tr.velocity
                d = tr.spec.decel
                stop_at = tr.position + math.copysign(v * v / (2 * d), v) if v else tr.position
            stop_at = min(max(stop_at, lo), hi)
            tr.target = stop_at
            self.target_bits = stop_at
            return stop_at
        here = min(max(self.position_bits, lo), hi)
        self.command(here)
        return here

    def _locked(self, st: Stiction, external: float) -> Stiction:
        """The self-locking jack: the band widens to hold an external force up to the holding
        force (moving with it, the screw's friction cancels it)."""
        if not (self.self_locking and abs(external) <= self.holding_n):
            return st
        c_down = st.coulomb_up_n if st.coulomb_down_n is None else st.coulomb_down_n
        return Stiction(
            max(st.breakaway_up_n, external),
            min(st.breakaway_down_n, external),
            max(st.coulomb_up_n, external),
            st.viscous_n_s_per_m,
            max(c_down, -external),
        )

    # --- one period --------------------------------------------------------------------------
    def step(self) -> LoopSample:
        fx, dist, p, plant, st = self.fx, self.dist, self.p, self.plant, self.stiction
        t = self.k * self.T
        state = self.state
        x = state[0]
        meas = x * p.bits_per_m
        if fx.integer_bits:
            meas = float(min(max(round(meas), 0.0), p.adc_max_bits))
        tr = self.trajectory
        if isinstance(tr, SCurveGenerator):  # its governor sees the lead of the reference
            desired = tr.step(self._ref_prev - meas)
        elif tr is not None:
            desired = tr.step()
        if tr is not None:
            v_d, a_d, raw_done = tr.velocity, tr.acceleration, tr.done
        else:
            desired, v_d, a_d, raw_done = self.target_bits, 0.0, 0.0, True
        if self.shaper is not None:
            desired, v_d, a_d = self.shaper.step(desired, v_d, a_d, raw_done)
        self._ref_prev = desired
        e = desired - meas
        inner = getattr(self.controller, "controller", self.controller)
        acc_before = getattr(inner, "acc", 0.0)
        u_calc = self.controller.step(e)
        if self.ff is not None:
            u_calc += self.ff.step(v_d, a_d)
        if self.guard is not None:
            u_sat = u_calc
            if fx.saturation:
                u_sat = max(-p.u_max_bits, min(p.u_max_bits, u_calc))
            inner.acc = self.guard.update(acc_before, e, u_calc, u_sat)
        # firmware stall stop: no movement for stall_stop_s while off target -> output zero
        stall_s = fx.stall_stop_s
        if meas != self._last_meas:
            self._last_meas, self._last_change_t = meas, t
        elif (
            stall_s is not None
            and math.isnan(self.stalled_at_s)
            and t - self._last_change_t >= stall_s - 1e-9  # whole periods, as the firmware
            and abs(self.target_bits - meas) >= 1.0
        ):
            self.stalled_at_s = t
        stalled = not math.isnan(self.stalled_at_s)
        u_out = 0.0 if stalled else u_calc
        if fx.integer_pwm:
            u_out = float(round(u_out))
        u_max = p.u_max_bits
        if fx.saturation:
            u_out = u_max if u_out > u_max else (-u_max if u_out < -u_max else u_out)
        u_apply = self.u_prev if fx.delay else u_out
        self.u_prev = u_out
        u_i = u_apply
        if fx.current_limit:
            lim = self.i_lim_bits
            u_i = lim if u_apply > lim else (-lim if u_apply < -lim else u_apply)
        force = self.f_bit * u_i + self.f_static
        external = self.f_static  # everything but the drive (the jack's lock)
        if self.x_dependent:
            acting = t >= dist.onset_s
            if self.variable_mass:  # with the added load's inertia once it acts
                load_i = dist.load_kg * self.lever * self.lever if acting else 0.0
                self.mass, self.damping, self.dmass = plant.mass_terms(x, load_i)
            if self.wind_on and acting:
                spd = dist.wind_speed_m_s(t)
                wind_n = self.wind_q * spd * abs(spd)
            else:
                wind_n = 0.0
            load = dist.load_kg if acting else 0.0
            fe = plant.external_force_n(x, fx.gravity, load, self.lever, wind_n)
            force += fe
            external += fe
        if dist.force_n:
            fe = dist.external_force_n(t)
            force += fe
            external += fe
        st = self._locked(st, external)
        v_now = state[1]
        x_lo, x_hi = p.stroke_min_m, p.stroke_max_m
        half_dm = 0.5 * self.dmass
        for _ in range(self.n_sub):
            # Lagrange: the velocity-squared force -1/2 M'(x) v^2 at each plant step
            fk = force - half_dm * state[1] * state[1] if half_dm != 0.0 else force
            plant.advance(state, fk, self.h, st, self.mass, self.damping)
            if state[0] < x_lo:
                state[0], state[1] = x_lo, max(state[1], 0.0)
            elif state[0] > x_hi:
                state[0], state[1] = x_hi, min(state[1], 0.0)
        self.k += 1
        acc = getattr(self.controller, "acc", None)
        if acc is None:
            acc = getattr(getattr(self.controller, "controller", None), "acc", 0.0)
        return LoopSample(
            t,
            desired,
            meas,
            e,
            acc,
            u_calc,
            u_apply,
            v_now * p.bits_per_m,
            plant.deflection_m(state) * 1000.0,
            x,
            abs(u_calc) > u_max,
            stalled,
        )


class Simulator:
    """Reusable simulator for one profile (caches the linkage and plant models)."""

    def __init__(self, profile: Profile | None = None):
        self.profile = profile or load_profile()
        self.linkage = ElevationLinkage(self.profile)
        self._plants: dict = {}

    def plant(self, kind: str):
        if kind not in self._plants:
            self._plants[kind] = make_plant(kind, self.profile, self.linkage)
        return self._plants[kind]

    def loop(self, scenario: Scenario) -> ClosedLoop:
        """A :class:`ClosedLoop` to advance by hand (real time, interactive use)."""
        return ClosedLoop(self, scenario)

    def run(
        self, scenario: Scenario, *, band_pct: float = 2.0, band_deg: float | None = None
    ) -> SimResult:
        """Simulate ``scenario`` for its duration and compute the step metrics."""
        loop = ClosedLoop(self, scenario)
        n = int(round(scenario.duration_s / loop.T)) + 1
        out = np.empty((10, n))
        step = loop.step
        for k in range(n):
            s = step()
            out[:, k] = (
                s.time_s,
                s.desired_bits,
                s.position_bits,
                s.error_bits,
                s.accumulated_error_bits,
                s.u_calculated_bits,
                s.u_applied_bits,
                s.velocity_bits_s,
                s.feedhorn_deflection_mm,
                s.stroke_m,
            )
        lk = self.linkage
        el = lk.elevation_deg(np.clip(out[9], *lk.mechanical_stroke_range_m), limits="mechanical")
        # the metrics' geometry at the target and the planned move (parameters of the run)
        from vsatctl.sim.kernel.table import context_for, metric_geometry, planned_move_s

        geo = {
            k: float(v[0])
            for k, v in metric_geometry(context_for(self.profile), [scenario.target_bits]).items()
        }
        plan_end = float(
            planned_move_s(scenario.trajectory, scenario.start_bits, scenario.target_bits,
                           self.profile.controller.period_s, scenario.shaper)  # fmt: skip
        )
        band_deg = self.profile.loop.band_deg if band_deg is None else band_deg
        metrics = step_metrics(
            out[0],
            out[2],
            scenario.start_bits,
            scenario.target_bits,
            out[5],
            out[6],
            out[8],
            u_max=loop.p.u_max_bits,
            dt_s=loop.T,
            band_pct=band_pct,
            stalled_at_s=loop.stalled_at_s,
            velocity_bits_s=out[7],
            stroke_m=out[9],
            stroke_limits=(loop.p.stroke_min_m, loop.p.stroke_max_m),
            saturation=scenario.effects.saturation,
            band_deg=band_deg,
            plan_end_s=plan_end,
            crank_deg=lambda bits: (
                loop.plant.crank_angle_rad(bits / loop.p.bits_per_m) * (180.0 / math.pi)
            ),
            **geo,
        )
        return SimResult(
            scenario=scenario,
            time_s=out[0],
            desired_bits=out[1],
            position_bits=out[2],
            elevation_deg=el,
            error_bits=out[3],
            accumulated_error_bits=out[4],
            u_calculated_bits=out[5],
            u_applied_bits=out[6],
            velocity_bits_s=out[7],
            feedhorn_deflection_mm=out[8],
            metrics=metrics,
            profile_name=self.profile.name,
            stroke_m=out[9],
        )


def simulate(scenario: Scenario, profile: Profile | None = None, **kw) -> SimResult:
    """Simulate one move (see :class:`Simulator`)."""
    return Simulator(profile).run(scenario, **kw)


__all__ = ["ClosedLoop", "LoopSample", "Simulator", "simulate", "stiction_for"]
