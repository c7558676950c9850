"""`vsatctl filter notch|lowpass`: the firmware's difference-equation coefficients."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ..analysis import FilterDesign, design_lowpass, design_notch
from ..errors import ConfigError
from . import common
from .analyze_cmd import PeriodOpt, _number, checked_period
from .common import JsonOpt, PlotOpt, ProfileOpt, get_profile, parse_floats

app = typer.Typer(
    rich_markup_mode=None,  # help texts hold units in brackets, not markup
    help="Notch and 2nd-order low-pass filters: continuous G(s) and the backward-Euler "
    "difference equation (b, a with a[0] = 1).",
    no_args_is_help=True,
)

Opt = typer.Option
S = str | None


def _required(flag: str, text: str | None) -> float:
    if text is None:
        raise ConfigError(f"{flag} is required")
    return _number(flag, text, minimum=None)


def _period(text: str | None, profile) -> float:
    """--T checked, or (only then loading the profile) the profile's controller period."""
    if text is None:
        return get_profile(profile).controller.period_s
    return checked_period(text)


def _emit(d: FilterDesign, plot: Path | None, json: bool) -> None:
    path = None
    if plot is not None:
        from ..figures.analysis import write_filter_figure

        path = write_filter_figure(d, common.check_out_path(plot, "--plot"))
    if json:
        common.emit_json({**d.to_dict(), "figure": str(path) if path else None})
        return
    rows = [(k, v, PARAM_UNITS.get(k, "")) for k, v in d.params.items()]
    rows += [
        ("T", d.dt_s, "s"),
        ("G(s)", d.continuous_text(), ""),
        ("b", ", ".join(f"{v:.6g}" for v in d.b), ""),
        ("a", ", ".join(f"{v:.6g}" for v in d.a), ""),
        ("difference equation", d.difference_equation(), ""),
        ("DC gain", d.dc_gain, ""),
    ]
    title = f"{d.kind} filter (backward Euler s = (z - 1)/(T z))"
    common.stdout.print(common.kv_table(title, rows, 6))
    if path:
        common.stdout.print(f"wrote {path}")


PARAM_UNITS = {"wn_rad_s": "rad/s", "wc_rad_s": "rad/s", "n1": "rad/s", "n2": "rad/s", "zeta": "-"}


@app.command("notch")
def notch(
    wn: Annotated[S, Opt("--wn", help="Notch frequency wn (rad/s) (SF1200: 16).")] = None,
    zeta: Annotated[S, Opt("--zeta", help="Damping of the notch zeros (SF1200: 0.05).")] = None,
    poles: Annotated[S, Opt("--poles", help="Real poles N1[,N2] (rad/s) (SF1200: 20).")] = None,
    period: PeriodOpt = None,
    plot: PlotOpt = None,
    profile: ProfileOpt = None,
    json: JsonOpt = False,
) -> None:
    """G(s) = (s^2 + 2 zeta wn s + wn^2)/((s + n1)(s + n2)) and its difference equation."""
    w = _required("--wn", wn)
    z = _required("--zeta", zeta)
    if poles is None:
        raise ConfigError("--poles N1[,N2] is required")
    p = parse_floats("--poles", poles, (1, 2))
    d = design_notch(w, z, p[0], p[-1], _period(period, profile))
    _emit(d, plot, json)


@app.command("lowpass")
def lowpass(
    wc: Annotated[S, Opt("--wc", help="Cut-off frequency wc (rad/s) (SF1200: 82).")] = None,
    zeta: Annotated[S, Opt("--zeta", help="Damping ratio (0.7).")] = None,
    period: PeriodOpt = None,
    plot: PlotOpt = None,
    profile: ProfileOpt = None,
    json: JsonOpt = False,
) -> None:
    """G(s) = wc^2/(s^2 + 2 zeta wc s + wc^2) and its difference equation."""
    w = _required("--wc", wc)
    z = _required("--zeta", zeta) if zeta is not None else 0.7
    d = design_lowpass(w, z, _period(period, profile))
    _emit(d, plot, json)
