"""Build the design report: run every study, write DIR/index.html, DIR/fig/*.png, report.json."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..figures import save
from ..figures.layout import collect_layout
from ..fileio import write_text_atomic
from ..jsonable import to_jsonable
from ..profile import Profile, load_profile
from . import (
    sections_analysis,
    sections_ident,
    sections_mech,
    sections_pointing,
    sections_robust,
    sections_sim,
    sections_verdict,
)
from .context import ReportContext
from .html import render
from .model import Section

#: (key, progress label, builder) in report order
SECTIONS: list[tuple[str, str, Callable[[ReportContext], Section]]] = [
    ("verdict", "verdict: candidates against the specs", sections_verdict.verdict_section),
    ("verdict_method", "how the verdict judges", sections_verdict.method_section),
    ("profile", "profile", sections_mech.profile_section),
    ("kinematics", "kinematics", sections_mech.kinematics_section),
    ("identification", "identification", sections_ident.identification_section),
    ("models", "plant models", sections_sim.models_section),
    ("uncompensated", "P and lead controllers", sections_sim.uncompensated_section),
    ("pi_design", "PI design and thesis tables", sections_analysis.pi_design_section),
    ("trajectory", "PI with trajectory generation", sections_sim.trajectory_section),
    ("disturbances", "disturbance rejection", sections_sim.disturbance_section),
    ("filters", "notch and low-pass filters", sections_sim.filters_section),
    ("filter_design", "flexible-plant design tables", sections_analysis.filter_tables_section),
    ("robustness", "Monte-Carlo robustness", sections_robust.robustness_section),
    ("pointing", "pointing example", sections_pointing.pointing_section),
]


@dataclass(frozen=True)
class ReportResult:
    out_dir: Path
    index_html: Path
    report_json: Path
    n_figures: int
    n_tables: int
    seconds: float
    section_seconds: dict[str, float]


def build_report(
    out_dir: str | Path,
    profile: Profile | None = None,
    *,
    progress: Callable[[str, int, int], None] | None = None,
    fast: bool = False,
) -> ReportResult:
    """Run every study on ``profile`` (default SF1200) and write the report into ``out_dir``.

    ``progress(label, done, total)`` is called before each section.  ``fast`` shrinks the
    Monte-Carlo sweeps (for tests); the numbers it changes are marked in the report.
    """
    t0 = time.perf_counter()
    out = Path(out_dir)
    fig_dir = out / "fig"
    fig_dir.mkdir(parents=True, exist_ok=True)
    ctx = ReportContext(load_profile() if profile is None else profile, fast=fast, fig_dir=fig_dir)
    sections: list[Section] = []
    timing: dict[str, float] = {}
    with collect_layout() as layout:
        for i, (key, label, builder) in enumerate(SECTIONS):
            if progress:
                progress(label, i, len(SECTIONS))
            ts = time.perf_counter()
            sec = builder(ctx)
            for f in sec.figures:
                if f.fig is not None:  # drawn in memory; otherwise the section wrote f.path
                    save(f.fig, fig_dir / f"{f.name}.png")
                    f.fig, f.path = None, f"fig/{f.name}.png"
            sections.append(sec)
            timing[key] = time.perf_counter() - ts
    if progress:
        progress("writing", len(SECTIONS), len(SECTIONS))
    title = f"{ctx.profile.name} elevation axis — design report"
    index = out / "index.html"
    write_text_atomic(index, render(title, sections, ctx.profile.meta.description))
    seconds = time.perf_counter() - t0
    data = {
        "profile": ctx.profile.name,
        "seconds": seconds,
        "section_seconds": timing,
        # the layout checks of every figure written (figures.layout): file stem -> problems
        "figure_layout": {k: layout[k] for k in sorted(layout)},
        "sections": {s.key: s.to_dict() for s in sections},
    }
    rj = out / "report.json"
    write_text_atomic(rj, json.dumps(to_jsonable(data), indent=1, allow_nan=False))
    return ReportResult(
        out,
        index,
        rj,
        sum(len(s.figures) for s in sections),
        sum(len(s.tables) for s in sections),
        seconds,
        timing,
    )
