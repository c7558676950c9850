"""`vsatctl identify openloop|mode|deadzone|spectrum`: model parameters from logged CSV data."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.progress import BarColumn, DownloadColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from ..errors import ConfigError, one_of, require_in_range, require_positive
from ..ident.deadzone import identify_deadzone, stall_estimate
from ..ident.io import TIME_COL, read_log
from ..ident.modal import identify_mode
from ..ident.plausibility import check_plausible
from ..ident.profile_write import write_identified_profile
from ..ident.spectrum import analyse_spectrum
from ..ident.step import identify_openloop, step_from_log
from .common import (
    JsonOpt,
    PlotOpt,
    ProfileOpt,
    check_out_path,
    emit_json,
    fmt,
    get_profile,
    kv_table,
    out_file_callback,
    parse_floats,
    stderr,
    stdout,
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
#: files larger than this show a progress bar while they are read [bytes]
PROGRESS_BYTES = 8 << 20


def _read(file, columns, *, json: bool, **kw):
    """read_log with a progress bar on stderr for a large file, when stderr is a terminal
    (with or without --json)."""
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
ForceOpt = Annotated[bool, typer.Option("--force", help="Overwrite the --write-profile file.")]


def _write_profile(out, updates, profile, note, force):
    if out is None:
        return None
    write_identified_profile(out, updates, base=profile, note=note, force=force)
    return str(out)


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


def _emit(res, mat, plot, draw, json, **extra):
    """The --mat file, the --plot figure and, with --json, the result on stdout (``extra``
    before the figure's path); returns the figure's path (None without --plot)."""
    write_mat_option(mat, res)
    figure = _plot(plot, draw)
    if json:
        emit_json({**res.to_dict(), **extra, "figure": figure})
    return figure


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
def openloop(
    files: Annotated[
        list[Path], typer.Argument(help="CSV logs of open-loop PWM steps, one run each.")
    ],
    pwm: Annotated[
        str | None,
        typer.Option(
            "--pwm",
            help="Step amplitude(s) [bits]: one for all files or one per file, comma-separated "
            "(default: read from the u column).",
        ),
    ] = None,
    method: Annotated[
        str, typer.Option("--method", help="lsq (whole-response fit) or thesis (slope/intercept).")
    ] = "lsq",
    linear_from: Annotated[
        float | None,
        typer.Option(
            "--linear-from", help="thesis: start of the linear part [s after the step] (auto)."
        ),
    ] = None,
    time_col: TimeColOpt = TIME_COL,
    time_scale: TimeScaleOpt = 1.0,
    position_col: Annotated[
        str, typer.Option("--position-col", help="Position column [BITS].")
    ] = "position_bits",
    u_col: Annotated[
        str, typer.Option("--u-col", help="Control-input column [bits], optional in the log.")
    ] = "u_bits",
    allow_implausible: Annotated[
        bool,
        typer.Option(
            "--allow-implausible",
            help="Accept c, a, Jeq more than 10x away from the profile's (refused otherwise).",
        ),
    ] = False,
    plot: PlotOpt = None,
    mat: MatOpt = None,
    write_profile: WriteProfileOpt = None,
    force: ForceOpt = False,
    profile: ProfileOpt = None,
    json: JsonOpt = False,
) -> None:
    """Actuator model c a / (s (s + a)), Jeq and Beq from open-loop step logs (SPEC 9)."""
    one_of("--method", method, ("lsq", "thesis"))
    if linear_from is not None:
        if method != "thesis":
            raise ConfigError("--linear-from applies to --method thesis only")
        require_positive("--linear-from", linear_from, unit="s", allow_zero=True)
    prof = get_profile(profile)
    amps = _amplitudes(pwm, len(files), prof)
    steps = []
    for f, amp in zip(files, amps, strict=True):
        log = _read(f, [position_col], json=json, optional=[u_col], time_col=time_col,
                    time_scale=time_scale, purpose="open-loop identification")  # fmt: skip
        steps.append(step_from_log(log, pwm_bits=amp, position_col=position_col, u_col=u_col))
    res = identify_openloop(steps, prof, method=method, linear_from_s=linear_from)
    if not allow_implausible:
        check_plausible(res, prof, _names(files))
    written = _write_profile(
        write_profile,
        res.profile_updates(),
        profile,
        f"actuator identified by `vsatctl identify openloop --method {method}` from "
        f"{_names(files)}: c {res.c:.5g}, a {res.a:.5g} 1/s",
        force,
    )

    def draw(p):
        from ..figures.ident import plot_openloop

        return plot_openloop(res, steps, p)

    figure = _emit(res, mat, plot, draw, json, profile_written=written)
    if json:
        return
    _print_openloop(res, files, method, len(steps))
    _wrote(written, figure)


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
def mode(
    file: Annotated[Path, typer.Argument(help="CSV log of the free vibration (accelerometer).")],
    column: Annotated[str, typer.Option("--column", help="Signal column.")] = "accel",
    method: Annotated[
        str,
        typer.Option("--method", help="fit (damped sinusoid) or thesis (FFT + log decrement)."),
    ] = "fit",
    time_col: TimeColOpt = TIME_COL,
    time_scale: TimeScaleOpt = 1.0,
    plot: PlotOpt = None,
    mat: MatOpt = None,
    write_profile: WriteProfileOpt = None,
    force: ForceOpt = False,
    profile: ProfileOpt = None,
    json: JsonOpt = False,
) -> None:
    """Feedhorn mode from an impulse response: wd, wn, zeta (thesis 5.1.1)."""
    one_of("--method", method, ("fit", "thesis"))
    get_profile(profile)
    log = _read(
        file,
        [column],
        json=json,
        time_col=time_col,
        time_scale=time_scale,
        min_samples=20,
        purpose="the mode",
    )
    res = identify_mode(log.time_s, log[column], method=method, source=str(file), column=column)
    written = _write_profile(
        write_profile,
        res.profile_updates(),
        profile,
        f"feedhorn mode identified by `vsatctl identify mode --method {method}` from "
        f"{file.name}: wd {res.wd_rad_s:.5g} rad/s, zeta {res.zeta:.4g}",
        force,
    )

    def draw(p):
        from ..figures.ident import plot_mode

        return plot_mode(log.time_s, log[column], res, p)

    figure = _emit(res, mat, plot, draw, json, profile_written=written)
    if json:
        return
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
    _wrote(written, figure)


@app.command("deadzone")
def deadzone(
    files: Annotated[
        list[Path],
        typer.Argument(
            help="CSV logs of uncompensated (P-control) closed-loop steps, up and down."
        ),
    ],
    kp: Annotated[
        float | None,
        typer.Option("--kp", help="Proportional gain, when the log has no u column: u = Kp e."),
    ] = None,
    target: Annotated[
        float | None,
        typer.Option("--target", help="Step target [BITS], when the log has no target column."),
    ] = None,
    hold: Annotated[
        float, typer.Option("--hold", help="Shortest stall [s] counted as stopped.")
    ] = 1.0,
    tol_bits: Annotated[
        float | None,
        typer.Option("--tol-bits", help="Position band of a stall [BITS] (auto: 1 + 3 noise)."),
    ] = None,
    time_col: TimeColOpt = TIME_COL,
    time_scale: TimeScaleOpt = 1.0,
    position_col: Annotated[
        str, typer.Option("--position-col", help="Position column [BITS].")
    ] = "position_bits",
    u_col: Annotated[str, typer.Option("--u-col", help="Control-input column [bits].")] = "u_bits",
    target_col: Annotated[
        str, typer.Option("--target-col", help="Target column [BITS].")
    ] = "target_bits",
    error_col: Annotated[
        str, typer.Option("--error-col", help="Error column [BITS].")
    ] = "error_bits",
    plot: PlotOpt = None,
    mat: MatOpt = None,
    write_profile: WriteProfileOpt = None,
    force: ForceOpt = False,
    profile: ProfileOpt = None,
    json: JsonOpt = False,
) -> None:
    """Static-friction dead zone (up, down) from where P-control steps stall (thesis 3.2.3)."""
    prof = get_profile(profile)
    _check_deadzone_options(prof, hold, kp, target, tol_bits)
    logs, runs = [], []
    for f in files:
        log = _read(f, [position_col], json=json, optional=[u_col, target_col, error_col],
                    time_col=time_col, time_scale=time_scale,
                    purpose="dead-zone identification")  # fmt: skip
        logs.append(log)
        runs.append(
            stall_estimate(
                log,
                position_col=position_col,
                u_col=u_col,
                target_col=target_col,
                error_col=error_col,
                kp=kp,
                target_bits=target,
                hold_s=hold,
                tol_bits=tol_bits,
            )
        )
    res = identify_deadzone(runs)
    updates = res.profile_updates()
    if write_profile is not None and not updates["friction"]:
        raise ConfigError("--write-profile: no dead zone was identified")
    written = _write_profile(
        write_profile,
        updates,
        profile,
        f"dead zone identified by `vsatctl identify deadzone` from {_names(files)}: "
        f"up {res.up_bits:g}, down {res.down_bits:g} bits",
        force,
    )

    def draw(p):
        from ..figures.ident import plot_deadzone

        return plot_deadzone(logs, res, p, position_col=position_col, u_col=u_col)

    figure = _emit(res, mat, plot, draw, json, profile_written=written)
    if json:
        return
    _print_deadzone(res, files)
    _wrote(written, figure)


def _check_deadzone_options(prof, hold, kp, target, tol_bits) -> None:
    require_positive("--hold", hold, unit="s")
    if kp is not None:
        require_in_range("--kp", kp, 1e-6, 1e6)
    if target is not None:
        from ..kinematics import ElevationLinkage

        lk = ElevationLinkage(prof)
        lo, hi = (v * lk.units.bits_per_m for v in lk.operating_stroke_range_m)
        require_in_range(
            "--target", target, lo, hi, unit="BITS", context=f"operating range of {prof.name}"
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
def spectrum(
    file: Annotated[Path, typer.Argument(help="CSV log.")],
    column: Annotated[str, typer.Option("--column", help="Signal column.")],
    differentiate: Annotated[
        bool,
        typer.Option("--differentiate", help="Differentiate first: (x(k) - x(k-1)) / T."),
    ] = False,
    n_peaks: Annotated[int, typer.Option("--n-peaks", help="Most peaks reported.")] = 6,
    split_hz: Annotated[
        float | None,
        typer.Option("--split-hz", help="Low/high boundary [Hz] (auto: widest gap)."),
    ] = None,
    time_col: TimeColOpt = TIME_COL,
    time_scale: TimeScaleOpt = 1.0,
    plot: PlotOpt = None,
    mat: MatOpt = None,
    profile: ProfileOpt = None,
    json: JsonOpt = False,
) -> None:
    """Dominant low- and high-frequency components of a signal, for a low-pass cutoff."""
    get_profile(profile)
    log = _read(
        file,
        [column],
        json=json,
        time_col=time_col,
        time_scale=time_scale,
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

    figure = _emit(res, mat, plot, draw, json)
    if json:
        return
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
    _wrote(None, figure)
