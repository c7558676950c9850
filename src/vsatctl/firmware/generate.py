"""``vsatctl firmware generate``: the C99 tree of the ATmega64 controller.

The control core, board layer and main are fixed sources (templates/); the constants header,
the loop parameters and the Makefile are rendered from the profile with ``string.Template``.
"""

from __future__ import annotations

import textwrap
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from string import Template

from ..control.coefficients import KIND_CODES
from ..control.fixedpoint import OUTPUT_GUARD
from ..errors import ConfigError
from ..fileio import write_text_atomic
from ..kinematics import ElevationLinkage
from ..loop import loop_label
from . import kintable, wire
from .escape import comment_text
from .faults_params import fault_substitutions
from .kintable import FRAC, c_array, kin_tables
from .params import ACC_GUARD_Q, PRESCALERS, SPI_DIVIDERS, FirmwareLoop

STATIC = (
    "vsat_control.h",
    "vsat_control.c",
    "vsat_fixed.h",
    "vsat_scurve.c",
    "vsat_board.h",
    "vsat_board.c",
    "vsat_faults.h",
    "vsat_faults.c",
    "vsat_rest.h",
    "vsat_rest.c",
    "vsat_kin.h",
    "vsat_kin.c",
    "vsat_proto.h",
    "vsat_proto.c",
    "vsat_uart.h",
    "vsat_uart.c",
    "main.c",
)
RENDERED = {
    "vsat_config.h.in": "vsat_config.h",
    "vsat_params.c.in": "vsat_params.c",
    "vsat_tables.c.in": "vsat_tables.c",
    "Makefile.in": "Makefile",
}
CORE_SOURCES = ("vsat_control.c", "vsat_scurve.c")  # what the host SIL build compiles
CORE_HEADERS = ("vsat_control.h", "vsat_fixed.h")
#: compiler flags of the AVR build (the Makefile and `vsatctl firmware build` use these)
AVR_CFLAGS = (
    "-std=c99",
    "-Os",
    "-mcall-prologues",  # shared register save/restore: ~400 B of flash for ~30 ISR cycles
    "-Wall",
    "-Wextra",
    "-Werror",
    "-ffunction-sections",
    "-fdata-sections",
    "-mrelax",  # the linker shortens calls and jumps in reach (RCALL/RJMP): ~200 B of flash
)
AVR_LDFLAGS = ("-mrelax", "-Wl,--gc-sections")
#: core kind -> the C enum vsat_kind_t's name (its value is KIND_CODES[kind])
KIND_ENUM = {k: f"VSAT_KIND_{k.upper()}" for k in KIND_CODES}


def shaper_substitutions(fl: FirmwareLoop) -> dict:
    """The shaper's constants and tap tables (a single zero entry without a shaper)."""
    from ..control.shaper import ShaperSpec

    sp, taps = fl.shaper, fl.shaper_taps
    src = "no shaper"
    if sp is not None:
        fl_amps = ShaperSpec(sp.kind, sp.freq_hz, sp.zeta).discrete(fl.period_s)[1]
        src = (f"{sp.kind} for {sp.freq_hz:g} Hz, zeta {sp.zeta:g}; float amplitudes "
               f"{[round(a, 4) for a in fl_amps.tolist()]}")  # fmt: skip
    return {
        "shaper_name": "none" if sp is None else sp.kind,
        "shaper_taps": len(taps),
        "shaper_max_taps": max(1, len(taps)),
        "shaper_len": (taps[-1] + 1) if taps else 1,
        "shaper_delays": ", ".join(str(v) for v in taps) or "0",
        "shaper_amps": ", ".join(str(v) for v in fl.shaper_amps) or "0",
        "shaper_src": src,
    }


AW_ENUM = {0: "VSAT_AW_NONE", 2: "VSAT_AW_CONDITIONAL", 3: "VSAT_AW_BACK_CALC"}
TRAJ_ENUM = {0: "VSAT_TRAJ_NONE", 1: "VSAT_TRAJ_TRAPEZOID", 2: "VSAT_TRAJ_SCURVE"}


def magic_divisor(d: int) -> tuple[int, int]:
    """(m, s) with floor(x / d) == (x m) >> s for every 0 <= x <= 2^31 and m < 2^32: the
    division by a constant as a multiply (x m / 2^s exceeds x / d by x e / (d 2^s) < 1/d,
    e = m d - 2^s, so it never reaches the next integer)."""
    for sh in range(32, 64):
        m = -(-(1 << sh) // d)
        if m >= 1 << 32:
            break
        if (m * d - (1 << sh)) * (1 << 31) < 1 << sh:
            return m, sh
    raise ConfigError(f"no 32-bit multiply divides by {d} exactly")  # pragma: no cover


def divisor_substitutions(fl: FirmwareLoop) -> dict:
    """The magic multipliers of the constant divisors of the 32-bit paths."""
    n = fl.scurve.n if fl.scurve is not None else 1
    out = {}
    for name, d in (("q", fl.q), ("k", max(1, fl.q // fl.scale)), ("den", fl.scale * fl.q),
                    ("scout", 100 * n), ("hund", 100), ("lead", max(1, fl.q // 100))):  # fmt: skip
        m, sh = magic_divisor(d)
        out[f"magic_{name}"], out[f"shift_{name}"] = f"{m}ULL", sh
    return out


def scurve_substitutions(fl: FirmwareLoop) -> dict:
    """The S-curve's constants and limits (a window of 1 and zero limits without one)."""
    from math import gcd

    sc = fl.scurve
    if sc is None:  # the host SIL build still compiles the generator: a valid window of 1
        r3, units = fl.rate_hz**3, 10_000
        gv, ga = gcd(r3, units), gcd(r3 * fl.rate_hz, units)
        step = 100 // fl.rate_hz if 100 % fl.rate_hz == 0 else 1
        return {
            "traj_name": "trapezoid" if fl.traj is not None else "none",
            "has_trapezoid": int(fl.traj is not None), "has_scurve": 0, "sc_src": "none",
            "sc_n": 1, "sc_step": step, "sc_sum_t": "int64_t", "sc_sum_bits": 64,
            "sc_sum_fits": "(none)", "sc_v_num": r3 // gv, "sc_v_den": units // gv,
            "sc_a_num": r3 * fl.rate_hz // ga, "sc_a_den": units // ga,
            "sc_vmax_up": 0, "sc_vmax_down": 0, "sc_at": 0, "sc_vmax_src": "-",
            "sc_vmax_down_src": "-", "sc_accel_src": "-", "sc_v_fits": 0, "sc_a_fits": 0,
            "sc_m_max": 1, "sc_gov_lead": 0, "sc_gov_step": 0, "sc_gov_src": "off",
            "sc_div_n": 3, "sc_div_magic": f"{magic_divisor(2)[0]}UL",
            "sc_div_shift": str(magic_divisor(2)[1]),
            "sc_cap_k": 0, "sc_cap_src": "speed cap off",
            "sc_gov_decel_src": "-",
        }  # fmt: skip
    src = sc.source
    return {
        "traj_name": "scurve", "has_trapezoid": 0, "has_scurve": 1,
        "sc_src": f"V {src['vmax']:g}/{src['vmax_down']:g} BITS/s, A {src['accel']:g} BITS/s^2, "
                  f"J {src['jerk']:g} BITS/s^3",
        "sc_n": sc.n, "sc_step": sc.step,
        "sc_sum_t": "int32_t" if sc.sum_bits == 32 else "int64_t", "sc_sum_bits": sc.sum_bits,
        "sc_sum_fits": "< 2^31" if sc.sum_bits == 32 else ">= 2^31",
        "sc_v_num": sc.v_num, "sc_v_den": sc.v_den, "sc_a_num": sc.a_num, "sc_a_den": sc.a_den,
        "sc_vmax_up": sc.vmax_up, "sc_vmax_down": sc.vmax_down, "sc_at": sc.at,
        "sc_vmax_src": _fmt(src["vmax"]), "sc_vmax_down_src": _fmt(src["vmax_down"]),
        "sc_accel_src": _fmt(src["accel"]),
        "sc_v_fits": int(sc.n * sc.vmax * sc.step * sc.v_num < 2**31),
        "sc_a_fits": int(2 * sc.vmax * sc.step * sc.a_num < 2**31),
        "sc_m_max": -(-sc.vmax // sc.at),
        "sc_div_n": (dn := sc.n + 2 + -(-sc.vmax // sc.at)),
        "sc_div_magic": ", ".join(f"{magic_divisor(d)[0]}UL" for d in range(2, dn)),
        "sc_div_shift": ", ".join(str(magic_divisor(d)[1]) for d in range(2, dn)),
        "sc_gov_lead": sc.gov_lead_x100, "sc_gov_step": sc.gov_step,
        "sc_cap_k": sc.cap_k,
        "sc_cap_src": "speed cap off" if not sc.cap_k else (
            f"(1 - speed_margin {src['speed_margin']:g}) x c {src['cap_c']:g} x 100, "
            "rounded down: the plan's cap per bit of the drive's headroom"),
        "sc_gov_src": "off" if src["governor"] is None else _fmt(src["governor"]),
        "sc_gov_decel_src": "-" if src["governor"] is None else _fmt(src["governor_decel"]),
    }  # fmt: skip


def template_text(name: str) -> str:
    return resources.files(__package__).joinpath("templates", name).read_text(encoding="utf-8")


def _fmt(v) -> str:
    if isinstance(v, (tuple, list)):
        return "(" + ", ".join(_fmt(x) for x in v) + ")"
    return f"{v:.6g}" if isinstance(v, float) else str(v)


def controller_substitutions(fl: FirmwareLoop) -> dict:
    """The controller, the trajectory, the feed-forward and the anti-windup fields, each with
    the source of its value."""
    c, t = fl.ctrl, fl.traj
    src = c.source
    sec = "(none)"
    return {
    "kind_enum": KIND_ENUM[c.kind],
    "has_lpf": int(c.has_lpf),
    "has_notch": int(c.has_notch),
    "has_lead": int(c.kind == "lead"),
    "has_pid": int(c.kind == "pid"),
    "ctrl_kind": fl.controller.kind,
    "kp": c.kp,
    "kp_src": _fmt(src.get("kp", sec)),
    "kit": c.kit,
    "kit_src": _fmt(src.get("ki T", sec)),
    "kd": c.kd,
    "kd_src": _fmt(src.get("kd", sec)),
    "lead_b0": c.lead[0],
    "lead_b1": c.lead[1],
    "lead_a1": c.lead[2],
    "lead_src": _fmt(src.get("lead b0, b1, a1", sec)),
    "acc_limit_q": f"{c.acc_limit_q}LL" if "acc_limit" in src else "VSAT_ACC_GUARD_Q",
    "acc_src": (
        f"acc_limit = {src['acc_limit']:g} counts"
        if "acc_limit" in src
        else "no acc_limit: the overflow guard"
    ),
    "lpf": ", ".join(str(v) for v in c.lpf),
    "lpf_src": _fmt(src.get("lpf b, a", sec)),
    "notch": ", ".join(str(v) for v in c.notch),
    "notch_src": _fmt(src.get("notch b, a", sec)),
    "traj_enum": TRAJ_ENUM[fl.traj_kind],
    "vmax": 0 if t is None else t.vmax,
    "vmax_src": "-" if t is None else _fmt(fl.trajectory.vmax_bits_s),
    "accel": 0 if t is None else t.accel,
    "decel": 0 if t is None else t.decel,
    "thesis_rule": 0 if t is None else int(t.thesis_rule),
    "stop_rule": "-" if t is None else fl.trajectory.stop_rule,
    "ff_src": fl.beyond.source.get("feed-forward", "no feed-forward"),
    "ff_gain": fl.beyond.ff_gain,
    "ff_inv_c": fl.beyond.ff_inv_c,
    "ff_inv_ca": fl.beyond.ff_inv_ca,
    "ff_dz_up": fl.beyond.ff_dz_up,
    "ff_dz_down": fl.beyond.ff_dz_down,
    "ff_has_table": int(bool(fl.beyond.ff_dz_up_table)),
    "ff_dz_up_tab": ", ".join(str(v) for v in fl.beyond.ff_dz_up_table) or "0",
    "ff_dz_down_tab": ", ".join(str(v) for v in fl.beyond.ff_dz_down_table) or "0",
    "aw_enum": AW_ENUM[fl.beyond.aw_mode],
    "aw_src": fl.beyond.source.get("anti-windup", "none beyond the acc_limit"),
    "aw_limit_q": f"{fl.beyond.aw_limit_q}LL",
    "aw_kt_ki": fl.beyond.aw_kt_ki,
    "ff_k": _fmt(fl.controller.feedforward),
    "aw_name": fl.controller.anti_windup or "none",
    "has_ff": int(fl.beyond.ff_gain != 0),
    "has_aw": int(fl.beyond.aw_mode != 0),
    }


def substitutions(fl: FirmwareLoop, profile_source: str) -> dict[str, str]:
    """The template fields: every constant with the profile value it comes from."""
    p = fl.profile
    spr, spi2x = SPI_DIVIDERS[fl.spi_divider]
    lk = ElevationLinkage(p)
    lo_b, hi_b = (s * lk.units.bits_per_m for s in lk.operating_stroke_range_m)
    d = {
        # profile text: escaped for the comments it is written in (firmware/escape.py)
        "profile_name": comment_text(p.name),
        "profile_source": comment_text(profile_source),
        "mcu": comment_text(p.controller.mcu),
        "mcu_gcc": "atmega64",
        "cflags": " ".join(AVR_CFLAGS),
        "ldflags": " ".join(AVR_LDFLAGS),
        "clock_hz": fl.clock_hz,
        "rate_hz": fl.rate_hz,
        "period_s": _fmt(p.controller.period_s),
        "period_us": round(1e6 / fl.rate_hz),
        "scale": fl.scale,
        "q": fl.q,
        "timer3_cs": PRESCALERS.index(fl.timer3_prescaler) + 1,
        "timer3_prescaler": fl.timer3_prescaler,
        "timer3_top": fl.timer3_top,
        "adc_bits": fl.adc_bits,
        "adc_max": 2**fl.adc_bits - 1,
        "counts_per_in": _fmt(p.sensor.counts_per_in),
        "sensor_interface": comment_text(p.firmware.sensor_interface),
        "spi_divider": fl.spi_divider,
        "spi_hz": fl.clock_hz // fl.spi_divider,
        "spi_limit_hz": _fmt(p.firmware.sensor_spi_clock_hz),
        "spcr_rate": " | ".join([f"_BV(SPR{i})" for i in (1, 0) if spr >> i & 1] or ["0"]),
        "spsr_rate": "_BV(SPI2X)" if spi2x else "0",
        "u_max": fl.u_max,
        "limit_lo": fl.limit_lo,
        "limit_hi": fl.limit_hi,
        "limit_lo_deg": _fmt(fl.limit_lo_deg),
        "limit_hi_deg": _fmt(fl.limit_hi_deg),
        "limit_lo_bits": f"{lo_b:.2f}",
        "limit_hi_bits": f"{hi_b:.2f}",
        "stall_s": _fmt(fl.loop.effects.stall_stop_s or 0.0),
        "stall_periods": fl.stall_periods,
        "acc_guard_q": ACC_GUARD_Q,
        "output_guard": OUTPUT_GUARD,
        "acc_guard_counts": f"{ACC_GUARD_Q / fl.q:.3g}",
        # the loop in words (vsatctl.loop.loop_label), wrapped as the comment's lines
        "loop_label": "\n * ".join(
            textwrap.wrap(loop_label(fl.controller, fl.trajectory, fl.shaper), 92)
        ),
        **controller_substitutions(fl),
        **shaper_substitutions(fl),
        **scurve_substitutions(fl),
        **divisor_substitutions(fl),
    }
    d.update(wire_substitutions(fl, lk))
    d.update(fault_substitutions(fl))
    return {k: str(v) for k, v in d.items()}


def wire_substitutions(fl: FirmwareLoop, lk: ElevationLinkage) -> dict:
    """The command port, the kinematics tables and the azimuth model."""
    w = wire.wire_params(fl)
    kt = kin_tables(lk, fl.adc_bits)
    az = fl.profile.azimuth
    return {
        "baud": w.baud,
        "ubrr": w.ubrr,
        "u2x": w.u2x,
        "baud_err_pct": f"{100 * w.baud_error:+.2f}",
        "line_max": wire.LINE_MAX,
        "rx_ring": wire.RX_RING,
        "tx_ring": wire.TX_RING,
        "frame_bytes": wire.FRAME_BYTES,
        "open_lo": w.open_loop_lo,
        "open_hi": w.open_loop_hi,
        "open_margin": w.open_loop_margin,
        "az_min_mdeg": w.az_min_mdeg,
        "az_max_mdeg": w.az_max_mdeg,
        "az_park_mdeg": w.az_park_mdeg,
        "az_step_mdeg": w.az_step_mdeg,
        "az_rate": _fmt(az.max_rate_deg_s),
        "el_park_deg": _fmt(fl.profile.park.elevation_deg),
        "el_park_counts": int(
            kintable.counts_from_el(kt, round(fl.profile.park.elevation_deg * 1000))
        ),
        "el_min_mdeg": kt.el_min_mdeg,
        "el_max_mdeg": kt.el_max_mdeg,
        "kin_frac": FRAC,
        "kin_el_step_mdeg": kt.el_step_mdeg,
        "kin_el_n": len(kt.counts_x),
        "kin_shift": kt.shift,
        "kin_counts_n": len(kt.el_mdeg),
        "kin_counts_max": kt.counts_max,
        "kin_forward_err": f"{kt.forward_err_deg:.2g}",
        "kin_inverse_err": f"{kt.inverse_err_deg:.2g}",
        "kin_counts_table": c_array(kt.counts_x),
        "kin_el_table": c_array(kt.el_mdeg),
    }


@dataclass(frozen=True)
class GeneratedTree:
    out_dir: Path
    files: tuple[str, ...]

    def to_dict(self) -> dict:
        return {"out_dir": str(self.out_dir), "files": list(self.files)}


def generate(
    fl: FirmwareLoop, out_dir: str | Path, *, profile_source: str = "built-in"
) -> GeneratedTree:
    """Write the firmware tree of ``fl`` into ``out_dir`` (created; files overwritten)."""
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--out {out}: cannot create the folder ({exc.strerror})") from None
    subs = substitutions(
        fl, "the built-in profile" if profile_source == "built-in" else f"profile {profile_source}"
    )
    files = []
    for name in STATIC:
        write_text_atomic(out / name, template_text(name))
        files.append(name)
    for tmpl, name in RENDERED.items():
        write_text_atomic(out / name, Template(template_text(tmpl)).substitute(subs))
        files.append(name)
    return GeneratedTree(out, tuple(sorted(files)))
