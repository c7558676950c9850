"""The host side of the firmware's serial port: a link (pyserial) that sends protocol lines
and collects telemetry frames, and ``vsatctl record``: the frames as the CSV log that
``vsatctl identify`` reads (``time_s``, ``position_bits``, ``u_bits``, ``target_bits``,
``error_bits`` ...)."""

from __future__ import annotations

import csv
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ConfigError, DataError, VsatctlError
from ..fileio import atomic_output
from .faults_params import SERVICE_KEY
from .wire import BAUD, FIELD_NAMES, FLAGS, FrameDecoder, unwrap_periods

#: CSV columns of a recorded log, in order (units in the names; flags as an integer)
COLUMNS = (
    "time_s",
    "period",
    "target_bits",
    "desired_bits",
    "position_bits",
    "error_bits",
    "acc_error_bits",
    "u_calc_bits",
    "u_bits",
    "flags",
)
NO_DATA_S = 3.0  # wall time without any frame before a recording gives up
RENEW_S = 30.0  # firmware time between renewals of the service mode (XT1) while recording


class LinkError(VsatctlError):
    """The serial port cannot be opened, or the firmware sends no telemetry."""


class SerialLink:
    """The firmware's command port through pyserial (a device or a pty path)."""

    def __init__(self, port: str, baud: int = BAUD):
        import serial

        if not (isinstance(baud, int) and 300 <= baud <= 4_000_000):
            raise ConfigError(f"--baud must be within 300..4000000, got {baud!r}")
        try:
            self.ser = serial.Serial(port, baud, timeout=0.02)
        except (serial.SerialException, OSError) as exc:
            raise LinkError(f"--port {port}: cannot open it ({exc})") from None
        self.port = port
        self.decoder = FrameDecoder()
        self.frames: list[tuple] = []

    def send(self, line: str) -> None:
        self.ser.write(line.encode("ascii") + b"\n")
        self.ser.flush()

    def poll(self) -> list[tuple]:
        """Read what is waiting; returns (and keeps) the new frames."""
        data = self.ser.read(max(1, self.ser.in_waiting))
        new = self.decoder.feed(data) if data else []
        self.frames.extend(new)
        return new

    def telemetry(self, on: bool) -> None:
        """Telemetry on (entering the firmware's service mode first) or off."""
        if on:
            self.send(f"XS{SERVICE_KEY}")
        self.send("XT1" if on else "XT0")

    def close(self) -> None:
        try:
            self.telemetry(False)
            self.send("XS0")  # leave the service mode: nothing it set outlives the session
        finally:
            self.ser.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


@dataclass
class Recording:
    """Telemetry frames turned into the log's columns."""

    columns: dict[str, np.ndarray]
    bad_frames: int
    gaps: int  # frames the host missed (period counter jumps)

    @property
    def duration_s(self) -> float:
        t = self.columns["time_s"]
        return float(t[-1] - t[0]) if len(t) else 0.0

    def write_csv(self, path: Path) -> None:
        with atomic_output(path, newline="") as f:
            w = csv.writer(f)
            w.writerow(COLUMNS)
            cols = [self.columns[c] for c in COLUMNS]
            for row in zip(*cols, strict=True):
                w.writerow([f"{row[0]:.4f}", *(f"{v:.10g}" for v in row[1:])])

    def flag(self, name: str) -> np.ndarray:
        return (self.columns["flags"].astype(int) & FLAGS[name]) != 0


def frames_to_recording(frames: list[tuple], rate_hz: int, bad_frames: int = 0) -> Recording:
    """Columns of the frames (``rate_hz``: the firmware's control rate, q = 1/rate^2)."""
    if not frames:
        raise DataError("no telemetry frames")
    a = np.asarray(frames, dtype=np.int64)
    f = {name: a[:, i] for i, name in enumerate(FIELD_NAMES)}
    period = unwrap_periods(f["period"])
    q = float(rate_hz * rate_hz)
    cols = {
        "time_s": (period - period[0]) / rate_hz,
        "period": period,
        "target_bits": f["target"].astype(float),
        "desired_bits": f["desired_q"] / q,
        "position_bits": f["counts"].astype(float),
        "error_bits": f["error_q"] / q,
        "acc_error_bits": f["acc_q"] / q,
        "u_calc_bits": f["u_calc"].astype(float),
        "u_bits": f["u_applied"].astype(float),
        "flags": f["flags"],
    }
    gaps = int(np.sum(np.diff(period) - 1)) if len(period) > 1 else 0
    return Recording(cols, bad_frames, gaps)


def collect(
    link: SerialLink, duration_s: float, rate_hz: int, *, until=None, into: list | None = None
) -> list[tuple]:
    """Frames of ``duration_s`` of firmware time (its period counter), or until ``until(frame)``
    is true; raises :class:`LinkError` when no frame arrives for :data:`NO_DATA_S`.  The
    frames are appended to ``into`` (a new list by default) as they arrive, so a caller
    interrupted part way still has them."""
    n_want = max(1, round(duration_s * rate_hz)) + 1
    got: list[tuple] = [] if into is None else into
    last = time.monotonic()
    first_period = None
    renew = max(1, round(RENEW_S * rate_hz))
    while True:
        new = link.poll()
        if new:
            last = time.monotonic()
            if len(got) // renew != (len(got) + len(new)) // renew:
                link.send("XT1")  # renews the service mode before its timeout
            for fr in new:
                if first_period is None:
                    first_period = fr[0]
                got.append(fr)
                span = (fr[0] - first_period) % 65536 + 1
                if span >= n_want or (until is not None and until(fr)):
                    return got
        elif time.monotonic() - last > NO_DATA_S:
            raise LinkError(
                f"--port {link.port}: no telemetry for {NO_DATA_S:g} s (is the vsatctl "
                "firmware running on it, at this --baud?)"
            )


def record(
    port: str, out: Path, *, baud: int = BAUD, duration_s: float = 10.0, rate_hz: int = 100
) -> Recording:
    """``vsatctl record``: telemetry on, ``duration_s`` of frames, telemetry off, the CSV.

    Interrupted (Ctrl-C, SIGTERM, SIGHUP: a ``KeyboardInterrupt``), the frames recorded so far
    are written (atomically) before the interrupt goes on, its ``note`` naming them."""
    if not (np.isfinite(duration_s) and 0 < duration_s <= 3600):
        raise ConfigError(f"--duration must be within 0..3600 s, got {duration_s:g}")
    frames: list[tuple] = []
    bad = 0
    try:
        with SerialLink(port, baud) as link:
            link.telemetry(True)
            try:
                collect(link, duration_s, rate_hz, into=frames)
            finally:
                bad = link.decoder.bad_crc
    except KeyboardInterrupt as err:
        if frames:
            part = frames_to_recording(frames, rate_hz, bad)
            part.write_csv(out)
            err.note = f"kept {len(frames)} frames ({part.duration_s:.2f} s) in {out}"
        else:
            err.note = f"no frame recorded, {out} not written"
        raise
    rec = frames_to_recording(frames, rate_hz, bad)
    rec.write_csv(out)
    return rec
