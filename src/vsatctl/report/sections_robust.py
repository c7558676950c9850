"""Report sections: Monte-Carlo robustness of each candidate controller, and the verdict."""

from __future__ import annotations

import math

from ..control import ControllerSpec
from ..figures.montecarlo import plot_montecarlo
from ..sim.montecarlo import run_montecarlo
from .context import CANDIDATES, CORRECTED, LARGE, TRAJECTORY, ReportContext
from .model import Figure, Section, Table
from .sections_analysis import stability_margins

N_SCENARIOS = 5000  # per candidate (the full report); tests use N_FAST
N_FAST = 300
SEED = 1

#: the verdict's candidates: label -> (controller, with trajectory, plant it was designed on)
VERDICT = {
    "PI (no trajectory)": (CANDIDATES["PI"], False, "actuator"),
    "PI + trapezoid": (CANDIDATES["PI"], True, "actuator"),
    "PI-notch + trapezoid": (CANDIDATES["PI-notch"], True, "flexible"),
    "PID-LPF + trapezoid": (CANDIDATES["PID-LPF"], True, "flexible"),
}


def robustness_section(ctx: ReportContext) -> Section:
    n = N_FAST if ctx.fast else N_SCENARIOS
    figs, rows = [], []
    results = {}
    for label, (spec, traj, _plant) in VERDICT.items():
        res = run_montecarlo(
            n,
            controller=spec,
            trajectory=TRAJECTORY if traj else None,
            seed=SEED,
            profile=ctx.profile,
        )
        results[label] = res
        s, f = res.summary, res.failures
        rows.append(
            [
                label,
                f["rate"] * 100,
                s["overshoot_pct"]["p50"],
                s["overshoot_pct"]["p95"],
                s["settling_time_s"]["p95"],
                s["steady_state_error_bits"]["max"],
                s["peak_u_bits"]["p95"],
                f["by_spec"]["overshoot"],
                f["by_spec"]["peak_input"],
                f["by_spec"]["settling"] + f["by_spec"]["steady_state_error"],
            ]
        )
        key = "mc_" + "".join(ch if ch.isalnum() else "_" for ch in label.lower()).strip("_")
        figs.append(
            Figure(
                key,
                f"Monte-Carlo distributions and worst cases: {label}.",
                plot_montecarlo(res, f"{label}: {n} scenarios (seed {SEED})"),
            )
        )
    any_res = next(iter(results.values()))
    specs = any_res.failures["specs"]
    worst = [
        [
            label,
            w["index"],
            ", ".join(w["failed"]),
            w["params"]["start_bits"],
            w["params"]["target_bits"],
            w["params"]["wind_m_s"],
            w["params"]["load_kg"],
            w["params"]["moving_mass_kg"],
            w["params"]["antenna_radius_m"],
            w["metrics"]["overshoot_pct"],
            w["metrics"]["peak_u_bits"],
        ]
        for label, r in results.items()
        for w in r.worst[:2]
    ]
    sp = any_res.config["spread"]
    return Section(
        "robustness",
        "Robustness: Monte-Carlo over the uncertain parameters",
        [
            f"{n} scenarios per candidate on the {any_res.config['plant']} plant: the thesis's "
            f"inconclusive Mm {_pm(sp['moving_mass_kg'])}, Ra {_pm(sp['antenna_radius_m'])} and "
            f"coulomb friction {_pm(sp['coulomb_n'])}, the dead zone "
            f"{_pm(sp['deadzone_up_bits'])}, loads {_range(sp['load_kg'], 'kg')}, wind "
            f"{_range(sp['wind_m_s'], 'm/s')}, start and target anywhere in the operating range "
            f"(seed {SEED}; vsatctl montecarlo reproduces any of them).",
            f"A run fails when it overshoots more than {specs['max_overshoot_pct']:g} %, does not "
            f"settle, ends more than {specs['max_abs_sse_bits']:g} BITS off, or asks for more than "
            f"{specs['max_peak_u_bits']:g} bits. Overshoot in percent is severe on short moves "
            "(one BIT of a 20-BITS move is 5 %); the worst cases list the parameters behind them.",
        ]
        + (["(Test build: a reduced sweep.)"] if ctx.fast else []),
        tables=[
            Table(
                "Failure rate and distributions per candidate",
                [
                    "candidate",
                    "failure rate [%]",
                    "overshoot p50 [%]",
                    "overshoot p95 [%]",
                    "settling p95 [s]",
                    "max |sse| [BITS]",
                    "peak |u| p95 [bits]",
                    "overshoot failures",
                    "input failures",
                    "settling / sse failures",
                ],
                rows,
            ),
            Table(
                "Worst cases (two per candidate)",
                [
                    "candidate",
                    "scenario",
                    "failed",
                    "start [BITS]",
                    "target [BITS]",
                    "wind [m/s]",
                    "load [kg]",
                    "Mm [kg]",
                    "Ra [m]",
                    "overshoot [%]",
                    "peak |u| [bits]",
                ],
                worst,
            ),
        ],
        figures=figs,
        data={label: r.to_dict() for label, r in results.items()},
        verdict_input={label: {"failure_rate": r.failures["rate"]} for label, r in results.items()},
    )


def _pm(p) -> str:
    """'+/- 50 %' of a sampled range {low, high} around its middle (or the fixed value)."""
    if not isinstance(p, dict):
        return f"fixed at {p:g}"
    lo, hi = p["low"], p["high"]
    mid = (lo + hi) / 2
    return f"+/- {100 * (hi - lo) / 2 / abs(mid):.0f} %" if mid else f"{lo:g}..{hi:g}"


def _range(p, unit: str) -> str:
    if not isinstance(p, dict):
        return f"{p:g} {unit}"
    return f"{p['low']:g}-{p['high']:g} {unit}"


def verdict_section(ctx: ReportContext, inputs: dict[str, dict] | None = None) -> Section:
    """The candidates compared; ``inputs`` are the other sections' verdict inputs (candidate ->
    {"large": StepMetrics of the large move on its design plant, "failure_rate": ...}); what
    is missing is computed here."""
    inputs = inputs or {}
    rows, scored = [], []
    for label, (spec, traj, plant) in VERDICT.items():
        got = inputs.get(label, {})
        large = got.get("large") or _large_move(ctx, label, spec, traj, plant)
        margins = stability_margins(ctx, spec, plant)
        rate = got.get("failure_rate", math.nan)
        rows.append(
            [
                label,
                plant,
                large.overshoot_pct,
                large.settling_time_s,
                large.steady_state_error_bits,
                large.peak_u_bits,
                margins["phase_margin_deg"],
                "yes" if margins["discrete_stable"] else "no",
                rate * 100,
            ]
        )
        ok = margins["stable"] and margins["discrete_stable"] and large.saturated_s == 0
        scored.append((not ok, rate, large.settling_time_s, label))
    best = min(scored)[3]
    for r in rows:
        if r[0] == best:
            r[0] = {"best": True, "value": f"{best} (recommended)"}
    return Section(
        "verdict",
        "Verdict",
        [
            f"Each candidate on the {ctx.thesis_bits(LARGE[0]):g} -> {ctx.thesis_bits(LARGE[1]):g} "
            f"BITS move (all hardware effects, correction {CORRECTED.correction:g}), "
            "its phase margin and discrete stability on the plant it was designed on, and its "
            "Monte-Carlo failure rate. The recommendation is the stable, unsaturated candidate "
            "with the lowest failure rate (then the fastest settling).",
            f"Recommended: {best}.",
        ],
        tables=[
            Table(
                "Verdict: all candidate controllers",
                [
                    "controller",
                    "design plant",
                    "overshoot [%]",
                    "settling 2 % [s]",
                    "steady-state error [BITS]",
                    "peak |u| asked [bits]",
                    "phase margin [deg]",
                    "discrete stable",
                    "robustness failure rate [%]",
                ],
                rows,
            )
        ],
        data={
            "recommended": best,
            "rows": [[c if not isinstance(c, dict) else c["value"] for c in r] for r in rows],
        },
    )


def _large_move(ctx: ReportContext, label: str, spec: ControllerSpec, traj: bool, plant: str):
    r = ctx.run(
        start_bits=ctx.thesis_bits(LARGE[0]),
        target_bits=ctx.thesis_bits(LARGE[1]),
        controller=spec,
        trajectory=TRAJECTORY if traj else None,
        plant=plant,
        effects=CORRECTED,
        label=label,
    )
    return r.metrics
