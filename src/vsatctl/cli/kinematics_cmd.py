"""`vsatctl kinematics`: one pose from an elevation, stroke or BITS; `kinematics table`."""

from __future__ import annotations

import csv
import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from ..errors import ConfigError
from ..fileio import atomic_output
from ..kinematics import ElevationLinkage, mobility, sweep
from .common import (
    JsonOpt,
    ProfileOpt,
    check_out_dir,
    check_out_path,
    emit_json,
    fmt,
    get_profile,
    kv_table,
    stdout,
)

app = typer.Typer(
    rich_markup_mode=None,  # help texts hold units in brackets, not markup
    help="Stroke <-> BITS <-> elevation: one pose, or the full-range table and figures.",
    invoke_without_command=True,
)

POSE_KEYS = (
    "stroke_m",
    "bits",
    "elevation_deg",
    "crank_deg",
    "coupler_deg",
    "transmission_deg",
    "in_range",
)


@app.callback()
def pose(
    ctx: typer.Context,
    elevation: Annotated[float | None, typer.Option("--elevation", help="Elevation [deg].")] = None,
    stroke: Annotated[float | None, typer.Option("--stroke", help="Actuator stroke [m].")] = None,
    bits: Annotated[
        float | None, typer.Option("--bits", help="Potentiometer counts [BITS].")
    ] = None,
    mechanical: Annotated[
        bool,
        typer.Option(
            "--mechanical", help="Admit the full mechanical range (never the lock), for analysis."
        ),
    ] = False,
    profile: ProfileOpt = None,
    json: JsonOpt = False,
) -> None:
    """Print the linkage pose for exactly one of --elevation, --stroke or --bits."""
    given = [
        n
        for n, v in (("--elevation", elevation), ("--stroke", stroke), ("--bits", bits))
        if v is not None
    ]
    if ctx.invoked_subcommand is not None:
        if given:
            raise ConfigError(f"{given[0]} does not go with 'kinematics {ctx.invoked_subcommand}'")
        ctx.obj = profile
        return
    if len(given) != 1:
        raise ConfigError(
            "give exactly one of --elevation DEG, --stroke M, --bits N "
            "(or 'vsatctl kinematics table')"
        )
    linkage = ElevationLinkage(get_profile(profile))
    limits = "mechanical" if mechanical else "operating"
    if elevation is not None:
        s = linkage.stroke_m(elevation, limits=limits)
    elif stroke is not None:
        s = stroke
    else:
        s = linkage.units.bits_to_stroke_m(bits)
    p = linkage.pose(s, limits=limits)
    row = {k: getattr(p, k) for k in POSE_KEYS}
    if json:
        emit_json(row)
        return
    units = ("m", "BITS", "deg", "deg", "deg", "deg", "")
    stdout.print(
        kv_table(
            f"kinematics ({linkage.profile.name})",
            [(k, row[k], u) for k, u in zip(POSE_KEYS, units, strict=True)],
            6,
        )
    )


@app.command("table")
def table(
    ctx: typer.Context,
    step_deg: Annotated[float, typer.Option("--step-deg", help="Elevation step [deg].")] = 1.0,
    stroke_rate: Annotated[
        float,
        typer.Option("--stroke-rate", help="Constant stroke rate for the velocity columns [m/s]."),
    ] = 0.01,
    radius: Annotated[
        float, typer.Option("--radius", help="End-point distance R from the crank joint [m].")
    ] = 1.0,
    out: Annotated[
        Path | None,
        typer.Option("--csv", "--out", help="Write the table as CSV ('-' for stdout)."),
    ] = None,
    plot_dir: Annotated[
        Path | None,
        typer.Option(
            "--plot-dir", help="Write the mechanism figures (Figs 2.11-2.16) as PNG here."
        ),
    ] = None,
    profile: ProfileOpt = None,
    json: JsonOpt = False,
) -> None:
    """Tabulate the linkage over its full mechanical range and draw the mechanism figures."""
    prof = get_profile(profile if profile is not None else ctx.obj)
    linkage = ElevationLinkage(prof)
    sw = sweep(linkage, step_deg=step_deg, stroke_rate_m_s=stroke_rate, radius_m=radius)
    rows = sw.rows()
    if out is not None and str(out) == "-":
        if json:
            raise ConfigError("--csv - and --json both write stdout; choose one")
        w = csv.DictWriter(sys.stdout, fieldnames=sw.COLUMNS, lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
        return
    if out is not None:
        check_out_path(out, "--csv/--out")
        with atomic_output(out, newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=sw.COLUMNS)
            w.writeheader()
            w.writerows(rows)
    figures = []
    if plot_dir is not None:
        from ..figures.kinematics import write_kinematics_figures

        check_out_dir(plot_dir, "--plot-dir")
        figures = write_kinematics_figures(
            linkage, plot_dir, stroke_rate_m_s=stroke_rate, radius_m=radius
        )
    summary = {
        "profile": prof.name,
        "operating_range_deg": list(linkage.operating_range_deg),
        "operating_stroke_range_m": list(linkage.operating_stroke_range_m),
        "mechanical_range_deg": list(linkage.mechanical_range_deg),
        "lock_stroke_m": linkage.lock_stroke_m,
        "stroke_max_m": prof.linkage.stroke_max_m,
        "fit_slope_deg_per_m": sw.fit_slope_deg_per_m,
        "fit_intercept_deg": sw.fit_intercept_deg,
        "mobility": mobility(),
        "rows": len(rows),
        "csv": str(out) if out else None,
        "figures": [str(f) for f in figures],
    }
    if json:
        emit_json({**summary, "table": rows})
        return
    if out is None:
        t = Table(title=f"kinematics table ({prof.name})", header_style="bold")
        # the pose columns (elevation .. transmission), two rates, then in_range
        cols = (*sw.COLUMNS[:6], "crank_rate_deg_s", "endpoint_speed_m_s", "in_range")
        for c in cols:
            t.add_column(c, justify="right", overflow="fold")  # never "0.001…"
        for r in rows:
            t.add_row(*(fmt(r[c], 5) for c in cols))
        stdout.print(t)
    lo, hi = linkage.operating_range_deg
    slo, shi = linkage.operating_stroke_range_m
    stdout.print(
        f"{prof.name}: operating {lo:g}..{hi:g} deg = stroke {slo:.4f}..{shi:.4f} m; "
        f"lock at stroke {linkage.lock_stroke_m:.4f} m "
        f"(full stroke {prof.linkage.stroke_max_m:g} m "
        f"passes it by {-linkage.lock_margin_m * 1000:.1f} mm); best fit "
        f"{sw.fit_slope_deg_per_m:.2f} deg/m x LS + {sw.fit_intercept_deg:.2f} deg"
    )
    if out is not None:
        stdout.print(f"wrote {len(rows)} rows to {out}")
    for f in figures:
        stdout.print(f"wrote {f}")
