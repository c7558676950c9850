"""Report sections built on the LTI analysis: PI design with the thesis's tables, filter tables,
and the stability margins the verdict uses."""

from __future__ import annotations

import numpy as np

from ..analysis import analyze_loop, thesis_tables
from ..analysis.lti import conjugate_groups
from ..analysis.thesis_tables import ThesisTable
from ..control import ControllerSpec
from ..figures.analysis import write_thesis_figures
from .context import ReportContext
from .html import NOISE
from .model import Figure, Section, Table

#: the thesis's four PI gain sets (Figs 4.15-4.18)
PI_GAINS = ((5.0, 25.0), (1.45, 5.0), (1.45, 2.0), (2.4, 5.0))
PI_TABLES = ("spec_8", "lead", "table_4_1", "table_4_2", "table_4_3")
FILTER_TABLES = ("eq_5_6_5_8", "table_5_1", "table_5_2", "filters", "table_5_3", "appendix_b")
PI_FIGURES = {
    "fig_4_1_root_locus_p": "Root locus of the uncompensated P loop (thesis Fig. 4.1).",
    "fig_4_4_root_locus_lead": "Root locus with the lead 300 (s+20)/(s+300) (Fig. 4.4).",
    "fig_4_14_pi_steps": "PI step responses of the four gain sets (Fig. 4.14).",
    "fig_4_15_root_locus_pi": "PI root locus, Kp 5, Ki 25 (Fig. 4.15).",
    "fig_4_16_root_locus_pi": "PI root locus, Kp 1.45, Ki 5 (Fig. 4.16).",
    "fig_4_17_root_locus_pi": "PI root locus, Kp 1.45, Ki 2 (Fig. 4.17).",
    "fig_4_18_root_locus_pi": "PI root locus, Kp 2.4, Ki 5 (Fig. 4.18).",
    "table_4_3_z_plane": "Closed-loop poles in the z-plane (Table 4-3).",
}
FILTER_FIGURES = {
    "fig_5_10_root_locus_pi_notch": "PI-notch root locus on the flexible plant (Fig. 5.10).",
    "fig_5_11_root_locus_pi_notch": "PI-notch root locus with the filter poles at -30 (Fig. 5.11).",
    "fig_5_12_pi_notch_steps": "PI-notch step responses (Fig. 5.12).",
    "fig_5_21_root_locus_pid_lpf": "PID with the low-pass: root locus (Fig. 5.21).",
    "fig_5_23_pid_lpf_steps": "PID with and without the low-pass (Fig. 5.23).",
    "eq_5_9_notch": "Notch frequency response, continuous and backward Euler (eq. 5.9).",
    "eq_5_12_lowpass": "Low-pass frequency response (eq. 5.12).",
}


BOUNDS = ("<", ">", "≤", "≥")  # a printed bound ('<0.1') has no difference to compute


def thesis_table(t: ThesisTable) -> Table:
    """A thesis table beside its recomputation; each distinct note once, numbered, below."""
    rows, notes = [], []
    for c in t.cells:
        d = c.to_dict()
        mark = ""
        if c.note:
            if c.note not in notes:
                notes.append(c.note)
            mark = f"[{notes.index(c.note) + 1}]"
        bound = c.printed.strip().startswith(BOUNDS)
        rows.append(
            [
                c.case,
                c.quantity + (f" [{c.unit}]" if c.unit else ""),
                c.printed,
                _num(d["computed"]),
                None if bound else _num(d["difference"]),
                "yes" if c.match else "no",
                mark,
            ]
        )
    setup = t.setup.rstrip(".") + "." if t.setup else ""
    note = f"{t.source}. {setup} {t.n_match} of {t.n_cells} printed cells reproduced."
    if t.notes:
        note += " " + " ".join(t.notes)
    note += "".join(f" [{i}] {n}" for i, n in enumerate(notes, 1))
    return Table(
        t.title,
        ["case", "quantity", "printed", "computed", "difference", "match", "note"],
        rows,
        note=note,
    )


def _num(v):
    """Printed like the thesis; round-off of a zero (9.1e-13, -2.2e-16) prints as 0."""

    def clean(x):
        return 0.0 if abs(x) < NOISE else x

    if isinstance(v, list) and len(v) == 2 and all(isinstance(x, float | int) for x in v):
        re_, im = clean(v[0]), clean(v[1])
        return f"{re_:.4g} {'+' if im >= 0 else '-'} j{abs(im):.4g}" if im else f"{re_:.4g}"
    if isinstance(v, float):
        return f"{clean(v):.4g}"
    return v


def _tables(ctx: ReportContext) -> dict[str, ThesisTable]:
    if "thesis_tables" not in ctx.cache:
        ctx.cache["thesis_tables"] = {t.key: t for t in thesis_tables(ctx.profile)}
    return ctx.cache["thesis_tables"]


def _thesis_section(
    ctx: ReportContext, section: Section, keys, figures: dict[str, str], reproduced: str
) -> Section:
    """``section`` with its ``figures`` and, on the thesis's antenna, the thesis's tables
    ``keys`` beside their recomputation (also as data) after its own tables and the sentence
    ``reproduced`` (which formats ``{matched}`` and ``{total}``, the cells reproduced and
    printed) after its text; on another antenna :data:`NOT_THESIS` in place of both."""
    if ctx.thesis_antenna:
        tabs = [_tables(ctx)[k] for k in keys]
        matched, total = sum(t.n_match for t in tabs), sum(t.n_cells for t in tabs)
        section.text.append(reproduced.format(matched=matched, total=total))
        section.tables += [thesis_table(t) for t in tabs]
        section.data = {k: [c.to_dict() for c in t.cells] for k, t in zip(keys, tabs, strict=True)}
    else:
        section.text.append(NOT_THESIS)
    section.figures = _figure_list(ctx, figures)
    return section


def _figures(ctx: ReportContext) -> set[str]:
    if "thesis_figures" not in ctx.cache:
        paths = write_thesis_figures(ctx.fig_dir, ctx.profile)
        ctx.cache["thesis_figures"] = {p.stem for p in paths}
    return ctx.cache["thesis_figures"]


def _figure_list(ctx, captions: dict[str, str]) -> list[Figure]:
    made = _figures(ctx)
    return [Figure(k, cap, path=f"fig/{k}.png") for k, cap in captions.items() if k in made]


def _plant_text(ctx: ReportContext) -> str:
    act = ctx.profile.actuator
    c, a = act.model_gain_c, act.model_pole_a_per_s
    return f"{c * a:g}/(s (s + {a:g}))"


def pi_design_section(ctx: ReportContext) -> Section:
    T = ctx.profile.controller.period_s
    rows = []
    for kp, ki in PI_GAINS:
        a = analyze_loop(
            "actuator", ControllerSpec("pi", kp=kp, ki=ki), profile=ctx.profile, discrete=True
        )
        z = np.array(a.discrete.poles)
        rows.append(
            [
                f"Kp {kp:g}, Ki {ki:g}",
                ", ".join(e.text(3) for e in conjugate_groups(a.eigenvalues)),
                a.step.overshoot_pct,
                a.step.rise_time_s,
                a.step.settling_time_s,
                a.margins.phase_margin_deg,
                ", ".join(_zs(p) for p in z),
                float(np.max(np.abs(z))),
                "yes" if a.discrete.stable else "no",
            ]
        )
    text = [
        f"The PI controller Kp (s + a1)/s puts a zero at -Ki/Kp: with the plant {_plant_text(ctx)} "
        "the closed loop has a fast real pole and a complex pair whose damping the zero sets "
        "(thesis 4.2). The four gain sets of the thesis are recomputed on python-control, "
        "continuous and with the plant (zoh) and the controller (backward Euler, the "
        f"firmware's) discretised at T = {T:g} s.",
    ]
    tables = [
        Table(
            "PI gain sets: continuous and discrete closed loop",
            [
                "gains",
                "eigenvalues",
                "overshoot [%]",
                "rise 10-90 % [s]",
                "settling 2 % [s]",
                "phase margin [deg]",
                "discrete poles (z)",
                "max |z|",
                "inside unit circle",
            ],
            rows,
        )
    ]
    return _thesis_section(
        ctx,
        Section("pi_design", "PI design: root loci, eigenvalues and the z-plane", text, tables),
        PI_TABLES,
        PI_FIGURES,
        "{matched} of the {total} printed cells of the thesis's PI tables are reproduced to "
        "the rounding it printed; each differing cell says why (the rows printed as Kp 2.4 "
        "were computed with 2.45; Table 4-3 is the whole closed loop sampled with zoh).",
    )


#: why a report of another antenna shows no thesis table
NOT_THESIS = (
    "The thesis's printed tables belong to its antenna (the built-in profile); this profile "
    "differs, so they are not compared here (the report of the built-in profile compares them)."
)


def filter_tables_section(ctx: ReportContext) -> Section:
    intro = (
        "The flexible-feedhorn loop with the notch on the control input, the PID with and "
        "without the low-pass on the differentiated error, and the Appendix-B gains from two "
        "controller zeros"
    )
    if ctx.thesis_antenna:
        intro += ", recomputed beside the thesis's printed values"
    return _thesis_section(
        ctx,
        Section(
            "filter_design",
            "Flexible-plant design: PI-notch, PID with low-pass, Appendix B",
            [intro + "."],
        ),
        FILTER_TABLES,
        FILTER_FIGURES,
        "{matched} of the {total} printed cells are reproduced; the thesis's flexible "
        "denominator (s^3 + 20 s^2 + 264.3 s + 5011) is not what its physical parameters "
        "give (20.43, 265.4, 5120), which moves a few eigenvalues by about 1 %.",
    )


def stability_margins(ctx: ReportContext, spec: ControllerSpec, plant: str) -> dict:
    """Phase margin, gain margin and the discrete stability of one candidate (the verdict's
    summary table shows them)."""
    a = analyze_loop(plant, spec, profile=ctx.profile, discrete=True)
    return {
        "phase_margin_deg": a.margins.phase_margin_deg,
        "gain_margin_db": a.margins.gain_margin_db,
        "stability_margin": a.margins.stability_margin,
        "stable": a.stable,
        "discrete_stable": a.discrete.stable,
    }


def _zs(z: complex) -> str:
    z = complex(z)
    if abs(z.imag) < 1e-9:
        return f"{z.real:.4f}"
    return f"{z.real:.4f} {'+' if z.imag > 0 else '-'} j{abs(z.imag):.4f}"
