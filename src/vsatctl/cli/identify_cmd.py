"""`vsatctl identify openloop|mode|deadzone|spectrum`: model parameters from logged CSV data."""

from __future__ import annotations

import functools
import math
import sys
from pathlib import Path
from types import SimpleNamespace
from typing import Annotated

import typer
from rich.progress import BarColumn, DownloadColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from ..errors import ConfigError, one_of, require_in_range, require_positive
from ..ident.deadzone import identify_deadzone, stall_estimate
from ..ident.io import TIME_COL, read_log
from ..ident.modal import identify_mode
from ..ident.plausibility import check_plausible
from ..ident.spectrum import analyse_spectrum
from ..ident.step import identify_openloop, step_from_log
from .common import (
    F,
    ForceOpt,
    JsonOpt,
    PlotOpt,
    ProfileOpt,
    check_out_path,
    emit_json,
    fmt,
    get_profile,
    kv_table,
    option,
    option_group,
    out_file_callback,
    parse_floats,
    stderr,
    stdout,
    write_profile_option,
)
from .mat_option import MatOpt, write_mat_option

app = typer.Typer(
    rich_markup_mode=None,  # help texts hold units in brackets, not markup
    help="Identify model parameters from logged CSV data (open-loop step, feedhorn mode, "
    "dead zone, noise spectrum).",
    no_args_is_help=True,
)

TimeColOpt = Annotated[
    str, typer.Option("--time-col", help="Name of the time column [s] in the CSV header.")
]
TimeScaleOpt = Annotated[
    float,
    typer.Option(
        "--time-scale",
        help="Seconds per unit of the time column (0.001 for milliseconds, 1e-6 for us).",
    ),
]
PositionColOpt = Annotated[str, typer.Option("--position-col", help="Position column [BITS].")]
#: --time-col and --time-scale, handed to a command as ``times`` and on to :func:`_read`
with_time_options = option_group(
    "times", [("time_col", TimeColOpt, TIME_COL), ("time_scale", TimeScaleOpt, 1.0)],
    pack=SimpleNamespace,
)  # fmt: skip
# the commands' own options (module level, so that the signatures stay readable)
PwmOpt = option(
    str | None,
    "--pwm",
    help="Step amplitude(s) [bits]: one for all files or one per file, comma-separated "
    "(default: read from the u column).",
)
FitMethodOpt = option(str, "--method", help="lsq (whole-response fit) or thesis (slope/intercept).")
LinearFromOpt = option(
    F, "--linear-from", help="thesis: start of the linear part [s after the step] (auto)."
)
OptionalUColOpt = option(str, "--u-col", help="Control-input column [bits], optional in the log.")
AllowImplausibleOpt = option(
    bool,
    "--allow-implausible",
    help="Accept c, a, Jeq more than 10x away from the profile's (refused otherwise).",
)
#: deadzone's stall options, handed to it as ``stall``: the keywords of stall_estimate
with_stall_options = option_group(
    "stall",
    [
        ("kp", option(F, "--kp", help="Proportional gain, when the log has no u column: u = Kp e."),
         None),
        ("target_bits",
         option(F, "--target", help="Step target [BITS], when the log has no target column."),
         None),
        ("hold_s", option(float, "--hold", help="Shortest stall [s] counted as stopped."), 1.0),
        ("tol_bits",
         option(F, "--tol-bits", help="Position band of a stall [BITS] (auto: 1 + 3 noise)."),
         None),
    ],
)  # fmt: skip
#: deadzone's log columns, handed to it as ``columns``: the keywords of stall_estimate
with_stall_columns = option_group(
    "columns",
    [
        ("position_col", PositionColOpt, "position_bits"),
        ("u_col", option(str, "--u-col", help="Control-input column [bits]."), "u_bits"),
        ("target_col", option(str, "--target-col", help="Target column [BITS]."), "target_bits"),
        ("error_col", option(str, "--error-col", help="Error column [BITS]."), "error_bits"),
    ],
)
DifferentiateOpt = option(bool, "--differentiate", help="Differentiate first: (x(k) - x(k-1)) / T.")
SplitHzOpt = option(F, "--split-hz", help="Low/high boundary [Hz] (auto: widest gap).")
#: files larger than this show a progress bar while they are read [bytes]
PROGRESS_BYTES = 8 << 20


def _read(file, columns, times: SimpleNamespace, **kw):
    """read_log (the time column and scale from ``times``) with a progress bar on stderr for a
    large file, when stderr is a terminal (with or without --json)."""
    kw.update(time_col=times.time_col, time_scale=times.time_scale)
    try:
        size = Path(file).stat().st_size
    except OSError:
        size = 0
    if size < PROGRESS_BYTES or not sys.stderr.isatty():  # a bar only for a person watching
        return read_log(file, columns, **kw)
    with Progress(
        TextColumn(f"reading {Path(file).name}"),
        BarColumn(),
        DownloadColumn(),
        TimeElapsedColumn(),
        console=stderr,
        transient=True,
    ) as bar:
        task = bar.add_task("read", total=size)
        return read_log(
            file, columns, progress=lambda done, total: bar.update(task, completed=done), **kw
        )


WriteProfileOpt = Annotated[
    Path | None,
    typer.Option(
        "--write-profile",
        help="Write a copy of the profile (built-in or --profile) with the identified values.",
        callback=out_file_callback("--write-profile"),
    ),
]
_EXPORTS = [("plot", PlotOpt, None), ("mat", MatOpt, None)]
_WRITE = [("write_profile", WriteProfileOpt, None), ("force", ForceOpt, False)]
_COMMON = [("profile", ProfileOpt, None), ("json", JsonOpt, False)]
#: the output options ending every identify command, handed to it as ``out`` (a namespace)
Outputs = SimpleNamespace
with_outputs = option_group("out", [*_EXPORTS, *_WRITE, *_COMMON], pack=SimpleNamespace)
#: the same without --write-profile and --force (spectrum identifies no profile value)
with_figure_outputs = option_group("out", [*_EXPORTS, *_COMMON], pack=SimpleNamespace)


def _plot(path, draw):
    if path is None:
        return None
    check_out_path(path, "--plot")
    return str(draw(path))


def _ci(pair) -> str:
    lo, hi = pair
    return f"{fmt(lo, 5)} .. {fmt(hi, 5)}"


def _names(files) -> str:
    return ", ".join(Path(f).name for f in files)


def _emit(res, out: Outputs, draw, show, **extra):
    """The --mat file, the --plot figure, then with --json the result on stdout (``extra``
    before the figure's path), else ``show()`` and the files written."""
    write_mat_option(out.mat, res)
    figure = _plot(out.plot, draw)
    if out.json:
        emit_json({**res.to_dict(), **extra, "figure": figure})
        return
    show()
    _wrote(extra.get("profile_written"), figure)


def _table(title, columns, **kw) -> Table:
    """A table of right-aligned ``columns``."""
    t = Table(title=title, **kw)
    for col in columns:
        t.add_column(col, justify="right")
    return t


def _wrote(written, plot):
    for what, p in (("profile", written), ("figure", plot)):
        if p:
            stdout.print(f"wrote {what} {p}")


@app.command("openloop")
@with_time_options
@with_outputs
def openloop(
    files: Annotated[
        list[Path], typer.Argument(help="CSV logs of open-loop PWM steps, one run each.")
    ],
    pwm: PwmOpt = None,
    method: FitMethodOpt = "lsq",
    linear_from: LinearFromOpt = None,
    times: SimpleNamespace = None,
    position_col: PositionColOpt = "position_bits",
    u_col: OptionalUColOpt = "u_bits",
    allow_implausible: AllowImplausibleOpt = False,
    out: Outputs = None,
) -> None:
    """Actuator model c a / (s (s + a)), Jeq and Beq from open-loop step logs (SPEC 9)."""
    one_of("--method", method, ("lsq", "thesis"))
    if linear_from is not None:
        if method != "thesis":
            raise ConfigError("--linear-from applies to --method thesis only")
        require_positive("--linear-from", linear_from, unit="s", allow_zero=True)
    prof = get_profile(out.profile)
    amps = _amplitudes(pwm, len(files), prof)
    steps = []
    for f, amp in zip(files, amps, strict=True):
        log = _read(f, [position_col], times, optional=[u_col],
                    purpose="open-loop identification")  # fmt: skip
        steps.append(step_from_log(log, pwm_bits=amp, position_col=position_col, u_col=u_col))
    res = identify_openloop(steps, prof, method=method, linear_from_s=linear_from)
    if not allow_implausible:
        check_plausible(res, prof, _names(files))
    written = write_profile_option(
        out,
        res.profile_updates(),
        f"actuator identified by `vsatctl identify openloop --method {method}` from "
        f"{_names(files)}: c {res.c:.5g}, a {res.a:.5g} 1/s",
    )

    def draw(p):
        from ..figures.ident import plot_openloop

        return plot_openloop(res, steps, p)

    show = functools.partial(_print_openloop, res, files, method, len(steps))
    _emit(res, out, draw, show, profile_written=written)


def _amplitudes(pwm, n_files, prof) -> list:
    """--pwm as one amplitude per file [bits] (None each: read from the u column)."""
    if pwm is None:
        return [None] * n_files
    amps = parse_floats("--pwm", pwm, tuple(range(1, 1001)))  # the count is checked below
    if len(amps) not in (1, n_files):
        raise ConfigError(
            f"--pwm needs one amplitude for every file or one per file ({n_files} "
            f"file(s)), got {len(amps)}: {pwm!r}"
        )
    if len(amps) == 1:
        amps = amps * n_files
    if any(a == 0 for a in amps):
        raise ConfigError(f"--pwm must not be 0, got {pwm!r}")
    top = prof.limits.u_max_bits
    if any(abs(a) > top for a in amps):
        raise ConfigError(
            f"--pwm must be within -{top}..{top} bits (u_max_bits of profile {prof.name}), "
            f"got {pwm!r}"
        )
    return amps


def _print_openloop(res, files, method, n_steps) -> None:
    rows = [
        ("c", res.c, "BITS/(bit s)"),
        ("a", res.a, "1/s"),
        ("time constant 1/a", 1 / res.a, "s"),
        ("Jeq", res.jeq_kg, "kg"),
        ("Beq", res.beq_ns_per_m, "N s/m"),
        ("mean squared error", res.mse_bits2, "BITS^2"),
    ]
    t = kv_table(f"open-loop identification ({method}, {n_steps} run(s))", rows)
    stdout.print(t)
    stdout.print(
        f"95 % confidence: c {_ci(res.c_ci95)}, a {_ci(res.a_ci95)} 1/s, "
        f"Jeq {_ci(res.jeq_ci95)} kg, Beq {_ci(res.beq_ci95)} N s/m"
    )
    if len(res.runs) > 1 or method == "thesis":
        cols = ("log", "PWM", "O.Lm BITS/s", "O.Lc BITS", "c", "a 1/s", "MSE BITS^2")
        tr = _table("per run", cols, header_style="bold")
        for f, r in zip(files, res.runs, strict=True):
            tr.add_row(
                Path(f).name,
                fmt(r.amp_bits),
                fmt(r.slope_bits_s, 5),
                fmt(r.intercept_bits, 6),
                fmt(r.c, 5),
                fmt(r.a, 4),
                fmt(r.mse_bits2, 4),
            )
        stdout.print(tr)


@app.command("mode")
@with_time_options
@with_outputs
def mode(
    file: Annotated[Path, typer.Argument(help="CSV log of the free vibration (accelerometer).")],
    column: Annotated[str, typer.Option("--column", help="Signal column.")] = "accel",
    method: Annotated[
        str,
        typer.Option("--method", help="fit (damped sinusoid) or thesis (FFT + log decrement)."),
    ] = "fit",
    times: SimpleNamespace = None,
    out: Outputs = None,
) -> None:
    """Feedhorn mode from an impulse response: wd, wn, zeta (thesis 5.1.1)."""
    one_of("--method", method, ("fit", "thesis"))
    get_profile(out.profile)
    log = _read(
        file,
        [column],
        times,
        min_samples=20,
        purpose="the mode",
    )
    res = identify_mode(log.time_s, log[column], method=method, source=str(file), column=column)
    written = write_profile_option(
        out,
        res.profile_updates(),
        f"feedhorn mode identified by `vsatctl identify mode --method {method}` from "
        f"{file.name}: wd {res.wd_rad_s:.5g} rad/s, zeta {res.zeta:.4g}",
    )

    def draw(p):
        from ..figures.ident import plot_mode

        return plot_mode(log.time_s, log[column], res, p)

    _emit(res, out, draw, functools.partial(_print_mode, res, file, column, method),
          profile_written=written)  # fmt: skip


def _print_mode(res, file, column, method) -> None:
    e = res.to_dict()["estimates"]
    rows = [
        ("damped natural frequency wd", res.wd_rad_s, "rad/s"),
        ("  (in Hz)", res.wd_hz, "Hz"),
        ("natural frequency wn", res.wn_rad_s, "rad/s"),
        ("damping ratio zeta", res.zeta, ""),
        ("FFT peak", e["fft_wd_rad_s"], "rad/s"),
        (
            f"log decrement ({e['logdec_peaks']} peaks, {e['logdec_cycles']:.0f} cycles)",
            e["logdec_zeta"],
            "zeta",
        ),
        ("fit wd", e["fit_wd_rad_s"], "rad/s"),
        ("fit zeta", e["fit_zeta"], ""),
    ]
    stdout.print(kv_table(f"feedhorn mode ({method}) of {file.name}:{column}", rows))
    stdout.print(
        f"95 % confidence (fit): wd {_ci(res.fit.wd_ci95)} rad/s, zeta {_ci(res.fit.zeta_ci95)}"
    )


@app.command("deadzone")
@with_stall_options
@with_time_options
@with_stall_columns
@with_outputs
def deadzone(
    files: Annotated[
        list[Path],
        typer.Argument(
            help="CSV logs of uncompensated (P-control) closed-loop steps, up and down."
        ),
    ],
    stall: dict | None = None,
    times: SimpleNamespace = None,
    columns: dict | None = None,
    out: Outputs = None,
) -> None:
    """Static-friction dead zone (up, down) from where P-control steps stall (thesis 3.2.3)."""
    prof = get_profile(out.profile)
    _check_deadzone_options(prof, **stall)
    position_col = columns["position_col"]
    optional = [columns[k] for k in ("u_col", "target_col", "error_col")]
    logs, runs = [], []
    for f in files:
        log = _read(f, [position_col], times, optional=optional,
                    purpose="dead-zone identification")  # fmt: skip
        logs.append(log)
        runs.append(stall_estimate(log, **columns, **stall))
    res = identify_deadzone(runs)
    updates = res.profile_updates()
    if out.write_profile is not None and not updates["friction"]:
        raise ConfigError("--write-profile: no dead zone was identified")
    written = write_profile_option(
        out,
        updates,
        f"dead zone identified by `vsatctl identify deadzone` from {_names(files)}: "
        f"up {res.up_bits:g}, down {res.down_bits:g} bits",
    )

    def draw(p):
        from ..figures.ident import plot_deadzone

        return plot_deadzone(logs, res, p, position_col=position_col, u_col=columns["u_col"])

    _emit(res, out, draw, functools.partial(_print_deadzone, res, files), profile_written=written)


def _check_deadzone_options(prof, kp, target_bits, hold_s, tol_bits) -> None:
    require_positive("--hold", hold_s, unit="s")
    if kp is not None:
        require_in_range("--kp", kp, 1e-6, 1e6)
    if target_bits is not None:
        from ..kinematics import ElevationLinkage

        lk = ElevationLinkage(prof)
        lo, hi = (v * lk.units.bits_per_m for v in lk.operating_stroke_range_m)
        require_in_range(
            "--target", target_bits, lo, hi, unit="BITS", context=f"operating range of {prof.name}"
        )
    if tol_bits is not None:
        require_positive("--tol-bits", tol_bits, unit="BITS")


def _print_deadzone(res, files) -> None:
    cols = ("log", "direction", "u at stall, bits", "final error, BITS", "stalled from, s")
    t = _table("dead zone from closed-loop stalls", cols, header_style="bold")
    for f, r in zip(files, res.runs, strict=True):
        t.add_row(
            Path(f).name,
            r.direction,
            fmt(r.u_stall_bits),
            fmt(r.error_final_bits),
            fmt(r.stall_from_s),
        )
    stdout.print(t)
    stdout.print(
        f"dead zone: up {fmt(res.up_bits)} bits, down {fmt(res.down_bits)} bits "
        f"(resolution about {fmt(max(r.resolution_bits for r in res.runs))} bits)"
    )


@app.command("spectrum")
@with_time_options
@with_figure_outputs
def spectrum(
    file: Annotated[Path, typer.Argument(help="CSV log.")],
    column: Annotated[str, typer.Option("--column", help="Signal column.")],
    differentiate: DifferentiateOpt = False,
    n_peaks: Annotated[int, typer.Option("--n-peaks", help="Most peaks reported.")] = 6,
    split_hz: SplitHzOpt = None,
    times: SimpleNamespace = None,
    out: Outputs = None,
) -> None:
    """Dominant low- and high-frequency components of a signal, for a low-pass cutoff."""
    get_profile(out.profile)
    log = _read(
        file,
        [column],
        times,
        min_samples=16,
        purpose="a spectrum",
    )
    res = analyse_spectrum(
        log.time_s,
        log[column],
        differentiate_first=differentiate,
        n_peaks=n_peaks,
        split_hz=split_hz,
        source=str(file),
        column=column,
    )

    def draw(p):
        from ..figures.ident import plot_spectrum

        return plot_spectrum(res, p)

    _emit(res, out, draw, functools.partial(_print_spectrum, res, file, column, differentiate))


def _print_spectrum(res, file, column, differentiate) -> None:
    title = f"spectrum of {'d/dt ' if differentiate else ''}{file.name}:{column}"
    t = _table(title, ("peak, Hz", "rad/s", "amplitude", "group"))
    for f0, a0 in zip(res.peaks_hz, res.peak_amplitudes, strict=True):
        group = "high" if f0 in res.high_peaks_hz else "low"
        t.add_row(fmt(f0), fmt(math.tau * f0), fmt(a0), group)
    stdout.print(t)
    stdout.print(
        f"resolution {fmt(res.resolution_hz)} Hz; split at {fmt(res.split_hz)} Hz; suggested "
        f"low-pass cutoff {fmt(res.suggested_cutoff_hz)} Hz "
        f"({fmt(res.suggested_cutoff_rad_s)} rad/s)"
    )
