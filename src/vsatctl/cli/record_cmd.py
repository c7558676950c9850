"""``vsatctl record``: the firmware's telemetry frames from a serial port to a CSV log."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .common import JsonOpt, ProfileOpt, check_out_path, emit_json, get_profile, stdout


def record(
    port: Annotated[str, typer.Option("--port", help="Serial device or pty of the firmware.")],
    out: Annotated[Path, typer.Option("--out", help="CSV log to write.")],
    baud: Annotated[int, typer.Option("--baud", help="Serial speed [baud], 8N1.")] = 38400,
    duration: Annotated[
        float, typer.Option("--duration", help="Firmware time to record [s].")
    ] = 10.0,
    profile: ProfileOpt = None,
    json: JsonOpt = False,
) -> None:
    """Record the firmware's telemetry (XT1) as the CSV `vsatctl identify` reads."""
    from ..firmware.params import firmware_loop
    from ..firmware.telemetry import record as run

    check_out_path(out, "--out")
    fl = firmware_loop(get_profile(profile))
    rec = run(port, out, baud=baud, duration_s=duration, rate_hz=fl.rate_hz)
    n = len(rec.columns["time_s"])
    d = {
        "out": str(out),
        "frames": n,
        "duration_s": rec.duration_s,
        "bad_frames": rec.bad_frames,
        "missed_frames": rec.gaps,
    }
    if json:
        emit_json(d)
        return
    stdout.print(
        f"{out}: {n} frames, {rec.duration_s:.2f} s at {fl.rate_hz} Hz "
        f"({rec.bad_frames} bad CRC, {rec.gaps} missed)"
    )
