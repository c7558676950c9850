"""Report section: the verdict (issue 15 item 3), first in the page.

Every candidate (the thesis's loops, the beyond-PI loop of issue 14 and the loop
``vsatctl tune`` finds with the budget below) is judged on the same plants, with every hardware
effect (:data:`vsatctl.design.space.DESIGN_EFFECTS`), and the same Monte-Carlo samples against
the physical specs of the profile's ``[specs]`` (:func:`vsatctl.design.compare.compare_candidates`).
The in-report tune starts from the thesis's loop and the beyond-PI loop
(:func:`vsatctl.design.tune.seeds`), so it has a passing point from its second trial and its
winner is at worst the beyond-PI loop.  The comparison is kept in the context's cache: the
robustness section shows its distributions.
"""

from __future__ import annotations

from ..design.compare import (
    PLANT_WORDS,
    VERDICT_PLANTS,
    Candidate,
    Comparison,
    compare_candidates,
)
from ..design.space import BASELINE, DESIGN_EFFECTS, beyond_pi_loop, design_loop
from ..design.specs import PhysicalSpecs
from ..design.tune import DEFAULT_MAX_FAILURE_RATE, TuneResult, tune
from ..figures.tune import plot_tune
from ..loop import ResolvedLoop, resolve_loop
from .context import CANDIDATES, TRAJECTORY, ReportContext
from .model import Figure, Section, Table
from .sections_analysis import stability_margins
from .text import loss_cell

#: the verdict's sample (every candidate, every plant); tests use the fast sizes
VERDICT_N, VERDICT_N_FAST = 2000, 200
VERDICT_SEED = 1
#: the tuning run inside the report: candidate evaluations, samples per candidate, the
#: verification sample (a modest budget: the report stays near a minute on 2 cores)
TUNE_BUDGET, TUNE_BUDGET_FAST = 60, 6
TUNE_N, TUNE_N_FAST = 300, 64
TUNE_VERIFY_N, TUNE_VERIFY_N_FAST = 2000, 128
TUNE_SEED = 1
TUNED = "tuned loop (vsatctl tune)"
BEYOND = "beyond-PI loop"
#: the linear model whose margins the summary shows (the same for every candidate)
LINEAR_PLANT = "flexible"


def _beyond_note(ctx: ReportContext, loop: ResolvedLoop) -> str:
    own = resolve_loop(ctx.profile)
    if own.controller == loop.controller and own.trajectory == loop.trajectory:
        return "the profile's [loop]"
    return "issue 14's loop (vsatctl.design.space.BEYOND_PI_PARAMS)"


def _candidates(ctx: ReportContext, tuned: ResolvedLoop) -> list[Candidate]:
    pi, pn, pl = CANDIDATES["PI"], CANDIDATES["PI-notch"], CANDIDATES["PID-LPF"]
    fx = DESIGN_EFFECTS
    beyond = beyond_pi_loop(ctx.profile)
    return [
        Candidate("PI, no trajectory", design_loop(pi, None, effects=fx), "the thesis's PI, a step"),
        Candidate("PI + trapezoid (thesis)", BASELINE, "the thesis's loop"),
        Candidate(
            "PI-notch + trapezoid",
            design_loop(pn, TRAJECTORY, effects=fx),
            "designed for the feedhorn mode",
        ),
        Candidate(
            "PID-LPF + trapezoid",
            design_loop(pl, TRAJECTORY, effects=fx),
            "designed for the feedhorn mode",
        ),
        Candidate(BEYOND, beyond, _beyond_note(ctx, beyond)),
        Candidate(TUNED, tuned, "found by vsatctl tune in this report"),
    ]


def run_tune(ctx: ReportContext) -> TuneResult:
    """The report's tuning run (cached): deterministic with its seed."""
    if "tune" not in ctx.cache:
        f = ctx.fast
        ctx.cache["tune"] = tune(
            budget=TUNE_BUDGET_FAST if f else TUNE_BUDGET,
            seed=TUNE_SEED,
            n=TUNE_N_FAST if f else TUNE_N,
            verify_n=TUNE_VERIFY_N_FAST if f else TUNE_VERIFY_N,
            profile=ctx.profile,
            specs=PhysicalSpecs.from_profile(ctx.profile),
        )
    return ctx.cache["tune"]


def comparison(ctx: ReportContext) -> Comparison:
    """Every candidate on :data:`VERDICT_PLANTS`, the same samples (cached)."""
    if "comparison" not in ctx.cache:
        t = run_tune(ctx)
        ctx.cache["comparison"] = compare_candidates(
            _candidates(ctx, t.winner.loop),
            n=VERDICT_N_FAST if ctx.fast else VERDICT_N,
            seed=VERDICT_SEED,
            plants=VERDICT_PLANTS,
            max_failure_rate=DEFAULT_MAX_FAILURE_RATE,
            profile=ctx.profile,
            specs=PhysicalSpecs.from_profile(ctx.profile),
        )
    return ctx.cache["comparison"]


def _pct(x: float) -> str:
    return f"{100 * x:.2f} %"


def _rate_cell(j) -> str:
    lo, hi = j.ci95
    return f"{100 * j.rate:.2f} ({100 * lo:.2f}-{100 * hi:.2f})"


def _loop_words(loop: ResolvedLoop) -> str:
    c = loop.controller
    vals = [v for v in (c.kp, c.ki, c.kd) if v is not None]
    g = f"{c.kind.upper()} " + "/".join(f"{v:.4g}" for v in vals)
    if c.acc_limit is not None:
        g += f", accumulated-error limit {c.acc_limit:.4g}"
    if c.anti_windup in ("conditional", "back-calculation"):
        g += f", {c.anti_windup} anti-windup"
    if c.feedforward:
        g += f", feed-forward {c.feedforward:.3g}"
    t, sh = loop.trajectory, loop.shaper
    words = f"{g}, {'no trajectory' if t is None else t.label()}"
    return words + ("" if sh is None else f", {sh.label()}")


_EFFECT_WORDS = {
    "saturation": "input saturation",
    "current_limit": "current limit",
    "deadzone": "dead zone",
    "friction": "friction",
    "integer_pwm": "integer PWM counts",
    "integer_bits": "integer potentiometer counts",
    "end_stops": "end stops",
    "delay": "the one-period computational delay",
}


def _effects_words(fx) -> str:
    on = [w for n, w in _EFFECT_WORDS.items() if getattr(fx, n)]
    grav = {"linkage": "gravity through the linkage", "constant": "constant gravity"}
    if fx.gravity in grav:
        on.append(grav[fx.gravity])
    return ", ".join(on) + f", correction gain {fx.correction:g}"


def _q(j, metric: str, q: str = "p95", beam=None):
    """A quantile cell ("not reached" when a run that never reached it decides it; a loss in
    dB through :func:`~vsatctl.report.text.loss_cell`)."""
    v = j.quantile(metric, q)
    if v is None:
        return "not reached"
    return v if beam is None else loss_cell(v, beam)


def _fail_words(cmp_: Comparison, label: str) -> str:
    """A failing candidate with its failure rate on each plant."""
    v = cmp_[label]
    return f"{label} ({', '.join(f'{p} {_pct(v.on[p].rate)}' for p in cmp_.plants)})"


def _head_words(cmp_: Comparison) -> str:
    """The verdict's first sentence: the recommended loop, or that none passes."""
    passing, failing, rec = cmp_.passing(), cmp_.failing(), cmp_.recommended
    if rec is None:
        return (
            f"<b>No candidate passes.</b> None meets the specs in at least "
            f"{_pct(1 - cmp_.max_failure_rate)} of the runs on every plant judged, so none is "
            "recommended: "
            + "; ".join(_fail_words(cmp_, x) for x in failing)
            + "."
        )
    return f"<b>Recommended: {rec}.</b> Passing: {', '.join(passing)}. " + (
        "Not passing: " + "; ".join(_fail_words(cmp_, x) for x in failing) + "."
        if failing
        else "Every candidate passes."
    )


def _tuned_words(cmp_: Comparison, t: TuneResult) -> str:
    """How the tuned loop was found, verified, and judged here."""
    tw, limit, rec = t.config, cmp_.max_failure_rate, cmp_.recommended
    tuned = cmp_[TUNED]
    return (
        f"The tuned loop is {_loop_words(tuned.candidate.loop)}: vsatctl tune with a budget of "
        f"{tw['budget']} candidate evaluations, {tw['n']} samples each (seed {tw['seed']}, "
        f"{tw['plant']} plant; its first trials are the thesis's loop and the beyond-PI loop), "
        f"verified on {tw['verify_n']} fresh samples at "
        f"{_pct(t.winner.sample.rate)} (95 % CI {_pct(t.winner.ci95[0])}-{_pct(t.winner.ci95[1])})"
        + (
            ""
            if t.verified
            else ", which is over the limit: the tuning found no loop that "
            "verifies within it at this budget"
        )  # fmt: skip
        + f". It {'passes' if tuned.passes(limit) else 'does not pass'} here, on another "
        f"fresh sample, and is {'recommended' if rec == TUNED else 'not recommended'}."
    )


def _tune_figure(t: TuneResult) -> Figure:
    """The report's tuning run as a figure."""
    tw = t.config
    return Figure(
        "verdict_tune",
        f"The report's tuning run: every candidate's mean time to transmit against its failure "
        f"rate on the tuning sample ({tw['n']} runs), the Pareto front, the limit, and the "
        f"thesis loop and the winner on the verification sample ({tw['verify_n']} runs).",
        plot_tune(t),
    )


def _short_words(cmp_: Comparison, t: TuneResult) -> str:
    """The verdict's second paragraph: the sample, the pass rule, the tuning budget."""
    tw, plants = t.config, cmp_.plants
    return (
        f"Every candidate on the same {cmp_.n} Monte-Carlo samples on the "
        + " and the ".join(f"<b>{p}</b>" for p in plants)
        + f" plant{'s' if len(plants) > 1 else ''}; a candidate passes when at most "
        f"{_pct(cmp_.max_failure_rate)} of its runs break a pointing spec on every plant. The "
        f"tuned loop is what vsatctl tune found here with a budget of {tw['budget']} candidate "
        f"evaluations (seed {tw['seed']}). How the candidates are judged follows the tables."
    )


def _method_words(cmp_: Comparison, tuned_words: str) -> list[str]:
    """How the verdict judges (the method section's paragraphs)."""
    specs, plants, limit = cmp_.specs, cmp_.plants, cmp_.max_failure_rate
    b = specs.beam
    return [
        f"Every candidate runs on the same {cmp_.n} Monte-Carlo samples (seed {cmp_.seed}: the "
        "same antennas, loads, winds and moves for all) on each plant: "
        + "; ".join(f"<b>{p}</b> = {PLANT_WORDS.get(p, p)}" for p in plants)
        + ". Every plant has every hardware effect: "
        + _effects_words(DESIGN_EFFECTS)
        + ". Today's plant models are separate, so each candidate is judged on all of them "
        "(the notch and low-pass designs target the feedhorn mode); one constant "
        "(<code>vsatctl.design.compare.VERDICT_PLANTS</code>) switches the verdict to a "
        f"combined plant when it lands. A candidate passes when at most {_pct(limit)} of its "
        "runs fail on every plant.",
        "A run fails when it breaks any of the profile's pointing specs: "
        + "; ".join(specs.describe().values())
        + f". Losses in dB are at the top of the Tx band ({b.tx_freq_ghz[1]:g} GHz, "
        f"{b.diameter_m:g} m dish: beamwidth {b.tx_beamwidth_deg:.3f} deg). A calculated input "
        f"above {specs.windup_u_bits:g} bits is reported (windup), not a failure. Failure counts "
        'are per spec and "any spec" (a run that breaks two specs counts once in it); they '
        "are never added up.",
        tuned_words,
        "Settling is the first time after which the error stays within "
        f"+/-{specs.settling_band_deg:g} deg, measured from the command (the start of the "
        "move) and from the end of the planned move (the trajectory's duration, with the "
        "S-curve's averaging window and the shaper's last impulse; without a trajectory the "
        "move at the actuator's top speed). The mean time to transmit is over "
        "the representative moves on the nominal plant (the slower of the plants).",
    ]


def _summary_and_counts(ctx: ReportContext, cmp_: Comparison) -> tuple[list, list]:
    """The rows of the verdict table and of the failures-per-spec table."""
    limit, rec, plants = cmp_.max_failure_rate, cmp_.recommended, cmp_.plants
    summary, counts = [], []
    for v in cmp_.verdicts:
        ok = v.passes(limit)
        name = {"best": True, "value": f"{v.label} (recommended)"} if v.label == rec else v.label
        lin = stability_margins(ctx, v.candidate.loop.controller, LINEAR_PLANT)
        summary.append(
            [name, _loop_words(v.candidate.loop), "PASSES" if ok else "fails"]
            + [_rate_cell(v.on[p]) for p in plants]
            + [
                v.objective_s,
                lin["phase_margin_deg"],
                "yes" if lin["stable"] and lin["discrete_stable"] else "no",
            ]
        )
        for p in plants:
            j = v.on[p]
            bs = j.sample.by_spec()
            counts.append(
                [v.label, p]
                + [bs[s] for s in j.sample.names]
                + [bs["any"], j.sample.n, int(j.sample.windup.sum())]
            )
    return summary, counts


#: the pointing-and-timing table's columns after candidate and plant: (metric, header, in dB)
_POINTING_COLUMNS = (
    ("overshoot_deg", "overshoot p95 [deg]", False),
    ("overshoot_db", "overshoot p95 [dB]", True),
    ("final_error_deg", "|final error| p95 [deg]", False),
    ("final_error_db", "|final error| p95 [dB]", True),
    ("time_to_transmit_s", "time to transmit p95 [s]", False),
    ("inhibit_s", "transmit inhibited p95 [s]", False),
    ("settling_abs_s", "settling from start p95 [s]", False),
    ("settling_after_plan_s", "settling after plan end p95 [s]", False),
    ("peak_u_bits", "peak calculated input p95 [bits]", False),
)


def _verdict_tables(ctx: ReportContext, cmp_: Comparison) -> list[Table]:
    """The verdict's three tables: the verdict, failures per spec, pointing and timing."""
    specs, limit, plants = cmp_.specs, cmp_.max_failure_rate, cmp_.plants
    b = specs.beam
    summary, counts = _summary_and_counts(ctx, cmp_)
    names = cmp_.verdicts[0].on[plants[0]].sample.names
    desc = specs.describe()
    return [
        Table(
            "Verdict: every candidate on the same plants and samples",
            ["candidate", "loop", "verdict"]
            + [f"{p} plant: failure rate [%] (95 % CI)" for p in plants]
            + [
                "mean time to transmit [s]",
                f"{LINEAR_PLANT} linear loop: phase margin [deg]",
                "linear loop stable (continuous and sampled)",
            ],
            summary,
            note=f"Pass: failure rate <= {_pct(limit)} on every plant. The margins are "
            f"of the nominal linear {LINEAR_PLANT} model without the hardware effects "
            "(informative; the pass/fail is the Monte-Carlo's).",
        ),
        Table(
            "Failures per spec (runs; never summed: 'any spec' counts each failing run once)",
            ["candidate", "plant"]
            + [f"{s}: {desc[s]}" for s in names]
            + ["any spec", "runs", "windup (reported, not a failure)"],
            counts,
        ),
        Table(
            "Pointing and timing (p95 over the runs; deg and dB of pointing loss)",
            ["candidate", "plant"] + [h for _, h, _ in _POINTING_COLUMNS],
            [
                [v.label, p]
                + [_q(v.on[p], m, beam=b if db else None) for m, _, db in _POINTING_COLUMNS]
                for v in cmp_.verdicts
                for p in plants
            ],
        ),
    ]


def _verdict_data(cmp_: Comparison, t: TuneResult) -> dict:
    """The verdict section's data (its JSON)."""
    tw = t.config
    return {
        "recommended": cmp_.recommended,
        "passing": cmp_.passing(),
        "failing": cmp_.failing(),
        "comparison": cmp_.to_dict(),
        "tune": {k: tw[k] for k in ("budget", "seed", "n", "verify_n", "plant", "max_failure_rate")}
        | {
            "verified": t.verified,
            "failure_rate": t.winner.sample.rate,
            "failure_rate_ci95": list(t.winner.ci95),
            "objective_s": t.winner.moves.objective_s,
            "loop": t.winner.loop.to_dict(),
        },
    }


def verdict_section(ctx: ReportContext) -> Section:
    cmp_ = comparison(ctx)
    t = run_tune(ctx)
    text = [_head_words(cmp_), _short_words(cmp_, t)]
    if ctx.fast:
        text.append("(Test build: reduced samples and tuning budget.)")
    ctx.cache["verdict_method"] = (_method_words(cmp_, _tuned_words(cmp_, t)), _tune_figure(t))
    return Section(
        "verdict",
        "Verdict: which loops meet the pointing specs",
        text,
        tables=_verdict_tables(ctx, cmp_),
        data=_verdict_data(cmp_, t),
    )


def method_section(ctx: ReportContext) -> Section:
    """How the verdict judges (after its tables): plants, specs, the tuning run, settling."""
    if "verdict_method" not in ctx.cache:
        verdict_section(ctx)
    text, fig = ctx.cache["verdict_method"]
    return Section(
        "verdict_method",
        "How the verdict judges the candidates",
        list(text),
        figures=[fig],
    )
