"""`vsatctl filter notch|lowpass`: the firmware's difference-equation coefficients."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Annotated

import typer

from ..analysis import FilterDesign, design_lowpass, design_notch
from ..errors import ConfigError
from . import common
from .analyze_cmd import PeriodOpt, _number, checked_period
from .common import JsonOpt, PlotOpt, ProfileOpt, get_profile, option_group, parse_floats

app = typer.Typer(
    rich_markup_mode=None,  # help texts hold units in brackets, not markup
    help="Notch and 2nd-order low-pass filters: continuous G(s) and the backward-Euler "
    "difference equation (b, a with a[0] = 1).",
    no_args_is_help=True,
)

Opt = typer.Option
S = str | None
#: the options ending both filters (--T, --plot, --profile, --json), handed to them as ``out``
Outputs = SimpleNamespace
with_outputs = option_group(
    "out",
    [("period", PeriodOpt, None), ("plot", PlotOpt, None), ("profile", ProfileOpt, None),
     ("json", JsonOpt, False)],
    pack=SimpleNamespace,
)  # fmt: skip


def _required(flag: str, text: str | None) -> float:
    if text is None:
        raise ConfigError(f"{flag} is required")
    return _number(flag, text, minimum=None)


def _period(out: Outputs) -> float:
    """--T checked, or (only then loading the profile) the profile's controller period."""
    if out.period is None:
        return get_profile(out.profile).controller.period_s
    return checked_period(out.period)


def _emit(d: FilterDesign, out: Outputs) -> None:
    path = None
    if out.plot is not None:
        from ..figures.analysis import write_filter_figure

        path = write_filter_figure(d, common.check_out_path(out.plot, "--plot"))
    if out.json:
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
@with_outputs
def notch(
    wn: Annotated[S, Opt("--wn", help="Notch frequency wn (rad/s) (SF1200: 16).")] = None,
    zeta: Annotated[S, Opt("--zeta", help="Damping of the notch zeros (SF1200: 0.05).")] = None,
    poles: Annotated[S, Opt("--poles", help="Real poles N1[,N2] (rad/s) (SF1200: 20).")] = None,
    out: Outputs = None,
) -> None:
    """G(s) = (s^2 + 2 zeta wn s + wn^2)/((s + n1)(s + n2)) and its difference equation."""
    w = _required("--wn", wn)
    z = _required("--zeta", zeta)
    if poles is None:
        raise ConfigError("--poles N1[,N2] is required")
    p = parse_floats("--poles", poles, (1, 2))
    _emit(design_notch(w, z, p[0], p[-1], _period(out)), out)


@app.command("lowpass")
@with_outputs
def lowpass(
    wc: Annotated[S, Opt("--wc", help="Cut-off frequency wc (rad/s) (SF1200: 82).")] = None,
    zeta: Annotated[S, Opt("--zeta", help="Damping ratio (0.7).")] = None,
    out: Outputs = None,
) -> None:
    """G(s) = wc^2/(s^2 + 2 zeta wc s + wc^2) and its difference equation."""
    w = _required("--wc", wc)
    z = _required("--zeta", zeta) if zeta is not None else 0.7
    _emit(design_lowpass(w, z, _period(out)), out)
