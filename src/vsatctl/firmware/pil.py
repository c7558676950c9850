"""``vsatctl firmware pil``: the AVR build on an emulated MCU in closed loop with the plant
(processor in the loop), compared with ``vsatctl simulate --fixed-point`` of the same move.

simavr has no ATmega64 core: the ELF built with ``-mmcu=atmega64`` runs on its ``atmega128``
core, the same AVR core and I/O map (SPI, Timer1, Timer3, ports) with twice the flash.  Each
control period the plant's position reaches the firmware through the emulated SPI (the
harness is the position ADC), and the firmware's Timer1 compare value (OCR1A) and DIR pin give
the command that drives the plant for the period.

The plant side is the simulator's own closed-loop step, reached through ONE adapter,
:func:`plant_period`; everything else here is the emulator and the bookkeeping.
"""

from __future__ import annotations

import csv
import ctypes
import math
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

import numpy as np

from ..errors import ConfigError, VsatctlError
from ..fileio import atomic_output
from ..loop import ResolvedLoop, loop_label
from ..profile import Profile
from .build import BuildResult, build
from .generate import template_text
from .params import FirmwareLoop, firmware_loop
from .toolchain import HOST_SHARED_CFLAGS, BudgetError, avr_tools, host_cc, run, simavr_flags

EMULATED_MCU = "atmega128 (simavr): the ATmega64's AVR core and I/O map, twice the flash"
RAMEND = 0x10FF  # ATmega64 and ATmega128
DATA_OFFSET = 0x800000  # avr-nm's data-space addresses


# --- the plant adapter (the simulator's closed loop, its controller supplied from outside) --
def plant_loop(profile: Profile, scenario, *, run: bool = False):
    """The simulator's closed loop of ``scenario``, to be driven by the firmware's command
    (the controller, trajectory and stall stop run in the firmware); ``run``: bounded to the
    scenario's duration, with the step metrics of the move."""
    from ..sim import Simulator

    return Simulator(profile).loop(scenario, run=run)


def plant_period(loop, u_applied_bits: int) -> float:
    """Advance the plant one control period under the firmware's PWM command; returns the
    potentiometer reading [BITS] at the start of the next period.

    The simulator's one-step kernel with the controller output supplied from outside
    (``ClosedLoop.step(u_bits=...)``): its rounding, saturation, delay, current limit,
    correction gain, friction, dead zone, end stops and plant integration act on it."""
    loop.step(u_bits=float(u_applied_bits))
    return loop.position_bits


# --- the emulator --------------------------------------------------------------------------
@cache
def _harness() -> ctypes.CDLL:
    d = Path(tempfile.mkdtemp(prefix="vsat-pil-"))
    src = d / "pil_harness.c"
    src.write_text(template_text("pil_harness.c"), encoding="utf-8")
    flags = simavr_flags()
    cflags = [f for f in flags if not f.startswith("-l")]
    libs = [f for f in flags if f.startswith("-l")]
    lib = d / "libvsat_pil.so"
    run(
        [
            host_cc(),
            *HOST_SHARED_CFLAGS,
            "-D_GNU_SOURCE",
            *cflags,
            "-o",
            str(lib),
            str(src),
            *libs,
        ],
        "host cc (PIL harness)",
    )
    so = ctypes.CDLL(str(lib))
    so.pil_open.restype = ctypes.c_void_p
    so.pil_open.argtypes = [
        ctypes.c_char_p,
        ctypes.c_uint32,
        ctypes.c_uint8,
        ctypes.c_char_p,
        ctypes.c_size_t,
    ]
    so.pil_boot.argtypes = [ctypes.c_void_p, ctypes.c_uint64]
    so.pil_write.argtypes = [ctypes.c_void_p, ctypes.c_uint16, ctypes.c_char_p, ctypes.c_uint16]
    so.pil_write.restype = None
    so.pil_period.argtypes = [
        ctypes.c_void_p,
        ctypes.c_uint16,
        ctypes.POINTER(ctypes.c_int16),
        ctypes.POINTER(ctypes.c_uint32),
        ctypes.c_uint64,
    ]
    so.pil_sp_min.argtypes = [ctypes.c_void_p]
    so.pil_sp_min.restype = ctypes.c_uint16
    so.pil_cycle.argtypes = [ctypes.c_void_p]
    so.pil_cycle.restype = ctypes.c_uint64
    so.pil_close.argtypes = [ctypes.c_void_p]
    so.pil_close.restype = None
    for name in ("pil_uart_write", "pil_uart_read"):
        fn = getattr(so, name)
        fn.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_uint32]
        fn.restype = ctypes.c_uint32
    so.pil_isr_entry.argtypes = [ctypes.c_void_p]
    so.pil_isr_entry.restype = ctypes.c_uint64
    so.pil_read.argtypes = [ctypes.c_void_p, ctypes.c_uint16, ctypes.c_char_p, ctypes.c_uint16]
    so.pil_read.restype = None
    so.pil_drive.argtypes = [ctypes.c_void_p]
    so.pil_drive.restype = ctypes.c_int16
    so.pil_run.argtypes = [ctypes.c_void_p, ctypes.c_uint16, ctypes.c_uint64]
    so.pil_run.restype = ctypes.c_int64
    so.pil_reset.argtypes = [ctypes.c_void_p, ctypes.c_uint8]
    so.pil_reset.restype = None
    so.pil_uart_backlog.argtypes = [ctypes.c_void_p]
    so.pil_uart_backlog.restype = ctypes.c_uint32
    return so


def _symbol(elf: Path, name: str, avr_nm: str) -> int:
    """Data-space address of a firmware variable (from the ELF's symbol table)."""
    out = subprocess.run([avr_nm, str(elf)], capture_output=True, text=True, check=True).stdout
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[2] == name:
            return int(parts[0], 16) - DATA_OFFSET
    raise VsatctlError(f"{elf}: no symbol {name}")


def _vector(avr_gcc: str, name: str = "TIMER3_COMPA_vect_num") -> int:
    """The control interrupt's vector number, from avr-libc's ATmega64 header."""
    out = run(
        [avr_gcc, "-mmcu=atmega64", "-E", "-dM", "-x", "c", "/dev/null", "-include", "avr/io.h"],
        "avr-gcc -E",
    )
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[1] == name:
            return int(parts[2])
    raise VsatctlError(f"avr-libc does not define {name}")


class EmulatedController:
    """The firmware ELF on simavr: :meth:`period` feeds one sensor reading and returns the
    command and the control interrupt's cycles."""

    def __init__(self, elf: Path, fl: FirmwareLoop):
        tools = avr_tools()
        self.lib = _harness()
        self.fl = fl
        err = ctypes.create_string_buffer(256)
        h = self.lib.pil_open(
            str(elf).encode(), fl.clock_hz, _vector(tools["avr-gcc"]), err, len(err)
        )
        if not h:
            raise VsatctlError(f"simavr: {err.value.decode()}")
        self.h = ctypes.c_void_p(h)
        self.command_addr = _symbol(elf, "vsat_command", tools["avr-nm"])
        self.rest_addr = _symbol(elf, "rest", tools["avr-nm"])  # vsat_rest_t, parked first
        if self.lib.pil_boot(self.h, fl.cycles_per_period) != 0:
            raise VsatctlError("the firmware did not reach its idle loop within one period")
        self.seq = 0
        self._u, self._c = ctypes.c_int16(), ctypes.c_uint32()

    def command(self, target_counts: int) -> None:
        """Post a move request in the firmware's mailbox (as a command interface would)."""
        self.seq = (self.seq + 1) & 0xFF
        tgt = int(target_counts).to_bytes(2, "little", signed=True)
        self.lib.pil_write(self.h, self.command_addr + 1, tgt, 2)
        self.lib.pil_write(self.h, self.command_addr, bytes([self.seq]), 1)

    def period(self, counts: int) -> tuple[int, int]:
        r = self.lib.pil_period(
            self.h,
            int(counts),
            ctypes.byref(self._u),
            ctypes.byref(self._c),
            3 * self.fl.cycles_per_period,
        )
        if r == -1:
            raise VsatctlError("the emulated MCU stopped (crash or sleep with interrupts off)")
        if r == -2:
            raise VsatctlError("no control interrupt within 3 periods: the timer is not running")
        return self._u.value, self._c.value

    def uart_write(self, data: bytes) -> int:
        """Queue bytes for the firmware's USART0 (paced at its baud); returns how many fitted."""
        return int(self.lib.pil_uart_write(self.h, data, len(data)))

    def uart_read(self) -> bytes:
        """The bytes the firmware sent on USART0 since the last call."""
        buf = ctypes.create_string_buffer(8192)
        n = self.lib.pil_uart_read(self.h, buf, len(buf))
        return buf.raw[:n]

    @property
    def isr_entry_cycle(self) -> int:
        """MCU cycle at which the last control interrupt was entered."""
        return int(self.lib.pil_isr_entry(self.h))

    @property
    def parked(self) -> bool:
        """The in-position gate holds the drive at 0 (vsat_rest.h)."""
        return self.peek(self.rest_addr, 1)[0] != 0

    @property
    def drive(self) -> int:
        """The command on the pins now (OCR1A with DIR), PWM counts."""
        return int(self.lib.pil_drive(self.h))

    def run_cycles(self, counts: int, cycles: int) -> int:
        """Run ``cycles`` whether or not the control interrupt comes (a hung firmware, a
        watchdog reset); returns the control interrupts completed."""
        n = int(self.lib.pil_run(self.h, int(counts), int(cycles)))
        if n < 0:
            raise VsatctlError("the emulated MCU stopped (crash or sleep with interrupts off)")
        return n

    def reset(self, mcucsr: int = 0) -> None:
        """Reset the MCU with these MCUCSR flags set (0x04: brown-out)."""
        self.lib.pil_reset(self.h, int(mcucsr))

    def peek(self, addr: int, n: int) -> bytes:
        """Read ``n`` bytes of the firmware's data space."""
        buf = ctypes.create_string_buffer(n)
        self.lib.pil_read(self.h, int(addr), buf, n)
        return buf.raw

    def poke(self, addr: int, data: bytes) -> None:
        """Write the firmware's data space (a debugger's write; fault injection)."""
        self.lib.pil_write(self.h, int(addr), bytes(data), len(data))

    @property
    def uart_backlog(self) -> int:
        return int(self.lib.pil_uart_backlog(self.h))

    @property
    def stack_bytes(self) -> int:
        return RAMEND - self.lib.pil_sp_min(self.h)

    @property
    def cycles(self) -> int:
        return self.lib.pil_cycle(self.h)

    def close(self) -> None:
        if self.h:
            self.lib.pil_close(self.h)
            self.h = None


#: why the firmware may differ from the simulation (anything else is "unexplained": the
#: simulator's fixed point is the firmware's exact integer arithmetic)
CAUSES = {
    "operating limit": "the antenna is past an operating limit, where the firmware never "
    "drives further out (the simulator has no such guard)",
    "unexplained": "a real difference between the firmware and the simulation",
}
#: the in-position gate (vsat_rest.c) is outside the compared control law: once it parks the
#: drive at 0 the comparison ends (the simulation's loop goes on stepping at rest)


# --- the comparison ------------------------------------------------------------------------
@dataclass
class PilResult:
    start_bits: float
    target_bits: float
    time_s: np.ndarray
    position_bits: np.ndarray  # the sensor readings the firmware got
    u_applied_bits: np.ndarray  # its commands
    isr_cycles: np.ndarray
    sim_position_bits: np.ndarray  # simulate --fixed-point of the same scenario
    sim_u_applied_bits: np.ndarray
    max_abs_diff_deg: float
    build: BuildResult
    stack_bytes: int
    cycles_per_period: int
    cpu_budget_pct: float
    wall_s: float
    host_u_applied_bits: np.ndarray | None = None  # the host build of the core, same readings
    compared_periods: int = 0  # up to the first park of the in-position gate (all: never)
    first_divergence: dict | None = None
    metrics: dict = field(default_factory=dict)
    scenario_label: str = ""
    equivalent_command: str = ""

    @property
    def _n(self) -> int:
        return self.compared_periods or len(self.time_s)

    @property
    def parked_at_s(self) -> float | None:
        """When the in-position gate first parked the drive (None: never)."""
        return None if self._n >= len(self.time_s) else float(self.time_s[self._n])

    @property
    def max_abs_diff_bits(self) -> float:
        n = self._n
        return float(np.max(np.abs(self.position_bits[:n] - self.sim_position_bits[:n])))

    @property
    def cpu_load_pct(self) -> float:
        return 100.0 * int(self.isr_cycles.max()) / self.cycles_per_period

    def to_dict(self) -> dict:
        return {
            "emulated_mcu": EMULATED_MCU,
            "start_bits": self.start_bits,
            "target_bits": self.target_bits,
            "periods": len(self.time_s),
            "max_abs_diff_bits": self.max_abs_diff_bits,
            "max_abs_diff_deg": self.max_abs_diff_deg,
            "max_abs_diff_u_bits": float(
                np.max(np.abs(self.u_applied_bits - self.sim_u_applied_bits)[: self._n])
            ),
            "max_abs_diff_u_vs_host_core_bits": float(
                np.max(np.abs(self.u_applied_bits - self.host_u_applied_bits)[: self._n])
            ),
            "compared_periods": self._n,
            "parked_at_s": self.parked_at_s,
            "max_abs_u_parked_bits": float(
                np.max(np.abs(self.u_applied_bits[self._n :]), initial=0.0)
            ),  # fmt: skip
            "first_divergence": self.first_divergence,
            "isr_cycles_min": int(self.isr_cycles.min()),
            "isr_cycles_max": int(self.isr_cycles.max()),
            "isr_us_max": 1e6
            * int(self.isr_cycles.max())
            * self.build_period_s
            / self.cycles_per_period,
            "cpu_load_pct": self.cpu_load_pct,
            "cpu_budget_pct": self.cpu_budget_pct,
            "flash_bytes": self.build.flash_bytes,
            "ram_bytes": self.build.ram_bytes,
            "stack_high_water_bytes": self.stack_bytes,
            "ram_with_stack_bytes": self.build.ram_bytes + self.stack_bytes,
            "wall_s": self.wall_s,
            "metrics": self.metrics,
            "scenario": self.scenario_label,
            "compared_with": self.equivalent_command,
        }

    build_period_s: float = 0.01

    def summary(self) -> str:
        d = self.to_dict()
        m = self.metrics
        return "\n".join(
            [
                f"PIL {self.start_bits:g} -> {self.target_bits:g} BITS, {self.scenario_label}",
                f"emulated MCU: {EMULATED_MCU} (ELF built for the ATmega64)",
                f"compared with: {self.equivalent_command}",
                f"max |position difference| {d['max_abs_diff_bits']:g} BITS "
                f"({d['max_abs_diff_deg']:.3g} deg), max |u difference| "
                f"{d['max_abs_diff_u_bits']:g} bits over {d['compared_periods']} of "
                f"{d['periods']} periods"
                + (
                    ""
                    if d["parked_at_s"] is None
                    else f" (then at rest: drive parked at 0 from {d['parked_at_s']:.2f} s, "
                    f"max |u| {d['max_abs_u_parked_bits']:g})"
                ),
                f"control ISR {d['isr_cycles_min']}..{d['isr_cycles_max']} cycles "
                f"(max {d['isr_us_max']:.0f} us), CPU load {d['cpu_load_pct']:.2f} % "
                f"(budget {self.cpu_budget_pct:g} %)",
                f"flash {d['flash_bytes']} B, RAM {d['ram_bytes']} B static + "
                f"{d['stack_high_water_bytes']} B stack high-water mark",
                f"AVR build vs the host build of the core: max |u difference| "
                f"{d['max_abs_diff_u_vs_host_core_bits']:g} bits",
                *(
                    [f"first divergence from the simulation: {self.first_divergence}"]
                    if self.first_divergence
                    else []
                ),
                f"move: overshoot {m['overshoot_pct']:.3g} %, "
                f"settling {m['settling_time_s']:.3g} s, "
                f"final {m['final_bits']:g} BITS, steady-state error "
                f"{m['steady_state_error_bits']:g} BITS",
                f"wall time {self.wall_s:.2f} s",
            ]
        )

    def check_budget(self) -> None:
        if self.cpu_load_pct > self.cpu_budget_pct:
            raise BudgetError(
                f"control ISR uses {self.cpu_load_pct:.2f} % of the period, over the "
                f"[firmware] cpu_budget_pct {self.cpu_budget_pct:g} %"
            )

    def write_csv(self, path: Path) -> None:
        with atomic_output(path, newline="") as f:
            w = csv.writer(f)
            w.writerow(
                [
                    "time_s",
                    "position_bits",
                    "sim_position_bits",
                    "u_applied_bits",
                    "sim_u_applied_bits",
                    "isr_cycles",
                ]
            )
            for row in zip(
                self.time_s,
                self.position_bits,
                self.sim_position_bits,
                self.u_applied_bits,
                self.sim_u_applied_bits,
                self.isr_cycles,
                strict=True,
            ):
                w.writerow([f"{row[0]:.4f}", *(f"{v:g}" for v in row[1:])])


def pil_scenario(
    fl: FirmwareLoop,
    start_bits: float,
    target_bits: float,
    duration_s: float,
    *,
    stall: bool = True,
    effects=None,
):
    """The simulated scenario equal to the firmware's loop (its resolved loop in fixed point:
    plant, effects, correction gain and stall stop; or the given hardware ``effects``)."""
    from ..sim import Scenario

    lp = fl.loop
    stall_s = lp.effects.stall_stop_s if (stall and fl.stall_periods) else None
    return Scenario(
        start_bits=float(start_bits),
        target_bits=float(target_bits),
        controller=fl.controller,
        trajectory=fl.trajectory,
        shaper=fl.shaper,
        plant=lp.plant,
        effects=effects if effects is not None else lp.effects.replace(stall_stop_s=stall_s),
        duration_s=duration_s,
        label="firmware loop",
    )


def _equivalent_command(fl: FirmwareLoop, start, target, duration, profile_source="built-in"):
    """The ``vsatctl simulate`` command of the same move: the profile's ``[loop]`` (simulate's
    defaults, the firmware's too) in fixed point."""
    cmd = (
        f"vsatctl simulate --from {start:g} --to {target:g} --duration {duration:g} "
        "--fixed-point"
    )
    if profile_source != "built-in":
        cmd += f" --profile {profile_source}"
    return cmd


def _check_whole_bits(start_bits, target_bits) -> None:
    """Start and target are whole numbers of BITS (ConfigError when not)."""
    for name, v in (("--from", start_bits), ("--to", target_bits)):
        if not (isinstance(v, int | float) and math.isfinite(v) and v == int(v)):
            raise ConfigError(
                f"{name} must be a whole number of BITS (the firmware's counts), got {v!r}"
            )


def _first_divergence(fl, ref, pos: np.ndarray, u: np.ndarray, ties) -> dict | None:
    """Where the firmware's run first differs from the simulation's, and why (None: never)."""
    n = len(u)  # the compared periods (up to the first park of the in-position gate)
    sim_u = np.asarray(ref.u_applied_bits, dtype=float)[:n]
    bad = np.flatnonzero((u != sim_u) | (pos != np.asarray(ref.position_bits)[:n]))
    if not len(bad):
        return None
    k = int(bad[0])
    past = pos[k] > fl.limit_hi or pos[k] < fl.limit_lo
    cause = "operating limit" if past else "unexplained"
    return {
        "period": k,
        "time_s": float(ref.time_s[k]),
        "u_firmware": float(u[k]),
        "u_simulation": float(sim_u[k]),
        "exact_half": bool(ties[k]),
        "cause": cause,
        "explanation": CAUSES[cause],
    }


def run_pil(
    profile: Profile,
    start_bits: float,
    target_bits: float,
    *,
    duration_s: float = 15.0,
    out_dir: str | Path | None = None,
    profile_source: str = "built-in",
    loop: ResolvedLoop | None = None,
) -> PilResult:
    """Build the profile's firmware, run ``start -> target`` on the emulated MCU against the
    plant, and simulate the same scenario in fixed point.  ``loop``: the loop to run (default:
    the profile's resolved ``[loop]``)."""
    from ..kinematics import ElevationLinkage
    from ..sim import Simulator

    _check_whole_bits(start_bits, target_bits)
    fl = firmware_loop(profile, loop)
    scenario = pil_scenario(fl, start_bits, target_bits, duration_s)
    lk = ElevationLinkage(profile)
    scenario.check_range(lk)
    if not fl.limit_lo <= target_bits <= fl.limit_hi:
        raise ConfigError(
            f"--to must be within the firmware's limits {fl.limit_lo}.."
            f"{fl.limit_hi} counts, got {target_bits:g}"
        )
    out = Path(out_dir) if out_dir is not None else Path(tempfile.mkdtemp(prefix="vsat-fw-"))
    b = build(fl, out, profile_source=profile_source)
    ref = Simulator(profile).run(scenario)
    n = len(ref.time_s)
    t0 = time.perf_counter()
    mcu = EmulatedController(b.elf, fl)
    try:
        loop = plant_loop(
            profile, pil_scenario(fl, start_bits, target_bits, duration_s, stall=False), run=True
        )
        mcu.command(int(target_bits))
        pos = np.empty(n)
        u = np.empty(n)
        cyc = np.empty(n, dtype=np.int64)
        counts = loop.position_bits
        parked = n
        for k in range(n):
            pos[k] = counts
            u[k], cyc[k] = mcu.period(int(counts))
            if parked == n and mcu.parked:
                parked = k
            counts = plant_period(loop, int(u[k]))
        stack = mcu.stack_bytes
        move_metrics = loop.metrics()
    finally:
        mcu.close()
    wall = time.perf_counter() - t0
    # the host build of the same core over the firmware's own sensor readings: equal to the
    # AVR build period by period; where the simulation first differs, why
    from .sil import c_loop, core_library

    host_u, ties = c_loop(core_library(fl), fl, int(target_bits), pos.astype(np.uint16))
    first = _first_divergence(fl, ref, pos[:parked], u[:parked], ties)
    to_deg = _elevation(lk)
    # the move's metrics: the simulator's own, over the firmware-driven periods
    metrics = move_metrics.to_dict()
    metrics.pop("residual_deflection_mm", None)
    return PilResult(
        start_bits=float(start_bits),
        target_bits=float(target_bits),
        time_s=np.asarray(ref.time_s),
        position_bits=pos,
        u_applied_bits=u,
        isr_cycles=cyc,
        sim_position_bits=np.asarray(ref.position_bits, dtype=float),
        sim_u_applied_bits=np.asarray(ref.u_applied_bits, dtype=float),
        max_abs_diff_deg=float(
            np.max(np.abs(to_deg(pos[:parked]) - to_deg(ref.position_bits[:parked])))
        ),
        build=b,
        stack_bytes=stack,
        cycles_per_period=fl.cycles_per_period,
        cpu_budget_pct=profile.firmware.cpu_budget_pct,
        wall_s=wall,
        metrics=metrics,
        scenario_label=loop_label(scenario.controller, fl.trajectory, fl.shaper)
        + f", correction {fl.loop.effects.correction:g}, {fl.loop.plant} plant",
        equivalent_command=_equivalent_command(
            fl, start_bits, target_bits, duration_s, profile_source
        ),
        build_period_s=fl.period_s,
        host_u_applied_bits=host_u.astype(float),
        first_divergence=first,
        compared_periods=parked,
    )


def _elevation(lk):
    bpm = lk.units.bits_per_m

    def f(bits):
        s = np.clip(np.asarray(bits, dtype=float) / bpm, *lk.mechanical_stroke_range_m)
        return np.asarray(lk.elevation_deg(s, limits="mechanical"), dtype=float)

    return f
