"""The firmware's serial port: its constants (baud, buffers, open-loop safe stop, azimuth
model) and the telemetry frame, one definition for the C generator and the host tools.

Telemetry frame (27 bytes, once per control period while ``XT1`` is on)::

    0xA5 0x5A | period u16 | target i16 | desired_q i32 | counts u16 | error_q i32 |
    acc_q i32 | u_calc i16 | u_applied i16 | flags u8 | CRC-16/XMODEM of the fields (BE)

Fields little-endian; q = 1/rate^2 of a count (the firmware's trajectory resolution).
At 100 Hz a frame uses 27 000 of the 38 400 baud.
"""

from __future__ import annotations

import binascii
import math
import struct
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError

BAUD = 38_400  # 8N1; Hamlib: rotctl -m 202 -s 38400 on a real line (any speed on a pty)
LINE_MAX = 40  # longest command line; longer lines are dropped whole
RX_RING = 64
TX_RING = 128
SYNC = b"\xa5\x5a"
FIELDS = struct.Struct("<HhiHiihhB")  # the order of vsat_telemetry_t, 23 bytes
FIELD_NAMES = (
    "period",
    "target",
    "desired_q",
    "counts",
    "error_q",
    "acc_q",
    "u_calc",
    "u_applied",
    "flags",
)
FRAME_BYTES = len(SYNC) + FIELDS.size + 2
FLAGS = {
    "closed": 0x01,
    "open": 0x02,
    "stalled": 0x04,
    "safe_stop": 0x08,
    "refused": 0x10,
    "p_control": 0x20,
    "rx_error": 0x40,
}


def ubrr(clock_hz: int, baud: int) -> tuple[int, int, float]:
    """USART0 divider (UBRR, U2X) nearest to ``baud``; its relative error."""
    best = None
    for u2x in (0, 1):
        div = 8 if u2x else 16
        n = round(clock_hz / (div * baud)) - 1
        if 0 <= n <= 4095:
            err = clock_hz / (div * (n + 1)) / baud - 1
            if best is None or abs(err) < abs(best[2]) - 1e-12:
                best = (n, u2x, err)
    if best is None or abs(best[2]) > 0.02:
        raise ConfigError(f"no USART0 divider gives {baud} baud within 2 % from {clock_hz} Hz")
    return best


@dataclass(frozen=True)
class WireParams:
    baud: int
    ubrr: int
    u2x: int
    baud_error: float
    open_loop_lo: int  # open-loop PWM stops at these counts (safe stop before the limits)
    open_loop_hi: int
    open_loop_margin: int
    az_min_mdeg: int
    az_max_mdeg: int
    az_park_mdeg: int
    az_step_mdeg: int  # per control period


def wire_params(fl, baud: int = BAUD) -> WireParams:
    """The serial constants of a :class:`~vsatctl.firmware.params.FirmwareLoop`."""
    p = fl.profile
    n, u2x, err = ubrr(fl.clock_hz, baud)
    if FRAME_BYTES * 10 * fl.rate_hz > baud:
        raise ConfigError(
            f"telemetry at {fl.rate_hz} Hz needs {FRAME_BYTES * 10 * fl.rate_hz} baud, "
            f"the port runs {baud}"
        )
    # open-loop stop: full-PWM speed c u_max for one period of reaction plus the coast of
    # the actuator's pole (v / a), doubled
    v = p.actuator.model_gain_c * fl.u_max
    margin = math.ceil(2 * v * (fl.period_s + 1 / p.actuator.model_pole_a_per_s)) + 1
    lo, hi = fl.limit_lo + margin, fl.limit_hi - margin
    if lo >= hi:
        raise ConfigError("the operating range is shorter than the open-loop safe-stop margins")
    az = p.azimuth
    step = round(az.max_rate_deg_s * 1000 / fl.rate_hz)
    park = min(max(p.park.azimuth_deg, az.min_deg), az.max_deg)
    return WireParams(
        baud=baud,
        ubrr=n,
        u2x=u2x,
        baud_error=err,
        open_loop_lo=lo,
        open_loop_hi=hi,
        open_loop_margin=margin,
        az_min_mdeg=round(az.min_deg * 1000),
        az_max_mdeg=round(az.max_deg * 1000),
        az_park_mdeg=round(park * 1000),
        az_step_mdeg=max(step, 1),
    )


def encode_frame(fields: dict) -> bytes:
    """A telemetry frame (the test oracle of the C encoder)."""
    body = FIELDS.pack(*(int(fields[k]) for k in FIELD_NAMES))
    return SYNC + body + binascii.crc_hqx(body, 0).to_bytes(2, "big")


class FrameDecoder:
    """Telemetry frames out of a byte stream that may also carry text replies: scans for the
    sync, checks the CRC, resynchronises after a bad frame."""

    def __init__(self):
        self.buf = bytearray()
        self.bad_crc = 0
        self.max_buffer = 4 * FRAME_BYTES  # bounded: bytes before a sync are dropped

    def feed(self, data: bytes) -> list[tuple]:
        self.buf += data
        out = []
        while True:
            i = self.buf.find(SYNC)
            if i < 0:
                del self.buf[: max(0, len(self.buf) - 1)]
                return out
            if i:
                del self.buf[:i]
            if len(self.buf) < FRAME_BYTES:
                return out
            body = bytes(self.buf[2 : 2 + FIELDS.size])
            crc = int.from_bytes(self.buf[2 + FIELDS.size : FRAME_BYTES], "big")
            if binascii.crc_hqx(body, 0) == crc:
                out.append(FIELDS.unpack(body))
                del self.buf[:FRAME_BYTES]
            else:
                self.bad_crc += 1
                del self.buf[:1]


def unwrap_periods(period: np.ndarray) -> np.ndarray:
    """The firmware's 16-bit period counter made monotonic."""
    p = np.asarray(period, dtype=np.int64)
    d = np.diff(p) % 65536
    return np.concatenate([[0], np.cumsum(d)]) + (p[0] if len(p) else 0)
