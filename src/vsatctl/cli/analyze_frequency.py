"""`vsatctl analyze CONTROLLER --frequency`: bandwidth, Ms, Mt and margins per elevation."""

from __future__ import annotations

from pathlib import Path

from rich.table import Table

from ..analysis.frequency import DEFAULT_ELEVATIONS_DEG, analyze_frequency
from ..errors import ConfigError
from .common import emit_json, fmt, parse_floats, stdout


def _elevations(text: str) -> tuple[float, ...]:
    parts = [p for p in text.split(",") if p.strip()]
    if not 1 <= len(parts) <= 20:
        raise ConfigError(f"--elevations takes 1..20 comma-separated degrees, got {text!r}")
    return tuple(parse_floats("--elevations", ",".join(parts), (len(parts),)))


def run_frequency(spec, prof, *, elevations: str | None, plot: Path | None, json: bool,
                  dt_s: float, delay_order: int | None) -> None:  # fmt: skip
    els = DEFAULT_ELEVATIONS_DEG if elevations is None else _elevations(elevations)
    res = analyze_frequency(spec, elevations_deg=els, profile=prof, dt_s=dt_s,
                            delay_pade_order=2 if delay_order is None else delay_order)  # fmt: skip
    figures = [] if plot is None else [str(res.plot(plot))]
    if json:
        emit_json({**res.to_dict(), "figures": figures})
        return
    t = Table(title=f"{res.controller}: closed loop per elevation (plant linearised there, "
                    f"delay {res.delay_s:g} s)")  # fmt: skip
    for c in (
        "elevation [deg]",
        "bandwidth [Hz]",
        "Ms",
        "Mt",
        "GM [dB]",
        "PM [deg]",
        "DM [s]",
        "stable",
    ):
        t.add_column(c, justify="right")
    for p in res.points:
        t.add_row(*(fmt(v) for v in (p.elevation_deg, p.bandwidth_hz, p.ms, p.mt, p.gain_margin_db,
                                      p.phase_margin_deg, p.delay_margin_s, p.stable)))  # fmt: skip
    stdout.print(t)
    for f in figures:
        stdout.print(f"wrote {f}")
