"""``vsatctl experiment``: identification experiments on the controller through its serial
protocol (open-loop PWM steps, an impulse, P-control dead-zone stalls), logged from its
telemetry and identified; ``--write-profile`` writes the identified values."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace
from typing import Annotated

import typer

from .common import (
    ForceOpt,
    JsonOpt,
    ProfileOpt,
    emit_json,
    fmt,
    get_profile,
    option_group,
    parse_floats,
    stdout,
    write_profile_option,
)

app = typer.Typer(
    help="Identification experiments on the controller through its serial port.",
    no_args_is_help=True,
    rich_markup_mode=None,
    add_completion=False,
)

PortOpt = Annotated[str, typer.Option("--port", help="Serial device or pty of the firmware.")]
BaudOpt = Annotated[int, typer.Option("--baud", help="Serial speed [baud], 8N1.")]
OutDirOpt = Annotated[Path, typer.Option("--out-dir", help="Folder of the recorded CSV logs.")]
WriteOpt = Annotated[
    Path | None,
    typer.Option("--write-profile", help="Write a profile copy with the identified values."),
]
#: the options ending every experiment, handed to it as ``run`` (a namespace)
Run = SimpleNamespace


def _experiment(name: str):
    """Register the experiment command ``name`` ending in the options it receives as ``run``:
    --baud, --out-dir (default experiment-NAME), --write-profile, --force, --profile, --json."""
    run_options = option_group(
        "run",
        [
            ("baud", BaudOpt, 38400),
            ("out_dir", OutDirOpt, Path(f"experiment-{name}")),
            ("write_profile", WriteOpt, None),
            ("force", ForceOpt, False),
            ("profile", ProfileOpt, None),
            ("json", JsonOpt, False),
        ],
        pack=SimpleNamespace,
    )
    return lambda func: app.command(name)(run_options(func))


def _setup(run: Run):
    from ..errors import ConfigError
    from ..firmware.params import firmware_loop

    try:
        run.out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--out-dir {run.out_dir}: cannot create it ({exc.strerror})") from None
    prof = get_profile(run.profile)
    return prof, firmware_loop(prof)


def _finish(run: Run, kind, paths, values: dict, updates, note, lines) -> None:
    """--write-profile, then with --json ``values`` between the logs and the profile written,
    else the ``lines`` and the file written."""
    written = write_profile_option(run, updates, note)
    if run.json:
        logs = [str(p) for p in paths]
        emit_json({"kind": kind, "logs": logs, **values, "profile_written": written})
        return
    for line in lines:
        stdout.print(line)
    if written:
        stdout.print(f"wrote {written}")


def _openloop_report(run: Run, kind, paths, res, note) -> None:
    lines = (
        f"{kind}: {len(paths)} log(s) in {Path(paths[0]).parent}",
        f"actuator: c {fmt(res.c)} BITS/(bit s), a {fmt(res.a)} 1/s",
    )
    values = {"c": res.c, "a_per_s": res.a}
    _finish(run, kind, paths, values, res.profile_updates(), note, lines)


@_experiment("openloop")
def openloop(
    port: PortOpt,
    pwm: Annotated[
        str, typer.Option("--pwm", help="Step amplitudes [bits], comma-separated.")
    ] = "150,200",
    step_duration: Annotated[
        float, typer.Option("--step-duration", help="Longest step [s] (safe stop ends it).")
    ] = 3.0,
    raw_pwm: Annotated[
        bool,
        typer.Option(
            "--raw-pwm",
            help="Identify on the raw PWM (thesis Table 3-3) instead of the PWM beyond the "
            "profile's dead zone ([friction]).",
        ),
    ] = False,
    run: Run = None,
):
    """Open-loop PWM steps (safe stop before the limits), then identify openloop (c, a)."""
    from ..firmware.experiment import identify_openloop_logs, run_openloop
    from ..firmware.telemetry import SerialLink

    prof, fl = _setup(run)
    amps = parse_floats("--pwm", pwm, tuple(range(1, 9)))
    with SerialLink(port, run.baud) as link:
        paths = run_openloop(link, fl, amps, run.out_dir, step_s=step_duration)
    fr = prof.friction
    dz = None if raw_pwm else (fr.deadzone_up_bits, fr.deadzone_down_bits)
    res = identify_openloop_logs(paths, prof, deadzone=dz)
    note = (
        f"actuator identified by `vsatctl experiment openloop --pwm {pwm}` on {port}"
        f"{' (raw PWM)' if raw_pwm else ' (PWM beyond the dead zone)'}: "
        f"c {res.c:.5g}, a {res.a:.5g} 1/s"
    )
    _openloop_report(run, "openloop", paths, res, note)


@_experiment("impulse")
def impulse(
    port: PortOpt,
    pwm: Annotated[int, typer.Option("--pwm", help="Pulse amplitude [bits].")] = 200,
    width: Annotated[float, typer.Option("--width", help="Pulse width [s].")] = 0.5,
    run: Run = None,
):
    """One open-loop PWM pulse from rest; the actuator model fitted over the pulse."""
    from ..firmware.experiment import identify_openloop_logs, run_impulse
    from ..firmware.telemetry import SerialLink

    prof, fl = _setup(run)
    with SerialLink(port, run.baud) as link:
        paths = run_impulse(link, fl, pwm, width, run.out_dir)
    fr = prof.friction
    res = identify_openloop_logs(paths, prof, deadzone=(fr.deadzone_up_bits, fr.deadzone_down_bits))
    note = f"actuator identified by `vsatctl experiment impulse` on {port}: c {res.c:.5g}"
    _openloop_report(run, "impulse", paths, res, note)


@_experiment("deadzone")
def deadzone(
    port: PortOpt,
    kp: Annotated[float, typer.Option("--kp", help="P-control gain of the stall steps.")] = 0.5,
    step: Annotated[int, typer.Option("--step", help="Step size [BITS], up then down.")] = 400,
    hold: Annotated[float, typer.Option("--hold", help="Stall time [s] that ends a step.")] = 2.0,
    run: Run = None,
):
    """P-control steps up and down until they stall; the dead zone from the stalls."""
    from ..errors import ConfigError
    from ..firmware.experiment import identify_deadzone_logs, run_deadzone
    from ..firmware.telemetry import SerialLink

    if not (0.1 <= hold <= 30):
        raise ConfigError(f"--hold must be within 0.1..30 s, got {hold:g}")
    prof, fl = _setup(run)
    with SerialLink(port, run.baud) as link:
        paths = run_deadzone(link, fl, kp, step, run.out_dir, hold_s=hold)
    res = identify_deadzone_logs(paths, hold_s=min(1.0, hold / 2))
    updates = res.profile_updates()
    if run.write_profile is not None and not updates.get("friction"):
        raise ConfigError("--write-profile: no dead zone was identified")
    note = (
        f"dead zone identified by `vsatctl experiment deadzone --kp {kp:g}` on {port}: "
        f"up {res.up_bits:g}, down {res.down_bits:g} bits"
    )
    values = {"up_bits": res.up_bits, "down_bits": res.down_bits}
    line = f"dead zone: up {fmt(res.up_bits)} bits, down {fmt(res.down_bits)} bits"
    _finish(run, "deadzone", paths, values, updates, note, [line])
