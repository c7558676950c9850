"""`vsatctl shaper`: compare the input shapers (time added, residual vibration at 0 and
+/-20 % frequency error) for the profile's feedhorn mode or a given one."""

from __future__ import annotations

from typing import Annotated

import typer
from rich.table import Table

from ..control.shaper import KINDS, ShaperSpec, compare_shapers
from ..errors import ConfigError
from .common import JsonOpt, PlotOpt, ProfileOpt, emit_json, get_profile, stdout

Opt = typer.Option


def shaper(
    freq: Annotated[
        float | None,
        Opt(
            "--freq",
            "--shaper-freq",
            help="Mode damped frequency [Hz] (default: the profile's feedhorn).",
        ),
    ] = None,
    zeta: Annotated[
        float | None,
        Opt(
            "--zeta", "--shaper-zeta", help="Mode damping ratio (default: the profile's feedhorn)."
        ),
    ] = None,
    period: Annotated[
        float | None, Opt("--T", "--dt", help="Controller period [s] (default: profile).")
    ] = None,
    plot: PlotOpt = None,
    profile: ProfileOpt = None,
    json: JsonOpt = False,
) -> None:
    """Each input shaper's added duration and residual vibration at 0 and +/-20 % error."""
    prof = get_profile(profile)
    base = ShaperSpec.from_profile(
        prof, **{k: v for k, v in (("freq_hz", freq), ("zeta", zeta)) if v is not None}
    )
    dt = prof.controller.period_s if period is None else period
    if not 1e-5 <= dt <= 1:
        raise ConfigError(f"--T must be within 1e-5..1 s, got {dt:g}")
    rows = compare_shapers(base.freq_hz, base.zeta, dt)
    figures = []
    if plot is not None:
        from ..figures.shaper import plot_shapers

        figures.append(
            str(plot_shapers([ShaperSpec(k, base.freq_hz, base.zeta) for k in KINDS], plot, dt))
        )
    if json:
        emit_json({"freq_hz": base.freq_hz, "zeta": base.zeta, "dt_s": dt,
                   "shapers": [r.to_dict() for r in rows], "figures": figures})  # fmt: skip
        return
    t = Table(title=f"input shapers for {base.freq_hz:.4g} Hz, zeta {base.zeta:g}, T = {dt:g} s")
    for c in (
        "shaper",
        "adds [s]",
        "residual [%]",
        "at -20 % [%]",
        "at +20 % [%]",
        "worst +/-20 % [%]",
    ):
        t.add_column(c, justify="right")
    for r in rows:
        t.add_row(r.kind, f"{r.duration_s:.3f}", f"{r.residual_pct:.2f}",
                  f"{r.residual_minus20_pct:.1f}",
                  f"{r.residual_plus20_pct:.1f}", f"{r.worst_within_20_pct:.1f}")  # fmt: skip
    stdout.print(t)
    for f in figures:
        stdout.print(f"wrote {f}")
