"""Report sections built on the closed-loop simulator."""

from __future__ import annotations

import numpy as np

from ..analysis.lti import format_complex
from ..control import ControllerSpec, TrajectorySpec
from ..control.filters import lowpass_coefficients, notch_coefficients
from ..figures.sim import plot_deflection, plot_positions, plot_results
from ..plant import PLANTS, Disturbances, HardwareEffects, make_plant
from ..plant.wind import wind_force_n
from ..sim import SimResult
from .context import CANDIDATES, CORRECTED, LARGE, SMALL, TRAJECTORY, ReportContext
from .model import Figure, Section, Table
from .text import gains, kilo, lowpass, notch, short_gains, trapezoid

METRIC_COLS = [
    "run",
    "overshoot [%]",
    "settling 2 % [s]",
    "steady-state error [BITS]",
    "peak |u| asked [bits]",
    "in saturation [s]",
]


def metric_row(label: str, r: SimResult) -> list:
    m = r.metrics
    return [
        label,
        m.overshoot_pct,
        m.settling_time_s,
        m.steady_state_error_bits,
        m.peak_u_bits,
        m.saturated_s,
    ]


def _clean(z: complex, scale: float, rel: float = 1e-9) -> complex:
    """Round-off below ``rel`` of the largest pole is printed as the zero it is."""
    re_, im = z.real, z.imag
    return complex(0.0 if abs(re_) < rel * scale else re_, 0.0 if abs(im) < rel * scale else im)


def _plant_runs(ctx: ReportContext, pi, s0: float, s1: float):
    """The same move on every plant model: the results, their metric rows, the open-loop pole
    rows and the poles per plant."""
    results, rows, poles, all_poles = [], [], [], {}
    for kind in PLANTS:
        r = ctx.run(
            start_bits=s0,
            target_bits=s1,
            controller=pi,
            trajectory=TRAJECTORY,
            plant=kind,
            effects=CORRECTED,
            duration_s=8,
            label=kind,
        )
        results.append(r)
        rows.append(metric_row(kind, r))
        p = make_plant(kind, ctx.profile, ctx.linkage).open_loop_poles()
        scale = float(np.max(np.abs(p)))
        p = [_clean(complex(z), scale) for z in p]
        all_poles[kind] = p
        unstable = [z for z in p if z.real > 0]
        poles.append(
            [kind, ", ".join(format_complex(z, 4) for z in p), "yes" if unstable else "no"]
        )
    return results, rows, poles, all_poles


def _models_words(ctx: ReportContext, all_poles: dict, results: list, ideal: list):
    """The plant-models section's text, with the largest position differences (closed-loop
    move, linear loop)."""
    prof = ctx.profile
    a = prof.actuator.model_pole_a_per_s
    fast = {k: min(z.real for z in v) for k, v in all_poles.items()}
    shift = max(abs(f + a) / a for f in fast.values()) * 100
    unstable = [(k, z) for k, v in all_poles.items() for z in v if z.real > 0]
    pos_diff = max(
        float(np.max(np.abs(r.position_bits - results[0].position_bits))) for r in results[1:]
    )
    lin_diff = float(np.max(np.abs(ideal[1].position_bits - ideal[0].position_bits)))
    text = [
        f"The actuator-only model c a / (s (s + a)) that the thesis finally used, the linearised "
        f"antenna, the full nonlinear antenna (eq. 3.18) and the flexible feedhorn give almost "
        f"the same position response: the {kilo(prof.actuator.effective_mass_kg)} kg effective "
        f"actuator mass dominates the {prof.antenna.mass_kg:g} kg antenna, so the load terms "
        f"move the fast pole from -{a:g} 1/s by at most {shift:.2g} %. The curves coincide "
        f"within {pos_diff:.3g} BITS in the closed-loop move and {lin_diff:.3g} BITS in the "
        "linear loop, so the figures plot the differences from the actuator model.",
    ]
    if unstable:
        names = " and the ".join(k for k, _ in unstable)
        roots = ", ".join(f"+{z.real:.2g} 1/s ({k})" for k, z in unstable)
        text.append(
            f"In the {names} model{'s' if len(unstable) > 1 else ''} the negative stiffness of "
            f"the load (inconclusive Mm, Ra) gives an unstable open-loop root ({roots}), which "
            "the closed loop easily stabilises."
        )
    text.append(
        f"The flexible model adds the lightly damped {prof.antenna.feedhorn_wd_rad_s:g} rad/s "
        "feedhorn pair, which shows in the feedhorn deflection rather than in the potentiometer "
        "reading."
    )
    return text, pos_diff, lin_diff


def models_section(ctx: ReportContext) -> Section:
    pi = CANDIDATES["PI"]
    s0, s1 = ctx.thesis_bits(SMALL[0]), ctx.thesis_bits(SMALL[1])
    results, rows, poles, all_poles = _plant_runs(ctx, pi, s0, s1)
    ideal = [
        ctx.run(
            start_bits=s0,
            target_bits=s1,
            controller=pi,
            plant=k,
            effects=HardwareEffects.ideal(),
            duration_s=4,
            label=f"{k} (linear loop)",
        )
        for k in ("actuator", "flexible")
    ]
    move = f"{s1 - s0:g}-BITS move"
    f1, _ = plot_positions(
        results,
        f"{short_gains(pi)} + trapezoid, {move}: the other plant models minus the "
        f"{results[0].scenario.label} model",
        linkage=ctx.linkage,
        delta=True,
    )
    f2, _ = plot_positions(
        ideal,
        f"Linear loop (all effects off), {move}: flexible minus actuator model",
        linkage=ctx.linkage,
        delta=True,
    )
    text, pos_diff, lin_diff = _models_words(ctx, all_poles, results, ideal)
    return Section(
        "models",
        "Plant models compared",
        text,
        tables=[
            Table(
                f"Closed-loop moves per plant (all effects, correction {CORRECTED.correction:g})",
                METRIC_COLS,
                rows,
            ),
            Table("Open-loop poles (BITS/bits)", ["plant", "poles [1/s]", "unstable"], poles),
        ],
        figures=[
            Figure(
                "models_positions",
                f"The plant models under the same {short_gains(pi)} + trapezoid move, as "
                f"differences from the actuator model (they coincide within {pos_diff:.3g} "
                "BITS).",
                f1,
            ),
            Figure(
                "models_linear",
                f"The linear loop (ideal effects): the flexible model minus the actuator model "
                f"(within {lin_diff:.3g} BITS).",
                f2,
            ),
        ],
        data={"moves": {r.scenario.label: r.metrics.to_dict() for r in results}},
    )


def uncompensated_section(ctx: ReportContext) -> Section:
    p_spec, lead_spec = ControllerSpec("p", kp=1.0), ControllerSpec("lead")
    s0 = ctx.thesis_bits(LARGE[0])
    p_to, lead_to = ctx.thesis_bits(1200.0), ctx.thesis_bits(LARGE[1])
    p = ctx.run(start_bits=s0, target_bits=p_to, controller=p_spec, duration_s=8,
                label=f"P, Kp = {p_spec.kp:g}")  # fmt: skip
    lead = ctx.run(start_bits=s0, target_bits=lead_to, controller=lead_spec, duration_s=15,
                   label=gains(lead_spec))  # fmt: skip
    p_ideal = ctx.run(start_bits=s0, target_bits=p_to, controller=p_spec,
                      effects=HardwareEffects.ideal(), duration_s=8,
                      label=f"P, Kp = {p_spec.kp:g}, linear")  # fmt: skip
    f1, _ = plot_positions(
        [p, p_ideal], "P control: the dead zone leaves a steady-state error", linkage=ctx.linkage
    )
    f2 = plot_results(
        [lead], f"Pre-existing lead controller, {s0:g} -> {lead_to:g} BITS", linkage=ctx.linkage
    )
    fr, u_max = ctx.profile.friction, ctx.profile.limits.u_max_bits
    return Section(
        "uncompensated",
        "Why the P and lead controllers fail",
        [
            f"With proportional control the actuator stalls as soon as Kp |e| falls inside the "
            f"{fr.deadzone_up_bits:+g} / {fr.deadzone_down_bits:+g} bit dead zone: the "
            f"{p_to - s0:g}-BITS move stops {p.metrics.steady_state_error_bits:.0f} BITS short, "
            "where the linear loop would have none.",
            f"The pre-existing lead compensator asks for {lead.metrics.peak_u_bits:,.0f} bits on "
            f"a {lead_to - s0:g}-BITS step ({lead.metrics.peak_u_bits / u_max:,.0f}x the "
            f"{u_max:g} the PWM can give): the input saturates for "
            f"{lead.metrics.saturated_s:.1f} s and the design is no longer the one analysed.",
        ],
        tables=[
            Table(
                "Uncompensated controllers",
                METRIC_COLS,
                [metric_row(r.scenario.label, r) for r in (p, p_ideal, lead)],
            )
        ],
        figures=[
            Figure("p_deadzone", "P control with and without the dead zone.", f1),
            Figure("lead_saturation", "The lead controller saturates the input.", f2),
        ],
        data={
            "p_sse_bits": p.metrics.steady_state_error_bits,
            "lead_peak_u_bits": lead.metrics.peak_u_bits,
        },
    )


def trajectory_section(ctx: ReportContext) -> Section:
    pi = CANDIDATES["PI"]
    start, big, near = (
        ctx.thesis_bits(LARGE[0]),
        ctx.thesis_bits(LARGE[1]),
        ctx.thesis_bits(SMALL[1]),
    )
    acc = ControllerSpec("pi", kp=pi.kp, ki=pi.ki, acc_limit=2500)

    def move(target, label, trajectory=TRAJECTORY, controller=pi):
        return ctx.run(
            start_bits=start,
            target_bits=target,
            controller=controller,
            trajectory=trajectory,
            effects=CORRECTED,
            label=label,
        )

    span = f"{start:g} -> {big:g}"
    small = move(near, f"PI + trapezoid, {near - start:g} BITS")
    small_pi = move(near, f"PI only, {near - start:g} BITS", None)
    large = move(big, f"PI + trapezoid, {span}")
    large_pi = move(big, f"PI only, {span}", None)
    large_acc = move(big, f"PI, acc. limit {acc.acc_limit:g}, {span}", None, acc)
    m = large.metrics
    hw = ctx.thesis_antenna  # the thesis's hardware results are the reference of its antenna
    sm = small.metrics
    text = [
        f"{gains(pi)} with a symmetric trapezoid ({trapezoid(TRAJECTORY)}) and the feed-forward "
        f"correction gain {CORRECTED.correction:g}, on the default hardware effects.",
        f"The {span} BITS move ({ctx.deg(start):.0f} -> {ctx.deg(big):.0f} deg) settles in "
        f"{m.settling_time_s:.1f} s with {m.overshoot_pct:.1f} % overshoot and a "
        f"{m.steady_state_error_bits:.0f}-BITS final error, without saturating"
        + (" (hardware: < 12 s, < 1 %)" if hw else "")
        + f". Without the trajectory the input saturates for {large_pi.metrics.saturated_s:.1f} s "
        f"and the integral winds up to a {large_pi.metrics.overshoot_pct:.0f} % overshoot; an "
        f"accumulated-error limit of {acc.acc_limit:g} cuts it to "
        f"{large_acc.metrics.overshoot_pct:.1f} %, but the input still saturates for "
        f"{large_acc.metrics.saturated_s:.1f} s.",
        f"The {near - start:g}-BITS move overshoots {sm.overshoot_pct:.0f} %"
        + (" (hardware 16 %)" if hw else "")
        + " and "
        + (
            f"then hunts by {sm.residual_oscillation_bits:.0f} BITS (PI control against stiction)."
            if sm.residual_oscillation_bits > 0
            else f"comes to rest {abs(sm.steady_state_error_bits):.0f} BITS from the target after "
            f"{sm.settling_time_s:.1f} s" + (" (hardware about 4 s)." if hw else ".")
        ),
    ]
    return Section(
        "trajectory",
        "PI control with trajectory generation",
        text,
        tables=[
            Table(
                "PI with and without trajectory generation",
                METRIC_COLS,
                [
                    metric_row(r.scenario.label, r)
                    for r in (small_pi, small, large_pi, large_acc, large)
                ],
            )
        ],
        figures=[
            Figure(
                "pi_traj_small",
                f"PI + trapezoid, {near - start:g}-BITS move (thesis Figs 4.36-4.38).",
                plot_results(
                    [small_pi, small], "Small move: PI alone vs PI + trapezoid", linkage=ctx.linkage
                ),
            ),
            Figure(
                "pi_traj_large",
                f"PI + trapezoid, {span} BITS (thesis Figs 4.39-4.41).",
                plot_results(
                    [large_pi, large_acc, large],
                    "Large move: saturation, accumulated-error limit, trapezoid",
                    linkage=ctx.linkage,
                ),
            ),
        ],
        data={
            "small": small.metrics.to_dict(),
            "large": m.to_dict(),
            "large_no_trajectory": large_pi.metrics.to_dict(),
        },
    )


def _disturbance_cases(on, normal, strong, gust, reflector_kg, feedhorn_kg) -> list:
    """The disturbances applied while holding: (name, effects, disturbances)."""
    return [
        (
            "gravity (constant g_corr, dead zone off)",
            HardwareEffects(correction=1.5, gravity="constant", deadzone=False),
            Disturbances(),
        ),
        (
            f"{reflector_kg:g} kg behind the reflector",
            CORRECTED,
            Disturbances(load_kg=reflector_kg, onset_s=on),
        ),
        (
            f"{feedhorn_kg:g} kg on the feedhorn",
            CORRECTED,
            Disturbances(load_kg=feedhorn_kg, load_at="feedhorn", onset_s=on),
        ),
        (f"normal wind {normal:g} m/s", CORRECTED, Disturbances(wind_m_s=normal, onset_s=on)),
        (f"strong wind {strong:g} m/s", CORRECTED, Disturbances(wind_m_s=strong, onset_s=on)),
        (
            f"strong wind {strong:g} m/s with {gust:g} m/s gusts "
            f"({Disturbances().gust_period_s:g} s)",
            CORRECTED,
            Disturbances(wind_m_s=strong, gust_m_s=gust, onset_s=on),
        ),
    ]


def _hold_row(r: SimResult) -> list:
    """A hold's row: case, max |error|, final error, recovery within 1 BIT, peak |u|."""
    e = r.error_bits
    return [
        r.scenario.label,
        float(np.max(np.abs(e))),
        float(e[-1]),
        r.recovery_time_s(1.0),
        r.metrics.peak_u_applied_bits,
    ]


def _disturbance_words(ctx: ReportContext, hold_deg, on, normal, strong) -> list[str]:
    """The disturbance section's text."""
    d = ctx.profile.disturbance
    return [
        f"The PI loop holds {hold_deg:g} deg while a load or the wind is applied at t = "
        f"{on:g} s (flat plate, c_d {d.wind_drag_coefficient:g}, A_F {d.wind_area_m2:g} m^2, "
        f"1/2 rho V^2 c_d A face-on: {wind_force_n(normal, ctx.profile):.1f} N at {normal:g} "
        f"m/s, {wind_force_n(strong, ctx.profile):.1f} N at {strong:g} m/s, a torque about the "
        "elevation axis through the centre of pressure); the gravity case runs the actuator-only model's g_corr without the dead "
        "zone (thesis Fig. 4.29).",
        "Whatever stays inside the stiction band (normal wind, the reflector load) is simply "
        "held; strong wind and gusts push the antenna by a few BITS and the integral action "
        "brings it back. The load lever arms are an assumption of the profile (the source "
        "gives none).",
    ]


def disturbance_section(ctx: ReportContext) -> Section:
    pi = CANDIDATES["PI"]
    hold_deg, from_deg = 50.0, 40.0
    hold = ctx.bits(hold_deg)
    on = 1.0
    normal, strong, gust, reflector_kg, feedhorn_kg = 7.0, 15.0, 5.0, 14.0, 7.0
    cases = _disturbance_cases(on, normal, strong, gust, reflector_kg, feedhorn_kg)
    runs = [
        ctx.run(
            start_bits=hold,
            target_bits=hold,
            controller=pi,
            effects=fx,
            disturbances=d,
            duration_s=12,
            label=name,
        )
        for name, fx, d in cases
    ]
    rows = [_hold_row(r) for r in runs]
    move = [
        ctx.run(
            start_bits=ctx.bits(from_deg),
            target_bits=hold,
            controller=pi,
            trajectory=TRAJECTORY,
            effects=CORRECTED,
            disturbances=Disturbances(wind_m_s=v),
            duration_s=12,
            label=f"{from_deg:g} -> {hold_deg:g} deg, wind {v:g} m/s",
        )
        for v in (0.0, strong)
    ]
    f1, ax = plot_positions(
        runs,
        f"Holding {hold:.0f} BITS ({hold_deg:g} deg); disturbance from t = {on:g} s",
        what="error",
        linkage=ctx.linkage,
    )
    f2, _ = plot_positions(
        move,
        f"PI + trapezoid move {from_deg:g} -> {hold_deg:g} deg in strong wind",
        what="error",
        linkage=ctx.linkage,
    )
    return Section(
        "disturbances",
        "Disturbance rejection",
        [
            *_disturbance_words(ctx, hold_deg, on, normal, strong),
        ],
        tables=[
            Table(
                f"Step disturbances while holding {hold_deg:g} deg",
                [
                    "case",
                    "max |error| [BITS]",
                    "final error [BITS]",
                    "back within 1 BIT at [s]",
                    "peak |u| [bits]",
                ],
                rows,
            ),
            Table(
                "A move in strong wind",
                METRIC_COLS,
                [metric_row(r.scenario.label, r) for r in move],
            ),
        ],
        figures=[
            Figure("disturbances_hold", "Error while holding, per disturbance.", f1),
            Figure("disturbances_move", "Error of a move with and without strong wind.", f2),
        ],
        data={
            r.scenario.label: {"max_abs_error_bits": row[1], "final_error_bits": row[2]}
            for r, row in zip(runs, rows, strict=True)
        },
    )


def filters_section(ctx: ReportContext) -> Section:
    T = ctx.profile.controller.period_s
    pn, pl = CANDIDATES["PI-notch"], CANDIDATES["PID-LPF"]
    nb, na = notch_coefficients(*pn.notch, *pn.notch_poles, T)
    lb, la = lowpass_coefficients(*pl.lpf, T)
    top_deg, low_deg = 66.0, 40.0
    start, target = ctx.bits(top_deg), ctx.bits(low_deg)
    slow = TrajectorySpec(350.0, 100.0)  # thesis 4.43: a slow acceleration of 100 BITS/s^2
    runs = []
    for name, spec in (("PI", CANDIDATES["PI"]), ("PI-notch", pn), ("PID-LPF", pl)):
        runs.append(
            ctx.run(
                start_bits=start,
                target_bits=target,
                controller=spec,
                trajectory=slow,
                plant="flexible",
                effects=CORRECTED,
                duration_s=15,
                label=f"{name}, slow acceleration",
            )
        )
    rows = []
    for r in runs:
        q = r.feedhorn_deflection_mm
        rows.append(
            [
                r.scenario.label,
                float(np.max(np.abs(q))) * 1000,
                r.metrics.overshoot_pct,
                r.metrics.settling_time_s,
                r.metrics.steady_state_error_bits,
            ]
        )
    fig, _ = plot_deflection(
        runs, f"Flexible plant, {top_deg:g} -> {low_deg:g} deg with a slow acceleration"
    )
    return Section(
        "filters",
        "Notch and low-pass filter designs",
        [
            f"The notch ({notch(pn)}) on the control input removes the feedhorn frequency from "
            f"the drive; the second-order low-pass ({lowpass(pl)}) smooths the differentiated "
            "error of the PID. Both are discretised by backward Euler, as the firmware runs them.",
            f"Moving down from {top_deg:g} deg with a slow acceleration ({trapezoid(slow)}) is "
            "where the hardware showed the feedhorn ringing; the table compares the feedhorn "
            "deflection.",
        ],
        tables=[
            Table(
                f"Difference equations (T = {T:g} s)",
                ["filter", "b", "a"],
                [
                    [f"notch {notch(pn)}", _v(nb), _v(na)],
                    [f"low-pass {lowpass(pl)}", _v(lb), _v(la)],
                ],
            ),
            Table(
                f"Moving down from {top_deg:g} deg (flexible plant)",
                [
                    "run",
                    "peak feedhorn deflection [um]",
                    "overshoot [%]",
                    "settling [s]",
                    "steady-state error [BITS]",
                ],
                rows,
            ),
        ],
        figures=[
            Figure(
                "filters_deflection",
                f"Feedhorn deflection moving down from {top_deg:g} deg (the PI-notch and PID-LPF "
                "curves differ from the PI by the filters' effect; see the table's peaks).",
                fig,
            )
        ],
        data={
            "notch": {"b": nb.tolist(), "a": na.tolist()},
            "lowpass": {"b": lb.tolist(), "a": la.tolist()},
        },
    )


def _v(a) -> str:
    return "[" + ", ".join(f"{x:.4f}" for x in a) + "]"
