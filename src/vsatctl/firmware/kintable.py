"""The elevation kinematics of the firmware: two interpolation tables generated from the
profile's linkage, so that the MCU converts degrees <-> counts in integer arithmetic.

* forward (command): elevation in millidegrees -> counts x 2^FRAC, a table every
  ``el_step_mdeg`` over the operating range, linear interpolation rounded half up;
* inverse (report): counts -> elevation in millidegrees, a table every 2^``shift`` counts
  over the sensor range (clamped to the mechanical stroke range), linear interpolation.
  Its accuracy is stated over the operating range; near the lock, beyond it, the linkage
  turns fast per count and the report is coarser.

The step of each table is the largest one whose interpolation error, checked here on a
dense grid against :class:`~vsatctl.kinematics.ElevationLinkage`, stays within
``TARGET_DEG``; ``accuracy_deg`` reports the measured figures.  :func:`counts_x_from_el`
and :func:`el_from_counts` are the test oracle of the C (same integers, same rounding).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..kinematics import ElevationLinkage

FRAC = 8  # counts are tabulated x 2^FRAC
TARGET_DEG = 0.004  # interpolation budget of each table (the stated accuracy is 0.01 deg)
EL_STEPS_MDEG = (4000, 2000, 1000, 500, 250, 125, 100, 50)
SHIFTS = (7, 6, 5, 4, 3, 2)


@dataclass(frozen=True)
class KinTables:
    el_min_mdeg: int  # operating range, millidegrees (targets outside are refused)
    el_max_mdeg: int
    el_step_mdeg: int
    counts_x: tuple[int, ...]  # counts x 2^FRAC at el_min + i step
    shift: int
    el_mdeg: tuple[int, ...]  # elevation at counts i 2^shift
    counts_max: int  # the inverse table's last count
    forward_err_deg: float  # measured interpolation error (before rounding to a count)
    inverse_err_deg: float
    quantized_err_deg: float  # command error after rounding to whole counts (the sensor's)


def _div_round(num: np.ndarray, den: int) -> np.ndarray:
    """num / den rounded to nearest, halves away from zero (the C's ``div_round``)."""
    num = np.asarray(num, dtype=np.int64)
    q = (2 * np.abs(num) + den) // (2 * den)
    return np.where(num < 0, -q, q)


def counts_x_from_el(t: KinTables, mdeg) -> np.ndarray:
    """The C's forward conversion: counts x 2^FRAC for an elevation in millidegrees."""
    off = np.asarray(mdeg, dtype=np.int64) - t.el_min_mdeg
    i = np.minimum(off // t.el_step_mdeg, len(t.counts_x) - 2)
    f = off - i * t.el_step_mdeg
    tab = np.asarray(t.counts_x, dtype=np.int64)
    return tab[i] + _div_round((tab[i + 1] - tab[i]) * f, t.el_step_mdeg)


def counts_from_el(t: KinTables, mdeg) -> np.ndarray:
    """The whole count the firmware commands (rounded half up, counts are positive)."""
    return (counts_x_from_el(t, mdeg) + (1 << (FRAC - 1))) >> FRAC


def el_from_counts(t: KinTables, counts) -> np.ndarray:
    """The C's inverse conversion: elevation [mdeg] reported for a sensor count."""
    c = np.clip(np.asarray(counts, dtype=np.int64), 0, t.counts_max)
    i = np.minimum(c >> t.shift, len(t.el_mdeg) - 2)
    f = c - (i << t.shift)
    tab = np.asarray(t.el_mdeg, dtype=np.int64)
    return tab[i] + _div_round((tab[i + 1] - tab[i]) * f, 1 << t.shift)


def _forward(lk: ElevationLinkage, lo: int, hi: int, step: int) -> tuple[int, ...]:
    n = -(-(hi - lo) // step) + 1
    e = np.minimum(lo + step * np.arange(n), lk.mechanical_range_deg[1] * 1000) / 1000.0
    bits = np.asarray(lk.bits_from_elevation(e, limits="mechanical"), dtype=float)
    return tuple(int(v) for v in np.round(bits * (1 << FRAC)))


def _inverse(lk: ElevationLinkage, shift: int, counts_max: int) -> tuple[int, ...]:
    n = -(-counts_max >> shift) + 1
    c = np.arange(n) << shift
    lo_b, hi_b = (s * lk.units.bits_per_m for s in lk.mechanical_stroke_range_m)
    c = np.clip(c, lo_b, hi_b)
    return tuple(int(v) for v in np.round(1000 * lk.elevation_from_bits(c, limits="mechanical")))


def kin_tables(lk: ElevationLinkage, adc_bits: int) -> KinTables:
    """The tables of ``lk``'s profile with the widest steps within :data:`TARGET_DEG`."""
    lo = int(np.ceil(lk.operating_range_deg[0] * 1000 - 1e-6))
    hi = int(np.floor(lk.operating_range_deg[1] * 1000 + 1e-6))
    dense = np.arange(lo, hi + 1, 7)
    exact_bits = np.asarray(lk.bits_from_elevation(dense / 1000.0), dtype=float)
    slope = np.abs(np.gradient(dense / 1000.0, exact_bits))  # deg per count
    lo_b, hi_b = (s * lk.units.bits_per_m for s in lk.operating_stroke_range_m)
    counts_max = (1 << adc_bits) - 1
    cd = np.arange(int(np.ceil(lo_b)), int(np.floor(hi_b)) + 1)  # the operating range
    exact_el = np.asarray(lk.elevation_from_bits(cd, limits="mechanical"), dtype=float)
    fwd = inv = None
    for step in EL_STEPS_MDEG:
        tab = KinTables(lo, hi, step, _forward(lk, lo, hi, step), 0, (0, 0), 0, 0, 0, 0)
        got = counts_x_from_el(tab, dense) / (1 << FRAC)
        err = float(np.max(np.abs(got - exact_bits) * slope))
        if err <= TARGET_DEG:
            fwd = (step, tab.counts_x, err, got)
            break
    for shift in SHIFTS:
        tab = KinTables(
            0, 0, 1, (0, 0), shift, _inverse(lk, shift, counts_max), counts_max, 0, 0, 0
        )
        err = float(np.max(np.abs(el_from_counts(tab, cd) / 1000.0 - exact_el)))
        if err <= TARGET_DEG:
            inv = (shift, tab.el_mdeg, err)
            break
    if fwd is None or inv is None:
        raise ConfigError(
            "the linkage is too curved for the firmware's kinematics tables "
            f"(no step within {TARGET_DEG} deg)"
        )
    span = max(abs(v) for v in fwd[1]) * fwd[0]
    if span >= 2**31 or max(abs(v) for v in inv[1]) << inv[0] >= 2**31:
        raise ConfigError("kinematics table values overflow the firmware's 32-bit arithmetic")
    q = np.round(fwd[3])
    quant = float(np.max(np.abs(q - exact_bits) * slope))
    return KinTables(
        el_min_mdeg=lo,
        el_max_mdeg=hi,
        el_step_mdeg=fwd[0],
        counts_x=fwd[1],
        shift=inv[0],
        el_mdeg=inv[1],
        counts_max=counts_max,
        forward_err_deg=fwd[2],
        inverse_err_deg=inv[2],
        quantized_err_deg=quant,
    )


def c_array(values, per_line: int = 8) -> str:
    rows = [
        "    " + ", ".join(f"{v}" for v in values[i : i + per_line]) + ","
        for i in range(0, len(values), per_line)
    ]
    return "\n".join(rows)
