"""The closed-loop step's data, declared once: per-row parameters, per-row state, signals and
metrics, each a table of (name, unit, meaning).

Everything else is generated from these tables: the kernel's column indices (the
:class:`~enum.IntEnum` classes :data:`P`, :data:`S`, :data:`SIG`, :data:`M`, which numba
folds to constants), the time series of :class:`~vsatctl.sim.run.result.SimResult` and their
CSV columns, the daemon's state and telemetry fields.  Adding a block to the step means
adding its parameters to :data:`PARAMS` (and its memory to :data:`STATE`); nothing is
numbered by hand.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

from ...control.feedforward import DZ_STEP_BITS, DZ_TABLE_N
from ...plant.gusts import N_COMPONENTS as N_GUST


@dataclass(frozen=True)
class Column:
    """One named quantity of the step."""

    name: str
    unit: str
    doc: str = ""


def _cols(*rows) -> tuple[Column, ...]:
    return tuple(Column(*r) for r in rows)


def _coef(prefix: str, what: str) -> tuple[tuple[str, str, str], ...]:
    return tuple((f"{prefix}_{k}", "", f"{what} {k}") for k in ("b0", "b1", "b2", "a1", "a2"))


#: Per-row parameters (one float column each).  Codes and switches are floats too (exact).
PARAMS = _cols(
    # the move and the loop
    ("start_bits", "BITS", "start position"),
    ("target_bits", "BITS", "set point (the trajectory's target)"),
    ("period_s", "s", "controller period T"),
    ("plant_dt_s", "s", "plant step h = T / n_sub"),
    ("n_sub", "1", "plant steps per period"),
    ("n_steps", "1", "periods of the run (samples of the series)"),
    # controller (control/pid.py: kernel_columns)
    ("law", "code", "control law (control.pid.LAW_CODES)"),
    ("fixed", "1", "firmware fixed point: its coefficient scale (x100: 100); 0: floating"),
    ("kp", "1", "proportional gain"),
    ("kit", "1", "integral gain times T"),
    ("kd", "s", "derivative gain"),
    ("acc_limit", "BITS", "accumulated-error limit (inf: none)"),
    ("has_lpf", "bool", "low-pass on the differentiated error"),
    *_coef("lpf", "derivative low-pass"),
    ("has_notch", "bool", "notch on the control input"),
    *_coef("notch", "notch"),
    *_coef("lead", "lead difference equation"),
    # trajectory (control/trajectory.py)
    ("trajectory", "code", "control.trajectory.TRAJECTORY_CODES"),
    ("vmax_bits_s", "BITS/s", "trapezoid top speed"),
    ("accel_bits_s2", "BITS/s^2", "trapezoid acceleration"),
    ("decel_bits_s2", "BITS/s^2", "trapezoid deceleration"),
    ("thesis_stop_bits", "BITS", "stop distance of the thesis rule"),
    # issue 14: feed-forward, anti-windup, S-curve, input shaper (control/*.py)
    ("ff_inv_c", "bit s/BITS", "feed-forward 1/c (quantised in fixed point)"),
    ("ff_inv_ca", "bit s^2/BITS", "feed-forward 1/(c a)"),
    ("ff_dz_up", "bits", "dead-zone compensation moving up"),
    ("ff_dz_down", "bits", "dead-zone compensation moving down (<= 0)"),
    ("ff_gain", "1", "feed-forward gain K (0: off)"),
    ("ff_dzt_on", "bool", "dead-zone compensation from the table along the travel"),
    *((f"ff_dzt_up{i}", "bits", f"dead zone up at {DZ_STEP_BITS * i} BITS")
      for i in range(DZ_TABLE_N)),  # fmt: skip
    *((f"ff_dzt_dn{i}", "bits", f"dead zone down at {DZ_STEP_BITS * i} BITS")
      for i in range(DZ_TABLE_N)),  # fmt: skip
    ("aw_mode", "code", "control.antiwindup.MODES index"),
    ("aw_limit", "BITS", "anti-windup bound on the accumulated error (inf: none)"),
    ("aw_kt_ki", "1", "back-calculation Kt / Ki"),
    ("sc_vmax_down", "BITS/s", "S-curve top speed moving down"),
    ("sc_n", "1", "S-curve averaging window N (periods)"),
    ("sc_gov_bits", "BITS", "S-curve governor: the lead that slows the plan (0: off)"),
    ("sc_gov_decel", "BITS/s^2", "S-curve governor: how fast the plan slows"),
    ("sc_cap_k", "BITS/(bit s)", "S-curve speed cap (1 - margin) c per bit of headroom (0: off)"),
    ("sc_off", "1", "offset of the S-curve state in the row's state tail"),
    ("sh_on", "bool", "input shaper on the reference"),
    ("sh_n_taps", "1", "shaper taps"),
    ("sh_len", "1", "length of one shaper history (n_max + 2)"),
    ("sh_off", "1", "offset of the three shaper histories (p, v, a) in the tail"),
    *((f"sh_tap{i}", "periods", f"shaper delay {i}") for i in range(8)),
    *((f"sh_amp{i}", "1", f"shaper amplitude {i}") for i in range(8)),
    ("tail_len", "1", "state columns after schema.STATE this row uses"),
    # sensor and drive chain
    ("bits_per_m", "BITS/m", "potentiometer scale"),
    ("adc_max_bits", "BITS", "ADC full scale"),
    ("integer_bits", "bool", "round the reading to integer counts"),
    ("integer_pwm", "bool", "round the input to integer PWM"),
    ("saturation", "bool", "clip the input to +/- u_max"),
    ("u_max_bits", "bits", "PWM saturation"),
    ("delay", "bool", "apply the input one period late"),
    ("current_limit", "bool", "clip the motor current"),
    ("noise_bits", "BITS", "potentiometer noise sigma (0: off)"),
    ("noise_seed", "1", "the noise's seed (a pure function of it and the period)"),
    ("i_lim_bits", "bits", "current limit in PWM bits at stall (Imax Rm / Kamp)"),
    ("emf_bits_s_per_m", "bits s/m", "the PWM the back-EMF cancels per m/s (KM / Kamp)"),
    ("amps_per_bit", "A/bit", "armature current per PWM bit at stall (Kamp / Rm)"),
    ("th_decay", "1", "the winding's thermal decay over one period exp(-T / tau)"),
    ("th_gain", "C/A^2", "its rise per period per A^2 at steady state: Rth Rm (1 - decay)"),
    ("stall_stop_s", "s", "firmware stall stop (NaN: off)"),
    ("f_bit_n", "N/bit", "force per PWM bit times the correction gain"),
    # plant body
    ("plant", "code", "plant model (PLANT_CODES)"),
    ("x_lo_m", "m", "lower mechanical end stop"),
    ("x_hi_m", "m", "upper mechanical end stop"),
    ("mass0_kg", "kg", "body mass (linearised: K1)"),
    ("damp0_n_s_per_m", "N s/m", "body damping (linearised: K2)"),
    ("jeq_kg", "kg", "actuator mass Jeq"),
    ("beq_n_s_per_m", "N s/m", "actuator damping Beq"),
    ("st_up_n", "N", "breakaway up"),
    ("st_down_n", "N", "breakaway down (<= 0)"),
    ("st_cup_n", "N", "kinetic friction moving up"),
    ("st_visc_n_s_per_m", "N s/m", "viscous friction"),
    ("st_cdown_n", "N", "kinetic friction moving down"),
    ("sticky", "bool", "any friction: a stopped body sticks"),
    # forces
    ("gravity", "code", "plant.body.GRAVITY_CODES"),
    ("x_dep", "bool", "the force depends on the stroke (evaluated once per period)"),
    ("f_static_n", "N", "constant force when nothing depends on the stroke"),
    ("g_const_n", "N", "-Jeq g_corr (constant gravity)"),
    ("ma_ra2", "kg m^2", "Ma Ra^2"),
    ("ba_rest", "N s/m", "feedhorn damper at rest"),
    ("ba_motion", "N s/m", "feedhorn damper in motion"),
    ("grav_lever", "kg m", "Mm L1 - Ma Ra"),
    ("k3_n_per_m", "N/m", "linearised stiffness K3"),
    ("xm0_m", "m", "lumped-mass stroke"),
    ("load_kg", "kg", "added load"),
    ("lever_m", "m", "lever of the load"),
    ("wind_on", "bool", "wind or gust"),
    ("wind_m_s", "m/s", "mean wind"),
    ("gust_m_s", "m/s", "gust amplitude"),
    ("gust_period_s", "s", "gust period"),
    ("gust_n", "1", "cosines of the spectral gust (0: the sine)"),
    *((f"gs_amp{i}", "m/s", "spectral gust amplitude") for i in range(N_GUST)),
    *((f"gs_w{i}", "rad/s", "its angular frequency") for i in range(N_GUST)),
    *((f"gs_ph{i}", "rad", "its phase") for i in range(N_GUST)),
    ("onset_s", "s", "load and wind act from here on"),
    # Lagrange plant, wind model and the screw jack's lock (plant/lagrange.py, friction.py)
    ("arm_mode", "code", "moment arm: 0 Lagrange dtheta1/dx, 1 thesis eq. 3.18 as printed"),
    ("i_sum_kg_m2", "kg m^2", "Ma Ra^2 + Mm L1^2 (Lagrange mass)"),
    ("ma_ra_kg_m", "kg m", "Ma Ra"),
    ("mm_l1_kg_m", "kg m", "Mm L1"),
    ("mm_kg", "kg", "Mm"),
    ("wind_mode", "code", "0 physical 1/2 rho V^2 c_d A torque, 1 the thesis's 600 N (V/15)^2"),
    ("wind_q", "N s^2/m^2", "1/2 rho c_d A (physical) or the thesis's F / V^2"),
    ("wind_lever_m", "m", "centre of pressure from the elevation axis"),
    ("self_locking", "bool", "screw jack holds a static external force up to holding_n"),
    ("holding_n", "N", "holding force of the self-locking jack"),
    ("fext_len", "1", "periods of the external force series (0: none)"),
    ("fext_off", "1", "its offset in the force buffer"),
    # pose (linkage)
    ("c1_m", "m", "C1"),
    ("c2_m", "m", "C2"),
    ("crank_m", "m", "L1"),
    ("crank2_m2", "m^2", "L1^2"),
    ("chassis_m", "m", "LR"),
    ("l0_m", "m", "L0 = |(C1, C2)|"),
    ("cos_t0", "1", "C1 / L0"),
    ("sin_t0", "1", "C2 / L0"),
    ("cos_ref", "1", "cos of the crank angle at the lumped-mass stroke"),
    ("sin_ref", "1", "its sine"),
    ("cos_off", "1", "cos of elevation - theta1 (thetaP + theta_beta - pi)"),
    ("sin_off", "1", "its sine"),
    # flexible feedhorn
    ("ka_n_per_m", "N/m", "feedhorn spring"),
    ("wn2", "1/s^2", "feedhorn wn^2"),
    *((f"phi_m{i}", "", f"oscillator transition in motion [{i}]") for i in range(4)),
    *((f"phi_r{i}", "", f"oscillator transition at rest [{i}]") for i in range(4)),
    # metrics
    ("band_pct", "%", "settling band, percent of the move"),
    ("rise_lo", "1", "rise time from this fraction of the move"),
    ("rise_hi", "1", "... to this one"),
    ("residual_window_s", "s", "window of the residual oscillation"),
    ("band_abs_bits", "BITS", "absolute settling band (band_deg at the target)"),
    ("deg_per_bit", "deg/BITS", "elevation per BIT at the target"),
    ("fh_deg_per_mm", "deg/mm", "boresight error per mm of feedhorn deflection (stroke)"),
    ("fh_mm_per_mm", "1", "feedhorn tip deflection per mm of it"),
    ("plan_end_s", "s", "end of the planned move (the feedhorn window starts here)"),
    ("inhibit_abs_bits", "BITS", "transmit-inhibit threshold (its deg at the target)"),
)

#: Per-row state: everything that carries from one period to the next (resumable runs).
STATE = _cols(
    ("k", "1", "index of the next period"),
    ("x", "m", "stroke"),
    ("v", "m/s", "stroke velocity"),
    ("q", "m", "feedhorn deflection"),
    ("qd", "m/s", "its rate"),
    ("mass", "kg", "body mass now"),
    ("damping", "N s/m", "body damping now"),
    ("dmass", "kg/m", "dM/dx now (Lagrange: the force -1/2 M' v^2)"),
    ("acc", "BITS", "accumulated error"),
    ("xd", "BITS/s", "previous error / T (PID)"),
    ("deriv", "BITS/s", "differentiated error after the low-pass"),
    ("lpf_r1", "", ""), ("lpf_r2", "", ""), ("lpf_y1", "", ""), ("lpf_y2", "", ""),
    ("notch_r1", "", ""), ("notch_r2", "", ""), ("notch_y1", "", ""), ("notch_y2", "", ""),
    ("lead_e1", "", ""), ("lead_e2", "", ""), ("lead_u1", "", ""), ("lead_u2", "", ""),
    ("u_prev", "bits", "the input of the previous period (delay)"),
    ("last_meas", "BITS", "reading when it last changed (NaN: none since the command)"),
    ("last_change_s", "s", "time of that change"),
    ("stalled_at_s", "s", "when the stall stop fired (NaN: not)"),
    ("traj_pos", "BITS", "trajectory position"),
    ("traj_vel", "BITS/s", "trajectory velocity"),
    ("traj_acc", "BITS/s^2", "trajectory acceleration"),
    ("traj_done", "bool", "trajectory finished (and the shaper settled)"),
    ("ref_after", "1", "periods since the raw trajectory finished (shaper settling)"),
    ("ref_prev", "BITS", "the reference of the previous period (the following error)"),
    ("pose_x", "m", "stroke of the cached pose (NaN: none)"),
    ("pose_ct", "1", "cos theta1 of the cached pose"),
    ("pose_st", "1", "sin theta1"),
    ("pose_ca", "1", "cos thetaA"),
    ("pose_sa", "1", "sin thetaA"),
    ("pose_sphi", "1", "sin(theta1 - thetaA) (the arms' L1 sin phi)"),
    ("pose_cphi", "1", "cos(theta1 - thetaA)"),
    ("pose_stb", "1", "sin thetaB (thetaB = theta1 - theta1(x_m0))"),
    ("pose_cab", "1", "cos(thetaA + thetaB)"),
    ("mass_load_kg", "kg", "added load the nonlinear mass was computed with (NaN: none)"),
    # the pose's force geometry, reused with it (NaN: not computed at this pose)
    ("pose_grav_n", "N", "gravity through the linkage"),
    ("pose_load_cos", "1", "cos(elevation)"),
    ("pose_load_den", "m", "L1 sin(theta1 - thetaA)"),
    ("pose_wind_cos", "1", "the wind's share on the actuator"),
    # the body's decay over one plant step (plant_decay), reused while its inputs repeat
    ("decay_mass", "kg", "mass it was computed for (NaN: none)"),
    ("decay_damping", "N s/m", "damping it was computed for"),
    ("decay_visc", "N s/m", "viscous friction it was computed for"),
    ("decay_h", "s", "plant step it was computed for"),
    ("decay_factor", "1", "exp(-(B + viscous) / M h)"),
    # this period's stiction band (the jack's lock widens it to hold the external force)
    ("band_up_n", "N", ""), ("band_down_n", "N", ""), ("kin_up_n", "N", ""),
    ("kin_down_n", "N", ""),
    # metric accumulators (sim.result.step_metrics on line)
    ("m_rel_max", "1", ""), ("m_i_lo", "1", ""), ("m_i_hi", "1", ""), ("m_rel0", "1", ""),
    ("m_last_out", "1", ""), ("m_out_last", "1", ""), ("m_y_min", "BITS", ""),
    ("m_y_max", "BITS", ""), ("m_def_max", "mm", ""), ("m_peak_u", "bits", ""),
    ("m_peak_ua", "bits", ""), ("m_n_sat", "1", ""), ("m_y", "BITS", ""),
    ("m_last_out_abs", "1", ""), ("m_out_last_abs", "1", ""), ("m_peak_v", "BITS/s", ""),
    ("m_n_stop", "1", ""), ("m_fh_max", "mm", ""), ("m_n_inhibit", "1", ""),
    # the boresight's: the beam beyond the target, its last period out of the band, and the
    # extremes of (beam - target) since the reading last left the band
    ("m_b_max", "BITS", ""), ("m_b_last_out", "1", ""), ("m_b_out_last", "1", ""),
    ("m_b_hi", "BITS", ""), ("m_b_lo", "BITS", ""), ("m_b_last", "BITS", ""),
    # the armature current and the winding's temperature rise (first order, I^2 R)
    ("m_i_peak", "A", ""), ("m_i2_sum", "A^2", ""), ("m_n", "1", ""),
    ("m_temp_c", "C", "winding temperature rise now"), ("m_temp_max_c", "C", ""),
)  # fmt: skip
#: the state columns that decide the future (a fixed point: these repeat exactly)
_LAST_DYNAMIC = [c.name for c in STATE].index("pose_cab")
DYNAMIC_STATE = tuple(c.name for c in STATE[1 : _LAST_DYNAMIC + 1])

#: The signals of one controller period (SimResult's series and the daemon's state).
SIGNALS = _cols(
    ("time_s", "s", "time of the period"),
    ("desired_bits", "BITS", "set point from the trajectory (or the target)"),
    ("position_bits", "BITS", "potentiometer reading the controller used"),
    ("error_bits", "BITS", "desired - position"),
    ("accumulated_error_bits", "BITS", "integrator state after the period"),
    ("u_calculated_bits", "bits", "controller output"),
    ("u_applied_bits", "bits", "PWM input applied to the drive"),
    ("velocity_bits_s", "BITS/s", "stroke velocity at the start of the period"),
    ("feedhorn_deflection_mm", "mm", "feedhorn deflection at the end of the period"),
    ("stroke_m", "m", "stroke at the start of the period"),
    ("saturated", "bool", "|u_calculated| > u_max"),
    ("stalled", "bool", "the stall stop zeroes the output"),
    ("beam_bits", "BITS", "where the beam points at the end of the period (plant.body)"),
    ("current_a", "A", "armature current (Kamp u - KM v) / Rm, limited"),
)
#: SimResult's series: the signals plus the elevation (forward kinematics of the stroke)
RESULT_SERIES = (
    "time_s",
    "desired_bits",
    "position_bits",
    "elevation_deg",
    "error_bits",
    "accumulated_error_bits",
    "u_calculated_bits",
    "u_applied_bits",
    "velocity_bits_s",
    "feedhorn_deflection_mm",
    "stroke_m",
    "beam_bits",
    "boresight_error_deg",
    "current_a",
)
SIGNAL_UNITS = {c.name: c.unit for c in SIGNALS} | {
    "elevation_deg": "deg",
    "boresight_error_deg": "deg",
}
#: names of signals in logs (the daemon's state and telemetry, the logs ``vsatctl identify``
#: reads): the applied input is ``u_bits`` there (SPEC 1)
LOG_NAMES = {c.name: c.name for c in SIGNALS} | {"u_applied_bits": "u_bits"}

#: Step metrics, in the order of StepMetrics (without the band, a run setting).
METRICS = _cols(
    ("overshoot_pct", "%", "overshoot"),
    ("rise_time_s", "s", "rise time"),
    ("settling_time_s", "s", "settling time"),
    ("steady_state_error_bits", "BITS", "target - final if settled (NaN: not settled)"),
    ("final_bits", "BITS", "final reading"),
    ("peak_u_bits", "bits", "peak controller output"),
    ("peak_u_applied_bits", "bits", "peak applied input"),
    ("saturated_s", "s", "time in saturation"),
    ("residual_oscillation_bits", "BITS", "peak-to-peak over the final window"),
    ("residual_deflection_mm", "mm", "largest feedhorn deflection over it"),
    ("stalled_at_s", "s", "when the stall stop fired"),
    ("settled", "bool", "in the settling band at the end of the run"),
    ("final_error_bits", "BITS", "target - final (settled or not)"),
    ("final_error_deg", "deg", "the final error in elevation (kinematics)"),
    ("overshoot_deg", "deg", "overshoot in elevation (kinematics)"),
    ("settling_abs_s", "s", "settling time into the absolute band (band_deg)"),
    ("peak_speed_bits_s", "BITS/s", "largest |velocity| of the actuator"),
    ("end_stop_s", "s", "time at a mechanical end stop"),
    ("feedhorn_residual_mm", "mm", "peak feedhorn tip deflection after the planned move"),
    ("feedhorn_residual_deg", "deg", "the boresight error it makes"),
    ("inhibit_s", "s", "time beyond the transmit-inhibit threshold (transmit_inhibit_deg)"),
    ("boresight_overshoot_deg", "deg", "the beam beyond the target (rigid + feedhorn)"),
    ("boresight_residual_deg", "deg", "peak boresight error after the reading settled"),
    ("boresight_settling_s", "s", "settling time of the boresight into +-band_deg"),
    ("boresight_final_error_deg", "deg", "the boresight error at the end (target - beam)"),
    ("peak_current_a", "A", "peak |armature current|"),
    ("rms_current_a", "A", "rms armature current over the run"),
    ("winding_temp_rise_c", "C", "peak winding temperature rise (first-order I^2 R model)"),
)

#: Plant models as the kernel's codes.
PLANT_CODES = {"actuator": 0, "linearized": 1, "nonlinear": 2, "flexible": 3}


def _enum(name: str, cols) -> type[IntEnum]:
    return IntEnum(name, [c.name.upper() for c in cols], start=0)


P = _enum("P", PARAMS)
S = _enum("S", STATE)
SIG = _enum("SIG", SIGNALS)
M = _enum("M", METRICS)
NP, NS, NSIG, NM = len(PARAMS), len(STATE), len(SIGNALS), len(METRICS)
PARAM_NAMES = tuple(c.name for c in PARAMS)
SIGNAL_NAMES = tuple(c.name for c in SIGNALS)
METRIC_NAMES = tuple(c.name for c in METRICS)
N_DYNAMIC = len(DYNAMIC_STATE) + 1  # state columns 1..N_DYNAMIC-1

__all__ = [
    "METRICS",
    "METRIC_NAMES",
    "PARAMS",
    "PARAM_NAMES",
    "PLANT_CODES",
    "LOG_NAMES",
    "RESULT_SERIES",
    "SIGNALS",
    "SIGNAL_NAMES",
    "SIGNAL_UNITS",
    "STATE",
    "Column",
    "M",
    "P",
    "S",
    "SIG",
]
