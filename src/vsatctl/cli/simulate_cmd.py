"""`vsatctl simulate`: one closed-loop move, or a scenario file of several onto one figure."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from ..sim import Simulator
from ..sim.run.options import load_scenario_file, scenario_from_options
from . import common as cm
from . import loop_options as lo
from .common import F, Opt
from .mat_option import MatOpt, write_mat_option

METRIC_ROWS = cm.metric_rows(*cm.METRIC_LABELS)


FromBitsOpt = Annotated[F, Opt("--from", "--from-bits", help="Start position [BITS].")]
ToBitsOpt = Annotated[F, Opt("--to", "--to-bits", help="Target position [BITS].")]
FromDegOpt = Annotated[F, Opt("--from-deg", help="Start elevation [deg].")]
ToDegOpt = Annotated[F, Opt("--to-deg", help="Target elevation [deg].")]
IdealOpt = Annotated[bool, Opt("--ideal", help="All hardware effects off (linear loop).")]
UntunedOpt = Annotated[
    bool, Opt("--untuned", help="The same as --loop bare (kept for earlier scripts).")
]
LoadKgOpt = Annotated[F, Opt("--load-kg", help="Added load mass [kg].")]
LoadAtOpt = Annotated[str | None, Opt("--load-at", help="reflector | feedhorn.")]
WindOpt = Annotated[F, Opt("--wind", help="Wind speed [m/s].")]
GustOpt = Annotated[F, Opt("--gust", help="Gust amplitude (sine) or sigma (kaimal) [m/s].")]
GustModelOpt = Annotated[
    str | None, Opt("--gust-model", help="sine | kaimal (the Kaimal turbulence spectrum).")
]
GustSeedOpt = Annotated[int | None, Opt("--gust-seed", help="The Kaimal gusts' seed.")]
DurationOpt = Annotated[
    F,
    Opt(
        "--duration",
        help="Simulated time [s] (default: the planned move + a settle "
        "window, extended until settled, at most 120 s).",
    ),
]
BandDegOpt = Annotated[
    F, Opt("--band-deg", help="Absolute settling band [+/- deg] (default: the profile's).")
]
ScenarioOpt = Annotated[
    Path | None, Opt("--scenario", help="TOML file of several runs drawn onto one figure.")
]
CsvOpt = Annotated[
    Path | None,
    Opt("--csv", help="Write the time series as CSV.", callback=cm.out_file_callback("--csv")),
]


@lo.with_loop_options
def simulate(
    ctx: typer.Context,
    from_bits: FromBitsOpt = None,
    to_bits: ToBitsOpt = None,
    from_deg: FromDegOpt = None,
    to_deg: ToDegOpt = None,
    loop: lo.LoopOptions = None,
    base: lo.LoopBase = "profile",
    ideal: IdealOpt = False,
    untuned: UntunedOpt = False,
    load_kg: LoadKgOpt = None,
    load_at: LoadAtOpt = None,
    wind: WindOpt = None,
    gust: GustOpt = None,
    gust_model: GustModelOpt = None,
    gust_seed: GustSeedOpt = None,
    duration: DurationOpt = None,
    band_pct: lo.BandPct = 2.0,
    band_deg: BandDegOpt = None,
    scenario: ScenarioOpt = None,
    csv: CsvOpt = None,
    mat: MatOpt = None,
    plot: cm.PlotOpt = None,
    profile: cm.ProfileOpt = None,
    json: cm.JsonOpt = False,
) -> None:
    """Simulate a closed-loop elevation move with the real hardware effects.  The loop is
    --loop's (the profile's [loop] by default) with the loop options over it; the output's
    first line names it."""
    prof = cm.get_profile(profile)
    if untuned:
        base = "bare"
    sim = Simulator(prof)
    opts = {
        **(loop or {}),
        **lo.given_options(
            ctx.params,
            ("from_deg", "to_deg", "load_kg", "load_at", "wind", "gust", "gust_model",
             "gust_seed", "duration"),
            rename={"from_bits": "from", "to_bits": "to"},
        ),
    }
    if ideal:
        opts["ideal"] = True
    if scenario is not None:
        title, scenarios = load_scenario_file(scenario, sim.linkage, overrides=opts, base=base)
        results = [sim.run(sc, band_pct=band_pct, band_deg=band_deg) for sc in scenarios]
    else:
        auto = duration is None
        if auto:
            opts["duration"] = 1.0  # replaced by the planned move + settle window below
        sc = scenario_from_options(opts, sim.linkage, base=base)
        title, scenarios = "", [sc]
        run = sim.run_until_settled if auto else sim.run
        results = [run(sc, band_pct=band_pct, band_deg=band_deg)]
    _warn_end_stops(results)
    _write_csv(csv, results)
    write_mat_option(mat, results)
    if plot is not None:
        from ..figures.sim import write_results_figure

        cm.check_out_path(plot, "--plot")
        write_results_figure(results, plot, title)
    summaries = [r.summary() for r in results]
    if json:
        cm.emit_json(summaries[0] if scenario is None else {"title": title, "runs": summaries})
        return
    _print_table(summaries, results, scenarios, title, prof.name, band_pct)
    for path in ([csv] if csv else []) + ([mat] if mat else []) + ([plot] if plot else []):
        cm.stdout.print(f"wrote {path}")


def _warn_end_stops(results) -> None:
    """A warning on stderr for each run that was at a mechanical end stop."""
    for r in results:
        m = r.metrics
        if m.end_stop_s > 0:
            cm.stderr.print(
                f"warning: {r.scenario.label or 'the run'} was at a mechanical end stop for "
                f"{m.end_stop_s:g} s (its overshoot is capped there)"
            )


def _write_csv(csv: Path | None, results) -> None:
    """The time series as CSV (one file a run: name_1.csv, ... for several)."""
    if csv is None:
        return
    cm.check_out_path(csv, "--csv")
    if len(results) == 1:
        results[0].write_csv(csv)
    else:
        for i, r in enumerate(results, 1):
            r.write_csv(csv.with_name(f"{csv.stem}_{i}{csv.suffix}"))


def _cell(key: str, s: dict) -> str:
    if key == "settled":
        return "yes" if s[key] else "no"
    if key in cm.FEEDHORN_METRICS and s["plant"] != "flexible":
        return "n/a"  # a rigid plant has no feedhorn mode
    return cm.fmt(s[key], 4)


def _print_table(summaries, results, scenarios, title: str, profile_name: str,
                 band_pct: float) -> None:
    """The loop (one run) and the metrics table."""
    one = len(summaries) == 1
    if one:  # the first line: the loop, in one line
        cm.stdout.print(f"loop: {scenarios[0].loop_label()}", highlight=False, soft_wrap=True)
    t = Table(
        title=title or f"simulate ({profile_name}, {scenarios[0].plant} plant)",
        header_style="bold",
    )
    t.add_column("metric")
    for s in summaries:  # several runs: each column headed by its loop, wrapped
        t.add_column("value" if one else s["label"], justify="right", max_width=None if one else 30)
    t.add_column("unit")
    t.add_row("move", *(f"{s['start_bits']:g} -> {s['target_bits']:g}" for s in summaries), "BITS")
    bdeg = results[0].metrics.settling_band_deg
    for key, name, unit in METRIC_ROWS:
        if key == "steady_state_error_bits" and not all(s["settled"] for s in summaries):
            continue  # an unsettled run has a final error, not a steady-state one
        cells = (_cell(key, s) for s in summaries)
        t.add_row(name.format(band=band_pct, band_deg=bdeg), *cells, unit)
    cm.stdout.print(t)
