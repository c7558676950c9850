"""`vsatctl analyze`: LTI design and stability analysis of one loop, or the thesis's tables."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.markup import escape
from rich.table import Table

from ..analysis import (
    CONTROLLER_KINDS,
    DiscreteSpec,
    LoopAnalysis,
    ThesisTable,
    analyze_loop,
    pi_from_zero,
    pid_from_zeros,
    table_4_3_discretisation_search,
    thesis_summary,
    thesis_tables,
)
from ..analysis.lti import conjugate_groups, format_complex, format_factored
from ..control import ControllerSpec
from ..errors import ConfigError
from . import common as _common  # PlotOpt of issue 14's --frequency hook
from .common import (
    JsonOpt,
    ProfileOpt,
    emit_json,
    fmt,
    get_profile,
    out_dir_callback,
    parse_floats,
    plain_float,
    stdout,
)
from .common import option as _opt

Opt = typer.Option
S = str | None
F = float | None

# which options each controller kind takes (anything else is an error, not silently ignored)
_TAKES = {
    "p": {"kp"},
    "lead": {"lead"},
    "pi": {"kp", "ki", "zeros"},
    "pi-notch": {"kp", "ki", "zeros", "notch", "notch_poles"},
    "pid": {"kp", "ki", "kd", "zeros"},
    "pid-lpf": {"kp", "ki", "kd", "zeros", "lpf"},
    "notch": {"notch", "notch_poles"},
}
_FLAG = {
    "kp": "--kp",
    "ki": "--ki",
    "kd": "--kd",
    "lead": "--lead",
    "notch": "--notch",
    "notch_poles": "--notch-poles",
    "lpf": "--lpf",
    "zeros": "--zeros",
}


def _number(flag: str, text: str | float | None, *, minimum: float | None = 0.0) -> float | None:
    """Parse one number; a non-numeric, non-finite or negative value is one clear line."""
    if text is None:
        return None
    try:
        v = plain_float(text) if isinstance(text, str) else float(text)
    except ValueError:
        raise ConfigError(f"{flag} must be a number, got {text!r}") from None
    if not math.isfinite(v):
        raise ConfigError(f"{flag} must be a finite number, got {text!r}")
    if minimum is not None and v < minimum:
        raise ConfigError(f"{flag} must be >= {minimum:g}, got {v:g}")
    return v


def _kind(text: str) -> str:
    k = text.strip().lower().replace("+", "-").replace("_", "-")
    if k not in CONTROLLER_KINDS:
        raise ConfigError(f"CONTROLLER must be one of {', '.join(CONTROLLER_KINDS)}; got {text!r}")
    return k


def _delay_order(text: str | None) -> int | None:
    if text is None or text.strip().lower() in ("", "none", "0"):
        return None
    t = text.strip().lower()
    if t.startswith("pade") and t[4:] in ("1", "2", "3"):
        return int(t[4:])
    raise ConfigError(f"--delay must be pade1, pade2, pade3 or none; got {text!r}")


def build_spec(kind: str, given: dict[str, Any]) -> ControllerSpec:
    """The ControllerSpec the options describe (unset gains: the thesis's values for the
    kind).  A filter given to its base kind is an error, never a silent switch of the kind (and
    with it of the default gains)."""
    for base, filters, filtered in (("pi", ("notch", "notch_poles"), "pi-notch"),
                                    ("pid", ("lpf",), "pid-lpf")):  # fmt: skip
        used = [_FLAG[f] for f in filters if f in given]
        if kind == base and used:
            raise ConfigError(
                f"{used[0]} needs the {filtered} controller: give it explicitly with its gains, "
                f"e.g. 'vsatctl analyze {filtered} --kp KP --ki KI"
                + (" --kd KD" if base == "pid" else "")
                + f" {used[0]} ...'"
            )
    extra = sorted(set(given) - _TAKES[kind])
    if extra:
        flags = ", ".join(_FLAG[e] for e in extra)
        raise ConfigError(f"{flags} does not apply to a {kind} controller")
    kw: dict[str, Any] = {k: v for k, v in given.items() if k != "zeros"}
    if "zeros" in given:
        z = given["zeros"]
        if kind in ("pi", "pi-notch"):
            if len(z) != 1 or "ki" in given:
                raise ConfigError(
                    "--zeros takes one zero A1 for a PI (Ki = Kp A1) and replaces --ki"
                )
            kp = given.get("kp", ControllerSpec(kind).kp)
            g = pi_from_zero(z[0], kp)
            kw.update(kp=g.kp, ki=g.ki)
        else:
            if len(z) != 2 or "kp" in given or "ki" in given:
                raise ConfigError(
                    "--zeros takes two zeros A1,A2 for a PID (Kp = Kd (A1 + A2), Ki = Kd A1 A2) "
                    "and replaces --kp and --ki"
                )
            g = pid_from_zeros(z[0], z[1], given.get("kd", 1.0))
            kw.update(kp=g.kp, ki=g.ki, kd=g.kd)
    return ControllerSpec(kind, **kw)


# the command's options (module level, so that the command's signature stays readable)
ControllerArg = Annotated[
    S,
    typer.Argument(
        help="p | lead | pi | pid | pid-lpf | pi-notch | notch (optional with --thesis-tables).",
        show_default=False,
    ),
]
KpOpt = _opt(F, "--kp", help="Proportional gain (default: the thesis's).")
KiOpt = _opt(F, "--ki", help="Integral gain [1/s].")
KdOpt = _opt(F, "--kd", help="Derivative gain [s].")
LpfOpt = _opt(S, "--lpf", help="Derivative low-pass WC,ZETA (rad/s, -).")
NotchOpt = _opt(S, "--notch", help="Notch WN,ZETA (rad/s, -).")
NotchPolesOpt = _opt(S, "--notch-poles", help="Notch real poles N1[,N2] (rad/s).")
LeadOpt = _opt(S, "--lead", help="Lead K,Z,P: K (s + Z)/(s + P).")
ZerosOpt = _opt(
    S,
    "--zeros",
    help="Controller zeros instead of gains: A1 (PI, with --kp) or A1,A2 "
    "(PID, with --kd); zero at s = -A.",
)
PlantOpt = _opt(
    str,
    "--plant",
    help="actuator | flexible | linearized | flexible-thesis | 'NUM/DEN' "
    "(coefficients, highest power first: '30/1,20,0' or '[30]/[1,20,0]').",
)
FeedhornZetaOpt = _opt(
    S, "--feedhorn-zeta", help="Feedhorn damping of the flexible plants (default 0.05)."
)
DelayOpt = _opt(
    S, "--delay", help="Also analyse a Pade delay of one period: pade1 | pade2 | pade3."
)
DiscreteOpt = _opt(bool, "--discrete", help="Also analyse the sampled loop (z-plane poles).")
PeriodOpt = _opt(S, "--T", "--dt", help="Sampling period (s) (default: profile).")
PlantMethodOpt = _opt(
    S, "--plant-method", help="zoh | foh | tustin | backward_euler | forward_euler."
)
ControllerMethodOpt = _opt(
    S, "--controller-method", help="Controller discretisation (default backward_euler)."
)
BandPctOpt = _opt(F, "--band-pct", help="Settling band [% of the final value] (default 2).")
SettlingBandOpt = _opt(S, "--settling-band", hidden=True)
RiseLimitsOpt = _opt(S, "--rise-limits", help="Rise limits LO,HI (0.1,0.9).")
PlotDirOpt = _opt(
    Path | None,
    "--plot-dir",
    help="Write the figures (PNG) into this directory.",
    callback=out_dir_callback("--plot-dir"),
)
ExportOpt = _opt(
    S, "--export", help="Print the loop's transfer functions as code: python-control | matlab."
)
TablesOpt = _opt(
    bool, "--thesis-tables", help="Recompute the thesis's tables: computed beside printed."
)
FrequencyOpt = _opt(bool, "--frequency", help="Closed-loop frequency analysis per elevation.")
ElevationsOpt = _opt(S, "--elevations", help="Elevations for --frequency [deg] (15,45,90,115).")


def analyze(
    controller: ControllerArg = None,
    kp: KpOpt = None,
    ki: KiOpt = None,
    kd: KdOpt = None,
    lpf: LpfOpt = None,
    notch: NotchOpt = None,
    notch_poles: NotchPolesOpt = None,
    lead: LeadOpt = None,
    zeros: ZerosOpt = None,
    plant: PlantOpt = "actuator",
    feedhorn_zeta: FeedhornZetaOpt = None,
    delay: DelayOpt = None,
    discrete: DiscreteOpt = False,
    period: PeriodOpt = None,
    plant_method: PlantMethodOpt = None,
    controller_method: ControllerMethodOpt = None,
    band_pct: BandPctOpt = None,
    settling_band: SettlingBandOpt = None,
    rise_limits: RiseLimitsOpt = None,
    plot_dir: PlotDirOpt = None,
    export: ExportOpt = None,
    tables: TablesOpt = False,
    frequency: FrequencyOpt = False,
    elevations: ElevationsOpt = None,
    plot: _common.PlotOpt = None,
    profile: ProfileOpt = None,
    json: JsonOpt = False,
) -> None:
    """Root locus, eigenvalues, step characteristics, margins, Pade delay and z-plane poles of
    one loop -- or, with --thesis-tables, every thesis table recomputed."""
    loop_opts = {
        "--kp": kp, "--ki": ki, "--kd": kd, "--lpf": lpf, "--notch": notch,
        "--notch-poles": notch_poles, "--lead": lead, "--zeros": zeros,
        "--feedhorn-zeta": feedhorn_zeta, "--delay": delay, "--T": period,
        "--plant-method": plant_method, "--controller-method": controller_method,
        "--band-pct": band_pct, "--rise-limits": rise_limits, "--export": export,
    }  # fmt: skip
    prof = get_profile(profile)
    if tables:
        _check_thesis_only(controller, loop_opts, discrete, plant)
        _thesis(prof, plot_dir, json)
        return
    gains = {"kp": kp, "ki": ki, "kd": kd}
    filters = {"lpf": lpf, "notch": notch, "notch_poles": notch_poles, "lead": lead, "zeros": zeros}
    spec = _loop_spec(controller, gains, filters)
    dt = _period(period, prof)
    disc = None
    if discrete or plant_method is not None or controller_method is not None:
        disc = DiscreteSpec(dt, plant_method or "zoh", controller_method or "backward_euler")
    band, limits = _step_definitions(settling_band, band_pct, rise_limits)
    if frequency or elevations is not None or plot is not None:
        from .analyze_frequency import run_frequency

        if not frequency:
            raise ConfigError("--elevations and --plot go with --frequency")
        if plant != "actuator" or disc or band is not None or limits or feedhorn_zeta:
            raise ConfigError(
                "--frequency takes no --plant, --discrete, --settling-band, --rise-limits or "
                "--feedhorn-zeta: it linearises the linkage-loaded actuator at each elevation"
            )
        run_frequency(spec, prof, elevations=elevations, plot=plot, json=json, dt_s=dt,
                      delay_order=_delay_order(delay))  # fmt: skip
        return
    a = analyze_loop(
        plant,
        spec,
        profile=prof,
        dt_s=dt,
        delay_pade_order=_delay_order(delay),
        discrete=disc,
        settling_band=0.02 if band is None else band / 100,
        rise_limits=limits or (0.1, 0.9),
        feedhorn_zeta=_number("--feedhorn-zeta", feedhorn_zeta),
    )
    _emit_loop(a, plot_dir, export, json)


def _check_thesis_only(controller: str | None, loop_opts: dict, discrete: bool, plant: str):
    """--thesis-tables takes no controller and no loop option."""
    used = [k for k, v in loop_opts.items() if v is not None]
    if controller is not None or used or discrete or plant != "actuator":
        what = controller if controller is not None else (used[0] if used else "--plant")
        raise ConfigError(f"--thesis-tables takes no CONTROLLER or loop options (got {what})")


def _loop_spec(controller: str | None, gains: dict, filters: dict) -> ControllerSpec:
    """The ControllerSpec of CONTROLLER and its gain (``gains``: kp, ki, kd) and filter options
    (``filters``: lpf, notch, notch_poles, lead, zeros), each checked."""
    if controller is None:
        raise ConfigError(
            "give a CONTROLLER (" + ", ".join(CONTROLLER_KINDS) + ") or --thesis-tables"
        )
    kind = _kind(controller)
    given: dict[str, Any] = {}
    for name, text in gains.items():
        v = _number(f"--{name}", text)
        if v is not None:
            given[name] = v
    counts = {"lpf": (2,), "notch": (2,), "notch_poles": (1, 2), "lead": (3,), "zeros": (1, 2)}
    for name, text in filters.items():
        if text is not None:
            vals = tuple(parse_floats(_FLAG[name], text, counts[name]))
            if name == "notch_poles" and len(vals) == 1:
                vals = (vals[0], vals[0])
            given[name] = vals
    return build_spec(kind, given)


def checked_period(text: str | None) -> float | None:
    """--T parsed and checked (0..1 s, exclusive of 0); None when not given."""
    dt = _number("--T", text, minimum=None)
    if dt is not None and not 0 < dt <= 1:
        raise ConfigError(f"--T must be within 0..1 s (exclusive of 0), got {dt:g}")
    return dt


def _period(period: str | None, prof) -> float:
    """--T checked, or the profile's controller period."""
    dt = checked_period(period)
    return dt if dt is not None else prof.controller.period_s


def _step_definitions(settling_band: str | None, band_pct: float | None, rise_limits: str | None):
    """(settling band [%] or None, rise limits or None) from the options, checked."""
    if settling_band is not None:
        raise ConfigError(
            "--settling-band (a fraction) is now --band-pct (percent, as in simulate): "
            f"--band-pct {_number('--settling-band', settling_band) * 100:g}"
        )
    band = _number("--band-pct", band_pct)
    if band is not None and not 0 < band < 100:
        raise ConfigError(f"--band-pct must be within 0..100 % (exclusive), got {band:g}")
    limits = tuple(parse_floats("--rise-limits", rise_limits, (2,))) if rise_limits else None
    return band, limits


def _emit_loop(a: LoopAnalysis, plot_dir: Path | None, export: str | None, json: bool) -> None:
    """Write the loop's figures, then its code (--export), its JSON or its tables."""
    figures: list[Path] = []
    if plot_dir is not None:
        from ..figures.analysis import write_analysis_figures

        figures = write_analysis_figures(a, plot_dir)
    if export is not None:
        from ..export import loop_code

        if json:
            raise ConfigError("--export and --json both write stdout; choose one")
        sys.stdout.write(loop_code(a, export.strip().lower()))
        return
    if json:
        emit_json({**a.to_dict(), "figures": [str(f) for f in figures]})
        return
    _print_loop(a)
    for f in figures:
        stdout.print(f"wrote {f}")


# --- rendering ---------------------------------------------------------------------------------
def _eig_table(title: str, eigs) -> Table:
    t = Table(title=title, header_style="bold")
    for c in ("eigenvalue", "time constant (s)", "wn (rad/s)", "zeta", "beta (deg)"):
        t.add_column(c, justify="right")
    for e in conjugate_groups(eigs):
        t.add_row(
            format_complex(e.value, 5),
            fmt(e.time_constant_s, 4),
            fmt(e.wn_rad_s, 4),
            fmt(e.zeta, 4),
            "-" if e.is_real else fmt(e.beta_deg, 4),
        )
    return t


def _step_rows(st) -> list[tuple[str, Any, str]]:
    lo, hi = st.rise_limits
    return [
        ("overshoot", st.overshoot_pct, "%"),
        (f"rise time {lo:.0%}-{hi:.0%}", st.rise_time_s, "s"),
        (f"settling time ({st.settling_band:.0%} band)", st.settling_time_s, "s"),
        ("peak", st.peak, ""),
        ("peak time", st.peak_time_s, "s"),
        ("final value", st.final_value, ""),
    ]


def _margin_rows(m) -> list[tuple[str, Any, str]]:
    gm = "infinite" if math.isinf(m.gain_margin_db) else f"{m.gain_margin_db:.4g}"
    return [
        ("gain margin", gm, "dB"),
        ("  at (phase crossover)", m.phase_crossover_rad_s, "rad/s"),
        ("phase margin", m.phase_margin_deg, "deg"),
        ("  at (gain crossover)", m.gain_crossover_rad_s, "rad/s"),
        ("delay margin", m.delay_margin_s, "s"),
        ("stability margin min|1+L|", m.stability_margin, ""),
    ]


def _kv(title: str, rows) -> Table:
    t = Table(title=title, header_style="bold")
    t.add_column("quantity")
    t.add_column("value", justify="right")
    t.add_column("unit")
    for name, value, unit in rows:
        if isinstance(value, float) and math.isinf(value):
            value = "infinite"
        t.add_row(name, value if isinstance(value, str) else fmt(value, 5), unit)
    return t


def _print_loop(a: LoopAnalysis) -> None:
    e = escape
    stdout.print(
        f"[bold]plant[/bold]       {e(a.plant.label)}:  G(s) = {e(format_factored(a.plant.tf))}"
    )
    stdout.print(
        f"[bold]controller[/bold]  {e(a.controller.label)}:  "
        f"C(s) = {e(format_factored(a.controller.tf))}"
    )
    stdout.print(f"[bold]open loop[/bold]   L(s) = {e(format_factored(a.open_loop))}")
    stdout.print(f"[bold]closed loop[/bold] T(s) = {e(format_factored(a.closed_loop))}")
    for n in a.notes:
        stdout.print(f"note: {e(n)}")
    stdout.print(_eig_table("closed-loop eigenvalues", a.eigenvalues))
    stdout.print(a.verdict)
    ss = a.steady_state
    stdout.print(
        _kv(
            f"steady state (system type {ss.system_type}, final-value theorem)",
            [
                ("position constant Kp", ss.position_constant, ""),
                ("velocity constant Kv", ss.velocity_constant_per_s, "1/s"),
                ("acceleration constant Ka", ss.acceleration_constant_per_s2, "1/s^2"),
                ("error, unit step", ss.step_error, ""),
                ("error, unit ramp", ss.ramp_error_s, "s"),
            ],
        )
    )
    stdout.print(_kv("unit-step response", _step_rows(a.step)))
    stdout.print(_kv("open-loop margins", _margin_rows(a.margins)))
    if a.delay is not None:
        d = a.delay
        t = Table(
            title=f"effect of a Pade-{d.pade_order} delay of {d.delay_s:g} s", header_style="bold"
        )
        for c in ("quantity", "without delay", "with delay", "unit"):
            t.add_column(c, justify="right" if c != "quantity" else "left")
        rows = [
            ("BIBO stable", a.stable, d.stable, ""),
            ("overshoot", a.step.overshoot_pct, d.step.overshoot_pct, "%"),
            ("rise time", a.step.rise_time_s, d.step.rise_time_s, "s"),
            ("settling time", a.step.settling_time_s, d.step.settling_time_s, "s"),
            ("phase margin", a.margins.phase_margin_deg, d.margins.phase_margin_deg, "deg"),
            ("gain margin", a.margins.gain_margin_db, d.margins.gain_margin_db, "dB"),
        ]
        for name, x, y, u in rows:
            t.add_row(name, fmt(x, 5), fmt(y, 5), u)
        stdout.print(t)
        stdout.print(_eig_table("eigenvalues with the delay", d.eigenvalues))
    if a.discrete is not None:
        z = a.discrete
        t = Table(
            title=f"discrete closed loop, T = {z.dt_s:g} s: plant {z.spec.plant_method}, "
            f"controller {z.spec.controller_method}",
            header_style="bold",
        )
        for c in ("z-plane pole", "|z|", "e^{sT} of the s-plane poles"):
            t.add_column(c, justify="right")
        sampled = [complex(p) for p in z.sampled_poles if p.imag >= 0]
        for p in (complex(q) for q in z.poles if q.imag >= 0):
            near = min(sampled, key=lambda q, p=p: abs(q - p)) if sampled else None
            if near is not None:
                sampled.remove(near)
            mapped = "" if near is None else format_complex(near, 5)
            t.add_row(format_complex(p, 5), f"{abs(p):.5f}", mapped)
        stdout.print(t)
        stdout.print(
            "discrete verdict: every pole inside the unit circle (stable)"
            if z.stable
            else "discrete verdict: pole(s) on or outside the unit circle (not stable)"
        )
        stdout.print(
            _kv(
                f"discrete step response (system type {z.steady_state.system_type})",
                _step_rows(z.step)[:3]
                + [("error, unit step (final value)", z.steady_state.step_error, "")],
            )
        )


def _value_text(v, decimals: int) -> str:
    d = max(0, min(decimals, 6))
    if isinstance(v, complex):
        return f"{v.real:.{d}f} ± j{abs(v.imag):.{d}f}"
    if isinstance(v, float) and not math.isfinite(v):
        return fmt(v)
    return f"{v:.{d}f}"


def _cell_decimals(c) -> int:
    text = c.printed.replace("±", " ").replace("j", " ").split()
    dec = max((len(t.split(".")[1]) if "." in t else 0) for t in text)
    return dec + 2


def _print_table(t: ThesisTable) -> None:
    r = Table(
        title=escape(f"{t.title}  ({t.n_match}/{t.n_cells} cells match)"),
        caption=escape(f"{t.source} | {t.setup}"),
        header_style="bold",
        caption_justify="left",
    )
    for c, j in (
        ("case", "left"),
        ("quantity", "left"),
        ("printed", "right"),
        ("computed", "right"),
        ("difference", "right"),
        ("", "center"),
        ("note", "left"),
    ):
        r.add_column(c, justify=j)  # fmt: skip
    notes: list[str] = []
    for c in t.cells:
        dec = _cell_decimals(c)
        mark = ""
        if c.note:
            if c.note not in notes:
                notes.append(c.note)
            mark = f"[{notes.index(c.note) + 1}]"
        diff = c.difference
        r.add_row(
            escape(c.case),
            escape(c.quantity),
            escape(c.printed + (f" {c.unit}" if c.unit else "")),
            _value_text(c.computed, dec),
            _value_text(complex(diff) if isinstance(diff, complex) else float(diff), dec),
            "[green]ok[/green]" if c.match else "[red]differs[/red]",
            escape(mark),
        )
    stdout.print(r)
    for i, n in enumerate(notes, 1):
        stdout.print(escape(f"  [{i}] {n}"))
    for n in t.notes:
        stdout.print(escape(f"  * {n}"))
    stdout.print()


def _thesis(prof, plot_dir: Path | None, json: bool) -> None:
    tabs = thesis_tables(prof)
    search = table_4_3_discretisation_search(prof)
    figures: list[Path] = []
    if plot_dir is not None:
        from ..figures.analysis import write_thesis_figures

        figures = write_thesis_figures(plot_dir, prof)
    summary = thesis_summary(tabs)
    if json:
        emit_json(
            {
                "tables": [t.to_dict() for t in tabs],
                "table_4_3_discretisation": search.to_dict(),
                "summary": summary,
                "figures": [str(f) for f in figures],
            }
        )
        return
    for t in tabs:
        _print_table(t)
        if t.key == "table_4_3":
            s = Table(
                title="Table 4-3: which discretisation reproduces the printed poles "
                "(rows 5/25, 1.45/5, 1.45/2, 2.45/5)",
                header_style="bold",
            )
            for c in ("discretisation", "max |Δz|", "values at 4 decimals"):
                s.add_column(c, justify="left" if c == "discretisation" else "right")
            for row in search.rows:
                s.add_row(row.label, f"{row.max_abs_difference:.2e}", f"{row.n_match}/8")
            stdout.print(s)
            stdout.print(escape(f"  -> Table 4-3 is reproduced by {search.best.label}."))
            stdout.print()
    stdout.print(
        f"[bold]{summary['matched']} of {summary['cells']} printed cells reproduced at the "
        f"printed rounding[/bold]; {summary['differ']} differ (each with its reason above)."
    )
    for f in figures:
        stdout.print(f"wrote {f}")
