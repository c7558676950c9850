"""``vsatctl firmware``: generate, build, SIL and PIL of the ATmega64 controller."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated

import typer

from . import common as cm

app = typer.Typer(
    help="The ATmega64 controller in C: generate, build, prove it bit-exact (SIL, PIL).",
    no_args_is_help=True,
    rich_markup_mode=None,
    add_completion=False,
)

OutOpt = Annotated[
    Path, typer.Option("--out", help="Folder of the generated sources and the build.")
]
DEFAULT_OUT = Path("vsat-firmware")


def _loop(profile_path: Path | None):
    from ..firmware.params import firmware_loop

    return firmware_loop(cm.get_profile(profile_path)), str(profile_path or "built-in")


@app.command("generate")
def generate_cmd(
    profile: cm.ProfileOpt = None, out: OutOpt = DEFAULT_OUT, json: cm.JsonOpt = False
):
    """Write the C99 sources, the constants header and the Makefile of the profile's loop."""
    from ..firmware.generate import generate

    fl, src = _loop(profile)
    tree = generate(fl, out, profile_source=src)
    if json:
        cm.emit_json(tree.to_dict())
        return
    cm.stdout.print(f"{fl.controller.label()} for the ATmega64, {len(tree.files)} files in {out}:")
    cm.stdout.print("  " + " ".join(tree.files))
    cm.stdout.print(f"build: make -C {out}   (or: vsatctl firmware build --out {out})")


@app.command("build")
def build_cmd(profile: cm.ProfileOpt = None, out: OutOpt = DEFAULT_OUT, json: cm.JsonOpt = False):
    """Build with avr-gcc -mmcu=atmega64 -Os; flash and RAM against the profile's budgets."""
    from ..firmware.build import build, check_budgets

    fl, src = _loop(profile)
    res = build(fl, out, profile_source=src, check_budget=False)
    if json:
        cm.emit_json(res.to_dict())
    else:
        cm.stdout.print(f"{res.elf} (avr-gcc -mmcu=atmega64 -Os, {res.warnings} warnings)")
        cm.stdout.print(
            f"flash {res.flash_bytes} B = {res.flash_pct:.1f} % of 64 KiB "
            f"(budget {res.flash_budget_bytes} B)"
        )
        cm.stdout.print(
            f"RAM   {res.ram_bytes} B = {res.ram_pct:.1f} % of 4 KiB "
            f"(budget {res.ram_budget_bytes} B, static data without the stack)"
        )
    check_budgets(res)


@app.command("sil")
def sil_cmd(
    profile: cm.ProfileOpt = None,
    n: Annotated[
        int, typer.Option("--n", help="Vectors per controller kind.", min=1, max=2_000_000)
    ] = 100_000,
    seed: Annotated[int, typer.Option("--seed", help="Random seed.")] = 1,
    json: cm.JsonOpt = False,
):
    """Control core on the host C compiler against the Python fixed-point blocks (exit 1 on
    any mismatch, naming the first)."""
    from ..firmware.sil import run_sil

    res = run_sil(cm.get_profile(profile), n=n, seed=seed)
    if json:
        cm.emit_json(res.to_dict())
    else:
        cm.stdout.print(res.summary())
    if res.mismatches:
        cm.stderr.print(
            f"SIL failed: {res.mismatches} of {res.vectors} vectors differ; first: "
            f"{res.first_mismatch}"
        )
        raise typer.Exit(1)


@app.command("pil")
def pil_cmd(
    start: Annotated[
        float, typer.Option("--from", "--from-bits", help="Start position [BITS].")
    ] = 1000.0,
    target: Annotated[
        float, typer.Option("--to", "--to-bits", help="Target position [BITS].")
    ] = 4000.0,
    duration: Annotated[
        float, typer.Option("--duration", help="Simulated time [s].", min=0.01, max=600)
    ] = 15.0,
    profile: cm.ProfileOpt = None,
    out: OutOpt = DEFAULT_OUT,
    json: cm.JsonOpt = False,
    plot: cm.PlotOpt = None,
    csv: Annotated[Path | None, typer.Option("--csv", help="Write the time series.")] = None,
):
    """The AVR build on simavr in closed loop with the plant, against simulate --fixed-point."""
    from ..firmware.pil import run_pil

    if csv is not None:
        cm.check_out_path(csv, "--csv")
    prof = cm.get_profile(profile)
    res = run_pil(
        prof,
        start,
        target,
        duration_s=duration,
        out_dir=out,
        profile_source=str(profile or "built-in"),
    )
    if csv is not None:
        res.write_csv(csv)
    if plot is not None:
        from ..firmware.pil_plot import plot_pil

        plot_pil(res, plot)
    if json:
        cm.emit_json(res.to_dict())
    else:
        cm.stdout.print(res.summary())
    res.check_budget()


@app.command("faults")
def faults_cmd(
    only: Annotated[
        str | None,
        typer.Option("--only", help="Comma-separated faults to inject (default: every one)."),
    ] = None,
    rest: Annotated[
        float, typer.Option("--rest", help="Time at rest with +-3 counts of noise [s].")
    ] = 60.0,
    start: Annotated[int, typer.Option("--from", help="Start of the move [BITS].")] = 2000,
    target: Annotated[int, typer.Option("--to", help="Target of the move [BITS].")] = 3000,
    fault_free: Annotated[
        bool,
        typer.Option(
            "--fault-free/--no-fault-free",
            help="Also the fault-free moves (noise, load, wind) that must not trip.",
        ),
    ] = True,
    profile: cm.ProfileOpt = None,
    out: OutOpt = DEFAULT_OUT,
    json: cm.JsonOpt = False,
):
    """Fault injection on the emulated controller: each fault at several points of a move."""
    from ..firmware.faults import run_faults

    kinds = None if only is None else [k.strip() for k in only.split(",") if k.strip()]
    prof = cm.get_profile(profile)
    with cm.progress_bar(json) as update:
        rep = run_faults(prof, out, kinds=kinds, rest_s=rest, start=start, target=target,
                         profile_source=str(profile or "built-in"), progress=update,
                         fault_free=fault_free)  # fmt: skip
    if json:
        cm.emit_json(rep.to_dict())
    else:
        _print_faults(rep)
    if not rep.passed:
        raise typer.Exit(1)


def _print_faults(rep) -> None:
    from rich.table import Table

    t = Table(title="injected faults (times in ms; positions in counts)", header_style="bold")
    for h in ("fault", "at s", "detect", "drive 0", "excursion", "past limit", "lock margin",
              "code", "passed"):  # fmt: skip
        t.add_column(h)
    for row in rep.table():
        t.add_row(*row)
    cm.stdout.print(t)
    for r in rep.faults:
        if r.notes:
            cm.stdout.print(f"{r.fault} at {r.at_s:.2f} s: {'; '.join(r.notes)}")
    d = rep.to_dict()
    cm.stdout.print(
        f"fault-free moves: {rep.no_fault_moves}, false trips: {rep.false_trips}; "
        f"control ISR max {rep.isr_cycles_max} cycles ({d['cpu_load_pct']} %)"
    )
    if rep.rest:
        r = rep.rest
        cm.stdout.print(f"at rest {r['seconds']:g} s, +-{r['noise_counts']} counts of noise: "
                        f"drive on {r['drive_nonzero_periods']} periods, {r['reversals']} "
                        f"reversals, max |u| {r['max_abs_u_bits']} bits")  # fmt: skip
    cm.stdout.print("passed" if rep.passed else "FAILED")


@app.command("run")
def run_cmd(
    pty: Annotated[
        bool, typer.Option("--pty", help="Bridge USART0 to a pseudo-terminal (its path printed).")
    ] = False,
    speed: Annotated[
        float, typer.Option("--speed", help="Emulated time per wall time (1 = real time).")
    ] = 1.0,
    duration: Annotated[
        float | None,
        typer.Option("--duration", help="Stop after this emulated time [s] (default: SIGINT)."),
    ] = None,
    correction: Annotated[
        float,
        typer.Option(
            "--correction",
            help="Feed-forward correction gain of the emulated plant (1: the profile's "
            "identified actuator model; 1.5: the thesis's corrected plant, as firmware pil).",
        ),
    ] = 1.0,
    profile: cm.ProfileOpt = None,
    out: OutOpt = DEFAULT_OUT,
):
    """The firmware on simavr with the plant; EasyComm II (Hamlib model 202) on a pty."""
    import sys

    from ..errors import ConfigError
    from ..firmware.emulator import MAX_SPEED, Emulator, StopFlag, open_pty, serve_pty
    from ..firmware.pil import EMULATED_MCU
    from ..firmware.wire import BAUD

    if not pty:
        raise ConfigError("firmware run needs --pty: it bridges the firmware's USART0 to one")
    if not (0 < speed <= MAX_SPEED):
        raise ConfigError(f"--speed must be within 0..{MAX_SPEED:g} (x real time), got {speed:g}")
    if duration is not None and not (0 < duration <= 1e6):
        raise ConfigError(f"--duration must be within 0..1e6 s, got {duration:g}")
    if not (0 < correction <= 10):
        raise ConfigError(f"--correction must be within 0..10, got {correction:g}")
    from ..plant.effects import HardwareEffects

    emu = Emulator(
        cm.get_profile(profile),
        out_dir=out,
        profile_source=str(profile or "built-in"),
        effects=HardwareEffects(correction=correction),
    )
    master, slave, path = open_pty()
    try:
        sys.stdout.write(path + "\n")
        sys.stdout.write(
            f"firmware {emu.build.elf} on {EMULATED_MCU}; USART0 {BAUD} baud 8N1 on {path} "
            f"at {speed:g}x real time, plant correction {correction:g}. "
            f"Try: rotctl -m 202 -r {path} p   (Ctrl-C stops)\n"
        )
        sys.stdout.flush()
        with StopFlag() as stop:
            stats = serve_pty(emu, master, speed=speed, duration_s=duration, should_stop=stop)
    finally:
        emu.close()
        os.close(master)
        os.close(slave)
    t = stats.emulated_s(emu.period_s)
    sys.stdout.write(
        f"stopped after {t:.2f} s emulated in {stats.wall_s:.2f} s "
        f"({t / max(stats.wall_s, 1e-9):.1f}x real time), {stats.bytes_in} bytes in, "
        f"{stats.bytes_out} out, control ISR max {stats.isr_cycles_max} cycles\n"
    )
