"""The integer bounds of the firmware's fault handling (``vsat_faults.c``), each derived from
the profile with its basis, one definition for the C generator and the host fault suite.

Every bound is in counts (potentiometer BITS) or control periods; the C compares integers only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ConfigError
from ..kinematics import ElevationLinkage

#: fault codes: the C enum vsat_fault_code (vsat_faults.h) and the docs' table
CODES = {
    0: ("none", "no fault"),
    1: ("sensor", "reading at a rail or beyond the lock: open or shorted wiper"),
    2: ("rate", "the reading moved faster than the actuator can: spike, noise, bad contact"),
    3: ("stall", "driven hard and the reading does not move: stalled actuator, frozen reading"),
    4: ("following", "the position lags the trajectory beyond the bound: slipping coupling"),
    5: ("limit", "measured position past an operating limit by more than the overtravel"),
    6: ("command", "the commanded position left the operating range"),
    7: ("timeout", "open-loop drive (XP) not renewed in time"),
    8: ("watchdog", "the last reset was the watchdog's"),
    9: ("brown-out", "the last reset was a brown-out"),
}
CODE_OF = {name: code for code, (name, _) in CODES.items()}
#: the reset causes of MCUCSR (ATmega64 datasheet, "MCU Control and Status Register")
RESET_CAUSES = {0x01: "power-on", 0x02: "external", 0x04: "brown-out", 0x08: "watchdog",
                0x10: "jtag"}  # fmt: skip
#: SPEC 10: the real actuator reaches 450-500 BITS/s, faster than c u_max (380 BITS/s); the
#: thesis's correction gain 1.5 on the model's top speed bounds what the hardware can do
SPEED_MARGIN = 1.5
RAIL_COUNTS = 8  # ASSUMPTION: an open or shorted wiper reads within 8 counts of a rail
OVERTRAVEL_COUNTS = 5  # a reading this far past an operating limit is a fault
LOCK_MARGIN_COUNTS = 50  # the drive must never come within this of the mechanical lock
NOISE_SIGMAS = 6  # the reading's noise peak: 6 sigma of [sensor] noise_counts_sigma
STALL_WINDOW_S = 0.15  # driven hard this long with the reading inside the band: a stall
REST_SETTLE_S = 0.2  # on the target this long before the drive is parked at 0 ...
REST_SETTLE_WIDE_S = 10.0  # ... or within the noise peak this long (a noisy reading): the
# integral brings a stalled antenna onto the target within about 6 s (SPEC 10's PI)
SERVICE_KEY = 2626  # XS<key> enters the service mode (a stray line cannot be this)


@dataclass(frozen=True)
class FaultParams:
    rail: int  # readings <= rail or >= adc_max - rail: sensor fault
    lock_counts: int  # the mechanical lock; readings at or beyond it: sensor fault
    limit_lo: int  # measured position below / above these: limit fault
    limit_hi: int
    noise_peak: int  # counts
    rate_step: int  # |reading - last| above this in one period: rate fault
    u_hard: int  # |u| at least this is "driven hard"
    stall_band: int  # the reading's spread over the window that counts as not moving
    stall_periods: int
    following_max: int  # |desired - reading| above this (closed loop, trajectory): fault
    open_timeout_periods: int
    service_timeout_periods: int
    kp_max_x100: int  # XK bound
    wdt_ms: int  # the watchdog's timeout (WDTO_30MS)
    rest_in: int  # quiet at rest: parked within this of the target (filtered reading) ...
    rest_out: int  # ... and moving again beyond this
    rest_settle: int  # periods within half a count before the park ...
    rest_settle_wide: int  # ... or within rest_in
    source: dict


def fault_params(fl) -> FaultParams:
    """The bounds of a :class:`~vsatctl.firmware.params.FirmwareLoop`'s fault handling."""
    p = fl.profile
    lk = ElevationLinkage(p)
    rate = fl.rate_hz
    adc_max = 2**fl.adc_bits - 1
    lock = math.floor(lk.lock_stroke_m * lk.units.bits_per_m)
    noise = max(1, math.ceil(NOISE_SIGMAS * p.sensor.noise_counts_sigma))
    v_max = SPEED_MARGIN * p.actuator.model_gain_c * fl.u_max  # counts/s
    rate_step = math.ceil(v_max / rate) + 2 * noise + 1
    dz = max(p.friction.deadzone_up_bits, -p.friction.deadzone_down_bits)
    u_hard = math.ceil(dz + (fl.u_max - dz) / 2)
    band = 2 * noise + 2
    # the window: at least STALL_WINDOW_S, and long enough that the least travel at u_hard
    # from rest (c (u - dz) (t - (1 - e^-at)/a), the model's gain without the margin) clears
    # the band twice over
    c, a = p.actuator.model_gain_c, p.actuator.model_pole_a_per_s
    stall_n = math.ceil(STALL_WINDOW_S * rate - 1e-9)

    def travel(n: int) -> float:
        t = n / rate
        return c * (u_hard - dz) * (t - (1 - math.exp(-a * t)) / a)

    while travel(stall_n) < 2 * band and stall_n < rate:
        stall_n += 1
    t = stall_n / rate
    if travel(stall_n) < 2 * band or stall_n > 255:
        raise ConfigError(
            f"the stall check needs {2 * band} counts of travel in at most 1 s at u {u_hard}, "
            f"the actuator model gives {travel(stall_n):.1f}: a faster actuator or a quieter "
            "sensor"
        )
    lo, hi = fl.limit_lo - OVERTRAVEL_COUNTS, fl.limit_hi + OVERTRAVEL_COUNTS
    if hi >= lock - LOCK_MARGIN_COUNTS or lo <= RAIL_COUNTS:
        raise ConfigError(
            f"the operating range {fl.limit_lo}..{fl.limit_hi} counts leaves no room for the "
            f"limit check before the rails (8 counts) or the lock ({lock} - 50 counts)"
        )
    fw = p.firmware
    src = {
        "rail": f"{RAIL_COUNTS} counts of the rails 0 and {adc_max} (open or shorted wiper)",
        "lock": f"lock stroke {lk.lock_stroke_m:.4f} m x {lk.units.bits_per_m:.0f} counts/m",
        "limits": f"operating limits {fl.limit_lo}..{fl.limit_hi} counts +- {OVERTRAVEL_COUNTS}",
        "noise": f"{NOISE_SIGMAS} x noise_counts_sigma {p.sensor.noise_counts_sigma:g}",
        "rate": f"{SPEED_MARGIN:g} x c {c:g} x u_max {fl.u_max} = {v_max:.0f} counts/s "
                f"-> {math.ceil(v_max / rate)} a period + 2 x noise + 1",
        "u_hard": f"dead zone {dz:g} + half of the rest to u_max {fl.u_max}",
        "stall": f"{stall_n} periods ({t:g} s) within {band} counts at |u| >= {u_hard}: the "
                 f"model moves {travel(stall_n):.1f} counts",
        "following": f"following_error_max_bits = {fw.following_error_max_bits:g}",
        "open_timeout": f"open_loop_timeout_s = {fw.open_loop_timeout_s:g}",
        "service_timeout": f"service_timeout_s = {fw.service_timeout_s:g}",
        "kp_max": f"u_max {fl.u_max} / 2 counts of error",
        "rest": f"parked within half a count for {REST_SETTLE_S:g} s or the noise peak {noise} "
                f"counts for {REST_SETTLE_WIDE_S:g} s, moving again beyond twice it, "
                f"{2 * noise} counts (the mean of 8 readings)",
    }  # fmt: skip
    return FaultParams(
        rail=RAIL_COUNTS,
        lock_counts=lock,
        limit_lo=lo,
        limit_hi=hi,
        noise_peak=noise,
        rate_step=rate_step,
        u_hard=u_hard,
        stall_band=band,
        stall_periods=stall_n,
        following_max=math.ceil(fw.following_error_max_bits),
        open_timeout_periods=math.ceil(fw.open_loop_timeout_s * rate),
        service_timeout_periods=math.ceil(fw.service_timeout_s * rate),
        kp_max_x100=100 * fl.u_max // 2,
        wdt_ms=30,
        rest_in=noise,
        rest_out=2 * noise,
        rest_settle=min(255, math.ceil(REST_SETTLE_S * rate - 1e-9)),
        rest_settle_wide=min(65535, math.ceil(REST_SETTLE_WIDE_S * rate - 1e-9)),
        source=src,
    )


def fault_substitutions(fl) -> dict:
    """The vsat_config.h fields of the fault handling."""
    f = fault_params(fl)
    if f.open_timeout_periods > 65535 or f.service_timeout_periods > 65535:
        raise ConfigError(
            f"open_loop_timeout_s and service_timeout_s must be below {65535 / fl.rate_hz:g} s"
        )
    d = {f"fault_{k}": v for k, v in vars(f).items() if k != "source"}
    d |= {f"fault_src_{k}": v for k, v in f.source.items()}
    d["service_key"] = SERVICE_KEY
    return d
