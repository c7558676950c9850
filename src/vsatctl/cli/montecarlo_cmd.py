"""`vsatctl montecarlo`: a controller's robustness over the plant's uncertainty (issue 8)."""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from ..errors import ConfigError
from ..sim.run.options import scenario_from_options
from . import loop_options as lo
from .common import (
    JsonOpt,
    PlotOpt,
    ProfileOpt,
    check_out_path,
    emit_json,
    fmt,
    get_profile,
    stderr,
    stdout,
)
from .mat_option import MatOpt, write_mat_option

Opt = typer.Option
F = float | None

#: simulate options that a sweep samples instead of taking them from the loop
SAMPLED_OPTIONS = {"from", "to", "from_deg", "to_deg", "load_kg", "load_at", "wind", "gust"}
SUMMARY_ROWS = (
    ("overshoot_deg", "overshoot", "deg"),
    ("overshoot_db", "  its pointing loss (Tx)", "dB"),
    ("final_error_deg", "|final pointing error|", "deg"),
    ("final_error_db", "  its pointing loss (Tx)", "dB"),
    ("settling_abs_s", "settling time (+/-{band_deg:g} deg)", "s"),
    ("inhibit_s", "time beyond {inhibit_deg:g} deg (Tx inhibited)", "s"),
    ("overshoot_pct", "overshoot", "%"),
    ("settling_time_s", "settling time ({band:g} %)", "s"),
    ("steady_state_error_bits", "|steady-state error|", "BITS"),
    ("peak_u_bits", "peak calculated input", "bits"),
    ("rise_time_s", "rise time 10-90 %", "s"),
    ("saturated_s", "time in saturation", "s"),
    ("residual_oscillation_bits", "residual oscillation (p-p)", "BITS"),
    ("peak_speed_bits_s", "peak speed", "BITS/s"),
)
SPEC_OPTIONS = {
    "max_overshoot": "max_overshoot_pct",
    "max_settling": "max_settling_s",
    "max_sse": "max_abs_sse_bits",
    "max_u": "max_peak_u_bits",
}


@lo.with_loop_options
def montecarlo(
    typer_ctx: typer.Context,
    n: Annotated[int, Opt("--n", help="Number of sampled scenarios.")] = 1000,
    base_loop: lo.LoopBase = "profile",
    spread: Annotated[
        Path | None,
        Opt("--spread", help="Study TOML: [spread] ranges, [specs], [loop] options."),
    ] = None,
    seed: Annotated[int, Opt("--seed", help="Random seed (same seed, same result).")] = 0,
    workers: Annotated[
        int | None, Opt("--workers", help="Local threads (default: the available cores).")
    ] = None,
    scheduler: Annotated[
        str | None, Opt("--scheduler", help="Dask scheduler address, e.g. tcp://host:8786.")
    ] = None,
    loop: lo.LoopOptions = None,
    duration: Annotated[
        F, Opt("--duration", help="Fixed simulated time [s] (default: move + settle window).")
    ] = None,
    settle_window: Annotated[
        float, Opt("--settle-window", help="Time after the planned move [s].")
    ] = 10.0,
    band_pct: lo.BandPct = 2.0,
    max_overshoot: Annotated[
        F, Opt("--max-overshoot", help="Add the spec: overshoot [% of the move] (off).")
    ] = None,
    max_settling: Annotated[
        F,
        Opt(
            "--max-settling", help="Spec: settling time to the deg band [s] (default: in the run)."
        ),
    ] = None,
    max_sse: Annotated[
        F, Opt("--max-sse", help="Add the spec: |steady-state error| [BITS] (off).")
    ] = None,
    max_u: Annotated[
        F, Opt("--max-u", help="Add the spec: peak calculated input [bits] (off: windup).")
    ] = None,
    worst: Annotated[int, Opt("--worst", help="Worst cases to report.")] = 5,
    chunk_size: Annotated[int, Opt("--chunk-size", help="Scenarios per chunk.")] = 1024,
    plot: PlotOpt = None,
    mat: MatOpt = None,
    profile: ProfileOpt = None,
    json: JsonOpt = False,
) -> None:
    """Monte-Carlo robustness: simulate N sampled scenarios, report distributions, failures
    against the specs and the worst cases.  The specs are the profile's physical [specs]
    (final pointing error, overshoot, settling to the deg band; losses in dB); the percent
    specs join when given.  The loop is the profile's [loop] (built in: the beyond-PI loop,
    PI 16/10 with feed-forward, the governed S-curve and the MZV shaper; the thesis's loop is
    --loop thesis)."""
    from ..sim.montecarlo.sweep import FailureSpecs, SpreadSpec, load_spread_file, run_montecarlo
    from ..sim.run.batch import context_for

    prof = get_profile(profile)
    ctx = context_for(prof)
    study = {"title": "", "spread": SpreadSpec(), "specs": {}, "loop": {}}
    if spread is not None:
        study = load_spread_file(spread, linkage=ctx.linkage)
    loop_file = dict(study["loop"])
    bad = sorted(set(loop_file) & SAMPLED_OPTIONS)
    if bad:
        raise ConfigError(
            f"spread file {spread} [loop]: {', '.join(bad)} are sampled; set their ranges "
            "in [spread] (start_bits/target_bits or start_deg/target_deg, load_kg, load_at, "
            "wind_m_s, gust_m_s)"
        )
    cli = {**(loop or {}), **lo.given_options(typer_ctx.params, ("duration",))}
    # one resolved loop (issue 28): --loop's base under the study's [loop] and the options
    opts = {**loop_file, **cli}
    gust_period = opts.pop("gust_period", 4.0)
    dur = opts.get("duration")
    base = scenario_from_options(opts, ctx.linkage, base=base_loop)
    spec_kw = dict(study["specs"])
    given = {
        "max_overshoot": max_overshoot,
        "max_settling": max_settling,
        "max_sse": max_sse,
        "max_u": max_u,
    }
    for opt, name in SPEC_OPTIONS.items():
        if given[opt] is not None:
            spec_kw[name] = given[opt]
    specs = FailureSpecs.from_dict(spec_kw)

    show = not json or sys.stderr.isatty()
    t0 = time.perf_counter()
    kw = dict(
        controller=base.controller,
        trajectory=base.trajectory,
        plant=base.plant,
        effects=base.effects,
        spread=study["spread"],
        specs=specs,
        seed=seed,
        workers=workers,
        scheduler=scheduler,
        profile=prof,
        duration_s=dur,
        settle_window_s=settle_window,
        plant_dt_s=base.plant_dt_s,
        shaper=base.shaper,
        gust_period_s=gust_period,
        band_pct=band_pct,
        n_worst=worst,
        chunk_size=chunk_size,
    )
    if show:
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

        bar = Progress(
            "[progress.description]{task.description}",
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            console=stderr,
            transient=json,
        )
        task = None

        def progress(done: int, total: int) -> None:
            # the bar starts with the first finished chunk, after every input was validated,
            # so a bad option stays a one-line error
            nonlocal task
            if task is None:
                bar.start()
                task = bar.add_task("montecarlo", total=total)
            bar.update(task, completed=done)

        try:
            result = run_montecarlo(n, **kw, progress=progress)
        finally:
            bar.stop()
    else:
        result = run_montecarlo(n, **kw)
    elapsed = time.perf_counter() - t0
    write_mat_option(mat, result)
    if plot is not None:
        from ..figures.montecarlo import write_montecarlo_figure

        check_out_path(plot, "--plot")
        write_montecarlo_figure(result, plot, study["title"])
    if json:
        emit_json(result.to_dict())
        return
    stdout.print(f"loop: {base.loop_label()}", highlight=False, soft_wrap=True)
    _print_tables(result, prof.name, study["title"])
    where = f"on {scheduler}" if scheduler else "locally"
    stdout.print(f"{n} runs in {elapsed:.2f} s {where} (seed {seed})")
    if plot is not None:
        stdout.print(f"wrote {plot}")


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
    stdout.print(t)
    f = d["failures"]
    sp = f["specs"]
    limits = {
        "final_error_deg": f"|final error| > {fmt(sp['final_error_max_deg'])} deg",
        "overshoot_deg": f"> {fmt(sp['overshoot_max_deg'])} deg",
        "settling_deg": f"not within +/-{fmt(sp['settling_band_deg'])} deg in the run"
        + (f" or after {fmt(sp['max_settling_s'])} s" if sp["max_settling_s"] else ""),
        "overshoot_pct": f"> {fmt(sp['max_overshoot_pct'])} %",
        "settling_pct": f"not within {fmt(d['band_pct'])} % of the move in the run",
        "steady_state_error_bits": f"> {fmt(sp['max_abs_sse_bits'])} BITS",
        "peak_u_bits": f"> {fmt(sp['max_peak_u_bits'])} bits",
        "any": "any of the above (each run once)",
    }
    ft = Table(
        title=f"failures: {f['count']} of {d['n']} ({100 * f['rate']:.2f} %); windup (peak "
        f"calculated input > {fmt(sp['windup_u_bits'])} bits, not a failure): {d['windup']}",
        header_style="bold",
    )
    ft.add_column("spec")
    ft.add_column("fails when")
    ft.add_column("runs", justify="right")
    for name, count in f["by_spec"].items():
        ft.add_row(name.replace("_", " "), limits[name], str(count))
    stdout.print(ft)
    if not d["worst"]:
        return
    wt = Table(title="worst cases (score: largest metric / limit)", header_style="bold")
    for col in ("#", "score", "failed", "move [BITS]", "OS deg", "OS dB", "final err deg",
                "settle s", "peak u"):  # fmt: skip
        wt.add_column(col, justify="right")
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
            fmt(m["overshoot_deg"], 3),
            fmt(m["overshoot_db"], 3),
            fmt(m["final_error_deg"], 3),
            fmt(m["settling_abs_s"], 3),
            fmt(m["peak_u_bits"], 4),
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
    stdout.print(wt)
    stdout.print(pt)


def _num(v) -> str:
    return "not reached" if v is None or v == float("inf") else fmt(float(v), 4)
