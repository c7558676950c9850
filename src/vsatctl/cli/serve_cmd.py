"""`vsatctl serve`: the Hamlib-compatible positioner daemon (rotctld protocol, model 2 clients)."""

from __future__ import annotations

import asyncio
import ipaddress
import math
import signal
import sys
from pathlib import Path
from typing import Annotated

import typer

from ..errors import ConfigError
from . import loop_options as lo
from .common import ProfileOpt, check_host, check_out_path, get_profile

Opt = typer.Option


def is_loopback(host: str) -> bool:
    """True for localhost and loopback addresses (127.0.0.0/8, ::1)."""
    if host.lower() in ("localhost", "localhost.localdomain", "ip6-localhost"):
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def _say(text: str) -> None:
    print(f"vsatctl serve: {text}", file=sys.stderr, flush=True)


async def run_server(
    *,
    host: str,
    port: int,
    speed: float,
    profile_path: Path | None,
    log_path: Path | None,
    log_rate: float,
    max_clients: int | None,
    idle_timeout: float | None,
    command_timeout: float | None = None,
    base: str = "profile",
) -> int:
    from ..loop import resolve_loop
    from ..server import Positioner, PositionerServer, ServerConfig, Telemetry

    prof = get_profile(profile_path)
    positioner = Positioner(prof, loop=resolve_loop(prof, base))
    config = ServerConfig.from_profile(
        prof,
        host=host,
        port=port,
        max_clients=max_clients,
        idle_timeout_s=idle_timeout,
        command_timeout_s=command_timeout,
    )
    telemetry = Telemetry(log_path, positioner, log_rate) if log_path is not None else None
    server = PositionerServer(positioner, config, speed=speed, telemetry=telemetry, log=_say)
    try:
        await server.start()
    except OSError as err:
        if telemetry is not None:
            telemetry.close()
        raise ConfigError(
            f"cannot listen on {host}:{port}: {err.strerror or err}"
            + (" (another server on that port? try --port 0)" if port else "")
        ) from None
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        loop.add_signal_handler(sig, stop.set)
    lo, hi = positioner.min_el, positioner.max_el
    a = positioner.az_spec
    _say(
        f"listening on {server.listen_text} (rotctld protocol: rotctl -m 2 -r HOST:PORT, "
        f"Gpredict), speed x{speed:g}, profile {prof.name}, az {a.min_deg:g}..{a.max_deg:g} "
        f"el {lo:g}..{hi:g} deg; loop: {positioner.resolved_loop.label()}"
    )
    try:
        await stop.wait()
    finally:
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
            loop.remove_signal_handler(sig)
        await server.close()
        if telemetry is not None:
            telemetry.close()
    _say(
        f"stopped after {positioner.time_s:.2f} s of antenna time "
        f"({server.stats['connections']} connections)"
    )
    return 0


def serve(
    host: Annotated[
        str,
        Opt("--host", help="Address to listen on. Anything but loopback exposes the antenna."),
    ] = "127.0.0.1",
    port: Annotated[int, Opt("--port", help="TCP port (0: any free port).")] = 4533,
    speed: Annotated[
        float, Opt("--speed", help="Run K times faster than real time (tests, demos).")
    ] = 1.0,
    profile: ProfileOpt = None,
    base: lo.LoopBase = "profile",
    log: Annotated[
        Path | None, Opt("--log", help="Write JSON-lines telemetry to FILE.", metavar="FILE")
    ] = None,
    log_rate: Annotated[
        float | None,
        Opt(
            "--log-rate",
            help="Telemetry samples per second of antenna time (Hz, default 10); needs --log.",
        ),
    ] = None,
    max_clients: Annotated[
        int | None, Opt("--max-clients", help="Clients at once (default: profile, 32).")
    ] = None,
    idle_timeout: Annotated[
        float | None,
        Opt("--idle-timeout", help="Drop a client silent for this long, in seconds (default 300)."),
    ] = None,
    command_timeout: Annotated[
        float | None,
        Opt(
            "--command-timeout",
            help="Drop a client whose command is not complete this long after it began, in "
            "seconds (default 10).",
        ),
    ] = None,
) -> None:
    """Run the antenna as a Hamlib rotctld positioner (rotctl -m 2, Gpredict) in real time."""
    if not (math.isfinite(speed) and 0 < speed <= 1000):
        raise ConfigError(f"--speed must be within 0..1000 (exclusive of 0), got {speed:g}")
    if not 0 <= port <= 65535:
        raise ConfigError(f"--port must be within 0..65535, got {port}")
    if max_clients is not None and not 1 <= max_clients <= 1024:
        raise ConfigError(f"--max-clients must be within 1..1024, got {max_clients}")
    for flag, value, top in (
        ("--idle-timeout", idle_timeout, 86400.0),
        ("--command-timeout", command_timeout, 3600.0),
    ):
        if value is not None and not (math.isfinite(value) and 0 < value <= top):
            raise ConfigError(
                f"{flag} must be within 0..{top:g} s (exclusive of 0, as the profile's "
                f"[server] limit), got {value:g}"
            )
    if log_rate is not None and log is None:
        raise ConfigError("--log-rate needs --log FILE (there is no telemetry without it)")
    if log is not None:
        check_out_path(log, "--log")
    if not host.strip():
        raise ConfigError(
            "--host must not be empty: give 127.0.0.1 (this machine only), or 0.0.0.0 / :: to "
            "listen on every interface"
        )
    check_host("--host", host)
    if not is_loopback(host):
        _say(
            f"warning: listening on {host} exposes the antenna to the network: anyone who can "
            "connect can move it (the rotctld protocol has no authentication)"
        )
    code = asyncio.run(
        run_server(
            host=host,
            port=port,
            speed=speed,
            profile_path=profile,
            log_path=log,
            log_rate=10.0 if log_rate is None else log_rate,
            max_clients=max_clients,
            idle_timeout=idle_timeout,
            command_timeout=command_timeout,
            base=base,
        )
    )
    raise typer.Exit(code)
