"""Report section: the actuator model and its identification on synthetic logs."""

from __future__ import annotations

import math

import numpy as np

from ..figures.ident import plot_deadzone, plot_mode, plot_openloop, plot_spectrum
from ..ident import (
    analyse_spectrum,
    identify_deadzone,
    identify_mode,
    identify_openloop,
    stall_estimate,
    step_from_log,
    synthetic,
)
from .context import CANDIDATES, ReportContext
from .model import Figure, Section, Table

NOISE_BITS = 0.5  # potentiometer noise of the synthetic logs [BITS rms]
PWMS = (150, 200)  # open-loop step amplitudes of the synthetic logs [bits]


def _openloop(prof, fig_dir):
    """The open-loop steps, identified both ways: (logs, least squares, thesis method)."""
    act = prof.actuator
    logs = [
        synthetic.openloop_step_log(
            c=act.model_gain_c,
            a_per_s=act.model_pole_a_per_s,
            pwm_bits=pwm,
            noise_bits=NOISE_BITS,
            seed=pwm,
            source=f"synthetic PWM {pwm}",
        )
        for pwm in PWMS
    ]
    steps = [step_from_log(g) for g in logs]
    lsq = identify_openloop(steps, prof, method="lsq")
    thesis = identify_openloop(steps, prof, method="thesis")
    plot_openloop(lsq, steps, fig_dir / "ident_openloop.png")
    return logs, lsq, thesis


def _mode(prof, fig_dir):
    vib = synthetic.free_vibration_log(
        wd_rad_s=prof.antenna.feedhorn_wd_rad_s, zeta=prof.antenna.feedhorn_zeta, noise=0.05, seed=3
    )
    t, x = vib.time_s, vib["accel"]
    mode = identify_mode(t, x, source="synthetic accelerometer", column="accel")
    plot_mode(t, x, mode, fig_dir / "ident_mode.png")
    return mode


def _deadzone(prof, fig_dir):
    fr = prof.friction
    dz_logs = [
        synthetic.p_control_step_log(
            step_bits=s,
            deadzone_up_bits=fr.deadzone_up_bits,
            deadzone_down_bits=fr.deadzone_down_bits,
            noise_bits=0.0,
            seed=i,
        )
        for i, s in enumerate((100.0, -100.0))
    ]
    dz = identify_deadzone([stall_estimate(g, kp=1.0) for g in dz_logs])
    plot_deadzone(
        dz_logs,
        dz,
        fig_dir / "ident_deadzone.png",
        title=f"Synthetic P-control steps (Kp 1) stall at the dead zone:\nidentified up "
        f"{dz.up_bits:.3g} bits, down {dz.down_bits:.3g} bits",
    )
    return dz


def _spectrum(fig_dir):
    tone = synthetic.multitone_log(noise=1.0, seed=5)
    spec = analyse_spectrum(tone.time_s, tone["signal"], source="synthetic", column="signal")
    plot_spectrum(
        spec,
        fig_dir / "ident_spectrum.png",
        title="Amplitude spectrum of a synthetic multi-tone log:\npeaks and the suggested "
        "low-pass cutoff",
    )
    return spec


#: the section's figures: (name, caption)
FIGURES = (
    ("ident_openloop",
     "Open-loop steps: data, fitted response and the linear part (thesis Figs 3.4-3.5)."),
    ("ident_mode", "Feedhorn free vibration: fitted decay and spectrum."),
    ("ident_deadzone", "Uncompensated P-control steps stall at the dead zone."),
    ("ident_spectrum", "Spectrum peaks and the suggested low-pass cutoff."),
)  # fmt: skip


def identification_section(ctx: ReportContext) -> Section:
    prof = ctx.profile
    act = prof.actuator
    c0, a0 = act.model_gain_c, act.model_pole_a_per_s
    fig_dir = ctx.fig_dir
    logs, lsq, thesis = _openloop(prof, fig_dir)
    mode = _mode(prof, fig_dir)
    fr = prof.friction
    dz = _deadzone(prof, fig_dir)
    spec = _spectrum(fig_dir)

    def ci(lo_hi):
        return f"{lo_hi[0]:.4g} .. {lo_hi[1]:.4g}"

    rows = [
        ["c [BITS/(bit s)]", c0, lsq.c, ci(lsq.c_ci95), thesis.c],
        ["a [1/s]", a0, lsq.a, ci(lsq.a_ci95), thesis.a],
        ["Jeq [kg]", act.effective_mass_kg, lsq.jeq_kg, ci(lsq.jeq_ci95), thesis.jeq_kg],
        [
            "Beq [N s/m]",
            act.effective_damping_n_s_per_m,
            lsq.beq_ns_per_m,
            ci(lsq.beq_ci95),
            thesis.beq_ns_per_m,
        ],
        ["fit MSE [BITS^2]", None, lsq.mse_bits2, "", thesis.mse_bits2],
    ]
    rows2 = [
        ["feedhorn wd [rad/s]", prof.antenna.feedhorn_wd_rad_s, mode.wd_rad_s],
        ["feedhorn zeta", prof.antenna.feedhorn_zeta, mode.zeta],
        ["dead zone up [bits]", fr.deadzone_up_bits, dz.up_bits],
        ["dead zone down [bits]", fr.deadzone_down_bits, dz.down_bits],
        [
            "suggested low-pass cutoff [Hz]",
            CANDIDATES["PID-LPF"].lpf[0] / math.tau,
            spec.suggested_cutoff_hz,
        ],
    ]
    return Section(
        "identification",
        "Actuator model and its identification",
        [
            f"The actuator-only model BITS/bits = c a / (s (s + a)) with c = {c0:g}, a = {a0:g} "
            f"(Jeq {act.effective_mass_kg:g} kg, Beq {act.effective_damping_n_s_per_m:g} N s/m) is "
            f"identified here from synthetic open-loop logs (PWM {' and '.join(map(str, PWMS))} "
            f"bits, integer BITS, {NOISE_BITS} BITS noise at "
            f"{1 / float(np.median(np.diff(logs[0].time_s))):.0f} Hz), as the thesis did from its "
            "bench tests (Table 3-3).",
            "The least-squares fit of the whole response gives the parameters with 95 % intervals; "
            "the thesis's slope/intercept method needs only a line fit but is less accurate on a. "
            "The feedhorn mode, the dead zone and the low-pass cutoff come from their own logs.",
        ],
        tables=[
            Table(
                "Open-loop step identification",
                ["parameter", "profile", "least squares", "95 % interval", "thesis method"],
                rows,
            ),
            Table(
                "Mode, dead zone and cutoff", ["quantity", "profile / thesis", "identified"], rows2
            ),
        ],
        figures=[Figure(name, caption, path=f"fig/{name}.png") for name, caption in FIGURES],
        data={
            "openloop_lsq": lsq.to_dict(),
            "openloop_thesis": thesis.to_dict(),
            "mode": mode.to_dict(),
            "deadzone": dz.to_dict(),
            "spectrum": spec.to_dict(),
        },
    )
