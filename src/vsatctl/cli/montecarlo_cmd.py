"""`vsatctl montecarlo`: a controller's robustness over the plant's uncertainty (issue 8)."""

from __future__ import annotations

import functools
import time
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from ..errors import ConfigError
from ..sim.montecarlo.sweep import SUMMARY_METRICS
from ..sim.run.options import scenario_from_options
from . import common as cm
from . import loop_options as lo
from .common import F, Opt
from .mat_option import MatOpt, write_mat_option

#: simulate options that a sweep samples instead of taking them from the loop
SAMPLED_OPTIONS = {"from", "to", "from_deg", "to_deg", "load_kg", "load_at", "wind", "gust"}
#: the summary's rows: the sweep's summary metrics, these with their own labels
_LABELS = {
    "overshoot_db": ("overshoot_db", "  its pointing loss (Tx)", "dB"),
    "final_error_deg": ("final_error_deg", "|final pointing error|", "deg"),
    "final_error_db": ("final_error_db", "  its pointing loss (Tx)", "dB"),
    "inhibit_s": ("inhibit_s", "time beyond {inhibit_deg:g} deg (Tx inhibited)", "s"),
    "steady_state_error_bits": ("steady_state_error_bits", "|steady-state error|", "BITS"),
}
SUMMARY_ROWS = cm.metric_rows(*(_LABELS.get(k, k) for k in SUMMARY_METRICS))
#: the worst cases' columns OS deg, OS dB, final err deg, settle s: rigid or at the boresight
WORST_KEYS = {
    "rigid": ("overshoot_deg", "overshoot_db", "final_error_deg", "settling_abs_s"),
    "boresight": ("boresight_overshoot_deg", "boresight_overshoot_db",
                  "boresight_final_error_deg", "boresight_settling_s"),
}  # fmt: skip
BORESIGHT_COLUMNS = ("OS deg", "OS dB", "final err deg", "settle s")
#: spec options -> (FailureSpecs field, help)
SPEC_OPTIONS = {
    "max_overshoot": ("max_overshoot_pct", "Add the spec: overshoot [% of the move] (off)."),
    "max_settling": (
        "max_settling_s", "Spec: settling time to the deg band [s] (default: in the run)."
    ),
    "max_sse": ("max_abs_sse_bits", "Add the spec: |steady-state error| [BITS] (off)."),
    "max_u": ("max_peak_u_bits", "Add the spec: peak calculated input [bits] (off: windup)."),
}  # fmt: skip


NOpt = Annotated[int, Opt("--n", help="Number of sampled scenarios.")]
SpreadOpt = Annotated[
    Path | None,
    Opt("--spread", help="Study TOML: [spread] ranges, [specs], [loop] options."),
]
DurationOpt = Annotated[
    F, Opt("--duration", help="Fixed simulated time [s] (default: move + settle window).")
]
SettleWindowOpt = Annotated[float, Opt("--settle-window", help="Time after the planned move [s].")]
WorstOpt = Annotated[int, Opt("--worst", help="Worst cases to report.")]
ChunkSizeOpt = Annotated[int, Opt("--chunk-size", help="Scenarios per chunk.")]


@lo.with_loop_options
@cm.spec_options(SPEC_OPTIONS)
def montecarlo(
    typer_ctx: typer.Context,
    n: NOpt = 1000,
    base_loop: lo.LoopBase = "profile",
    spread: SpreadOpt = None,
    seed: cm.SeedOpt = 0,
    workers: cm.WorkersOpt = None,
    scheduler: cm.SchedulerOpt = None,
    loop: lo.LoopOptions = None,
    duration: DurationOpt = None,
    settle_window: SettleWindowOpt = 10.0,
    band_pct: lo.BandPct = 2.0,
    specs: dict | None = None,
    worst: WorstOpt = 5,
    chunk_size: ChunkSizeOpt = 1024,
    plot: cm.PlotOpt = None,
    mat: MatOpt = None,
    profile: cm.ProfileOpt = None,
    json: cm.JsonOpt = False,
) -> None:
    """Monte-Carlo robustness: simulate N sampled scenarios, report distributions, failures
    against the specs and the worst cases.  The specs are the profile's physical [specs]
    (final pointing error, overshoot, settling to the deg band; losses in dB); the percent
    specs join when given.  The loop is the profile's [loop] (built in: the beyond-PI loop,
    PI 16/10 with feed-forward, the governed S-curve and the MZV shaper; the thesis's loop is
    --loop thesis)."""
    from ..sim.montecarlo.sweep import run_montecarlo
    from ..sim.run.batch import context_for

    prof = cm.get_profile(profile)
    ctx = context_for(prof)
    study = _load_study(spread, ctx.linkage)
    cli = {**(loop or {}), **lo.given_options(typer_ctx.params, ("duration",))}
    # one resolved loop (issue 28): --loop's base under the study's [loop] and the options
    opts = {**study["loop"], **cli}
    gust_period = opts.pop("gust_period", 4.0)
    gust_model = opts.pop("gust_model", "sine")
    dur = opts.get("duration")
    base = scenario_from_options(opts, ctx.linkage, base=base_loop)
    t0 = time.perf_counter()
    with cm.progress_bar(json) as update:
        result = run_montecarlo(
            n,
            controller=base.controller,
            trajectory=base.trajectory,
            plant=base.plant,
            effects=base.effects,
            spread=study["spread"],
            specs=_specs(study["specs"], specs),
            seed=seed,
            workers=workers,
            scheduler=scheduler,
            profile=prof,
            duration_s=dur,
            settle_window_s=settle_window,
            plant_dt_s=base.plant_dt_s,
            shaper=base.shaper,
            gust_period_s=gust_period,
            gust_model=gust_model,
            band_pct=band_pct,
            n_worst=worst,
            chunk_size=chunk_size,
            progress=None if update is None else functools.partial(update, "montecarlo"),
        )
    elapsed = time.perf_counter() - t0
    write_mat_option(mat, result)
    if plot is not None:
        from ..figures.montecarlo import write_montecarlo_figure

        cm.check_out_path(plot, "--plot")
        write_montecarlo_figure(result, plot, study["title"])
    if json:
        cm.emit_json(result.to_dict())
        return
    cm.stdout.print(f"loop: {base.loop_label()}", highlight=False, soft_wrap=True)
    _print_tables(result, prof.name, study["title"])
    where = f"on {scheduler}" if scheduler else "locally"
    cm.stdout.print(f"{n} runs in {elapsed:.2f} s {where} (seed {seed})")
    if plot is not None:
        cm.stdout.print(f"wrote {plot}")


def _load_study(spread: Path | None, linkage) -> dict:
    """The study file's title, spread, specs and [loop] (the defaults without one); its
    [loop] may not set what the sweep samples."""
    from ..sim.montecarlo.sweep import SpreadSpec, load_spread_file

    study = {"title": "", "spread": SpreadSpec(), "specs": {}, "loop": {}}
    if spread is not None:
        study = load_spread_file(spread, linkage=linkage)
    bad = sorted(set(study["loop"]) & SAMPLED_OPTIONS)
    if bad:
        raise ConfigError(
            f"spread file {spread} [loop]: {', '.join(bad)} are sampled; set their ranges "
            "in [spread] (start_bits/target_bits or start_deg/target_deg, load_kg, load_at, "
            "wind_m_s, gust_m_s)"
        )
    return study


def _specs(study_specs: dict, given: dict):
    """The failure specs: the study's, with the spec options given on the command line."""
    from ..sim.montecarlo.sweep import FailureSpecs

    return FailureSpecs.from_dict({**study_specs, **given})


def _print_tables(result, profile_name: str, title: str) -> None:
    d = result.to_dict()
    ctrl = d["controller"]
    from ..figures.montecarlo import trajectory_text

    traj = trajectory_text(d.get("trajectory"), d.get("shaper"))
    head = title or (
        f"montecarlo: {ctrl['kind'].upper()}, {traj}, on the "
        f"{d['plant']} plant ({profile_name}), n = {d['n']}"
    )
    t = Table(title=head, header_style="bold")
    for col in ("metric", "min", "p50", "p95", "max", "not reached", "unit"):
        t.add_column(col, justify="left" if col in ("metric", "unit") else "right")
    sp = d["failures"]["specs"]
    bands = {
        "band": d["band_pct"],
        "band_deg": sp["settling_band_deg"],
        "inhibit_deg": d["transmit_inhibit_deg"],
    }
    for key, name, unit in SUMMARY_ROWS:
        s = d["summary"][key]
        t.add_row(
            name.format(**bands),
            *(_num(s[k]) for k in ("min", "p50", "p95", "max")),
            str(s["not_reached"]),
            unit,
        )
    cm.stdout.print(t)
    f = d["failures"]
    sp = f["specs"]
    limits = {
        "final_error_deg": f"|final error| > {cm.fmt(sp['final_error_max_deg'])} deg",
        "overshoot_deg": f"> {cm.fmt(sp['overshoot_max_deg'])} deg",
        "settling_deg": f"not within +/-{cm.fmt(sp['settling_band_deg'])} deg in the run"
        + (f" or after {cm.fmt(sp['max_settling_s'])} s" if sp["max_settling_s"] else ""),
        "overshoot_pct": f"> {cm.fmt(sp['max_overshoot_pct'])} %",
        "settling_pct": f"not within {cm.fmt(d['band_pct'])} % of the move in the run",
        "steady_state_error_bits": f"> {cm.fmt(sp['max_abs_sse_bits'])} BITS",
        "peak_u_bits": f"> {cm.fmt(sp['max_peak_u_bits'])} bits",
        "any": "any of the above (each run once)",
    }
    lo, hi = f["rate_ci95"]
    ft = Table(
        title=f"failures at the {f['judged_at']}: {f['count']} of {d['n']} "
        f"({100 * f['rate']:.2f} %, 95 % interval {100 * lo:.2f}..{100 * hi:.2f} %); windup "
        f"(peak calculated input > {cm.fmt(sp['windup_u_bits'])} bits, not a failure): "
        f"{d['windup']}",
        header_style="bold",
    )
    ft.add_column("spec")
    ft.add_column("fails when")
    ft.add_column("runs", justify="right")
    for name, count in f["by_spec"].items():
        ft.add_row(name.replace("_", " "), limits[name], str(count))
    cm.stdout.print(ft)
    if not d["worst"]:
        return
    wt = Table(title="worst cases (score: largest metric / limit)", header_style="bold")
    bs = f["judged_at"] == "boresight"  # the worst cases' figures where they were judged
    keys = WORST_KEYS["boresight" if bs else "rigid"]
    for col in ("#", "score", "failed", "move [BITS]", "OS deg", "OS dB", "final err deg",
                "settle s", "peak u"):  # fmt: skip
        wt.add_column(("boresight " if bs and col in BORESIGHT_COLUMNS else "") + col,
                      justify="right")  # fmt: skip
    pt = Table(title="their parameters", header_style="bold")
    cols = ("#", "Mm kg", "Ra m", "coulomb N", "dz up", "dz down", "load kg", "at", "wind m/s")
    for col in cols:
        pt.add_column(col, justify="right")
    for w in d["worst"]:
        p, m = w["params"], w["metrics"]
        wt.add_row(
            str(w["index"]),
            f"{w['score']:.3g}",
            ", ".join(w["failed"]) or "-",
            f"{p['start_bits']:g} -> {p['target_bits']:g}",
            *(cm.fmt(m[k], 3) for k in keys),
            cm.fmt(m["peak_u_bits"], 4),
        )
        pt.add_row(
            str(w["index"]),
            f"{p['moving_mass_kg']:.3g}",
            f"{p['antenna_radius_m']:.3g}",
            f"{p['coulomb_n']:.4g}",
            f"{p['deadzone_up_bits']:.3g}",
            f"{p['deadzone_down_bits']:.3g}",
            f"{p['load_kg']:.3g}",
            p["load_at"],
            f"{p['wind_m_s']:.3g}",
        )
    cm.stdout.print(wt)
    cm.stdout.print(pt)


def _num(v) -> str:
    return "not reached" if v is None or v == float("inf") else cm.fmt(float(v), 4)
