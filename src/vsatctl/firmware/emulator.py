"""``vsatctl firmware run``: the firmware on simavr with the plant, in real time or K x
faster, its USART0 bridged to a pseudo-terminal (or driven from Python).

The emulated controller is the ``firmware pil`` setup (the AVR build on simavr's atmega128
core, the plant through :func:`~vsatctl.firmware.pil.plant_period`) left running: each
control period the plant's position enters through the emulated SPI ADC, the firmware's
PWM drives the plant, and the USART bytes flow both ways, paced by the emulated baud rate.
"""

from __future__ import annotations

import errno
import os
import select
import signal
import tempfile
import time
import tty
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from ..profile import Profile
from .build import BuildResult, build
from .params import FirmwareLoop, firmware_loop
from .pil import EmulatedController, pil_scenario, plant_loop, plant_period

MAX_SPEED = 1000.0


@dataclass
class RunStats:
    periods: int = 0
    wall_s: float = 0.0
    isr_cycles_max: int = 0
    isr_cycles: list = field(default_factory=list)  # per period, when recording
    isr_entries: list = field(default_factory=list)  # MCU cycle of each entry, when recording
    bytes_in: int = 0
    bytes_out: int = 0
    out_dropped: int = 0

    def emulated_s(self, period_s: float) -> float:
        return self.periods * period_s


class Emulator:
    """The built firmware on simavr, closed over the plant, started at ``start_bits`` (the
    profile's park elevation by default).  The plant is the PIL's (the [loop]'s plant and
    hardware effects) unless ``effects`` are given."""

    def __init__(
        self,
        profile: Profile,
        *,
        start_bits: float | None = None,
        out_dir: str | Path | None = None,
        profile_source: str = "built-in",
        record_cycles: bool = False,
        effects=None,
    ):
        from ..kinematics import ElevationLinkage

        self.fl: FirmwareLoop = firmware_loop(profile)
        lk = ElevationLinkage(profile)
        if start_bits is None:
            start_bits = float(lk.bits_from_elevation(profile.park.elevation_deg, quantize=True))
        if not self.fl.limit_lo <= start_bits <= self.fl.limit_hi:
            raise ConfigError(
                f"start position must be within {self.fl.limit_lo}..{self.fl.limit_hi} "
                f"counts, got {start_bits:g}"
            )
        out = Path(out_dir) if out_dir is not None else Path(tempfile.mkdtemp(prefix="vsat-fw-"))
        self.build: BuildResult = build(self.fl, out, profile_source=profile_source)
        self.mcu = EmulatedController(self.build.elf, self.fl)
        sc = pil_scenario(self.fl, start_bits, start_bits, 1.0, stall=False, effects=effects)
        self.loop = plant_loop(profile, sc)
        self.counts = int(self.loop.position_bits)
        self.stats = RunStats()
        self.record_cycles = record_cycles
        self.u_bits = 0

    @property
    def period_s(self) -> float:
        return self.fl.period_s

    def step(self, n: int = 1) -> bytes:
        """Run ``n`` control periods; returns what the firmware sent meanwhile."""
        out = bytearray()
        for _ in range(n):
            u, cyc = self.mcu.period(self.counts)
            self.u_bits = u
            self.counts = int(plant_period(self.loop, u))
            self.stats.periods += 1
            self.stats.isr_cycles_max = max(self.stats.isr_cycles_max, cyc)
            if self.record_cycles:
                self.stats.isr_cycles.append(cyc)
                self.stats.isr_entries.append(self.mcu.isr_entry_cycle)
            out += self.mcu.uart_read()
        self.stats.bytes_out += len(out)
        return bytes(out)

    def send(self, data: bytes) -> int:
        n = self.mcu.uart_write(data)
        self.stats.bytes_in += n
        return n

    def run_for(self, seconds: float) -> bytes:
        return self.step(max(1, round(seconds / self.period_s)))

    def close(self) -> None:
        self.mcu.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def open_pty() -> tuple[int, int, str]:
    """A raw pseudo-terminal: (master fd, slave fd, slave path)."""
    master, slave = os.openpty()
    tty.setraw(slave)
    os.set_blocking(master, False)
    return master, slave, os.ttyname(slave)


def serve_pty(
    emu: Emulator,
    master: int,
    *,
    speed: float = 1.0,
    duration_s: float | None = None,
    should_stop=lambda: False,
) -> RunStats:
    """Bridge the emulated USART0 to the pty ``master`` until ``duration_s`` of emulated time,
    or ``should_stop()``; paced at ``speed`` x real time."""
    if not (np.isfinite(speed) and 0 < speed <= MAX_SPEED):
        raise ConfigError(f"--speed must be within 0..{MAX_SPEED:g} (x real time), got {speed}")
    T = emu.period_s
    wall_T = T / speed
    end = None if duration_s is None else max(1, round(duration_s / T))
    pending = b""
    backlog_out = b""
    t0 = time.monotonic()
    k = 0
    while not should_stop() and (end is None or k < end):
        # input: whatever the client wrote (bounded by the ring; the rest waits)
        if len(pending) < 4096:
            try:
                pending += os.read(master, 4096)
            except BlockingIOError:
                pass
            except OSError as exc:
                if exc.errno != errno.EIO:
                    raise
        if pending:
            n = emu.send(pending)
            pending = pending[n:]
        backlog_out += emu.step(1)
        k += 1
        if backlog_out:
            try:
                w = os.write(master, backlog_out)
                backlog_out = backlog_out[w:]
            except BlockingIOError:
                pass
            if len(backlog_out) > 65536:  # nobody reads: keep the newest, bounded
                emu.stats.out_dropped += len(backlog_out) - 65536
                backlog_out = backlog_out[-65536:]
        wait = t0 + k * wall_T - time.monotonic()
        if wait > 0:
            select.select([master], [], [], wait)
    emu.stats.wall_s = time.monotonic() - t0
    return emu.stats


class StopFlag:
    """SIGINT / SIGTERM set it; the loop ends at the next period."""

    def __init__(self):
        self.stop = False
        self._old = {}

    def __enter__(self):
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._old[sig] = signal.signal(sig, self._set)
        return self

    def _set(self, signum, frame):
        self.stop = True

    def __call__(self) -> bool:
        return self.stop

    def __exit__(self, *exc):
        for sig, h in self._old.items():
            signal.signal(sig, h)
