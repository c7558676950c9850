"""Shared fixture of the wire tests: the emulated controller served on a pty in a thread."""

from __future__ import annotations

import os
import threading
from contextlib import contextmanager

from vsatctl.firmware.emulator import Emulator, open_pty, serve_pty
from vsatctl.plant.effects import HardwareEffects


@contextmanager
def served(profile, out_dir, *, speed=1000.0, correction=1.0):
    """``vsatctl firmware run --pty`` in-process: yields (pty path, emulator)."""
    emu = Emulator(profile, out_dir=out_dir, effects=HardwareEffects(correction=correction))
    # one period before serving: the plant's compiled step is loaded (or, on a cold numba
    # cache, compiled for several seconds) before a client starts its wall-clock timeouts
    emu.step(1)
    master, slave, path = open_pty()
    stop = threading.Event()
    th = threading.Thread(target=serve_pty, args=(emu, master), kwargs={"speed": speed,
                          "should_stop": stop.is_set})  # fmt: skip
    th.start()
    try:
        yield path, emu
    finally:
        stop.set()
        th.join()
        emu.close()
        os.close(master)
        os.close(slave)
