"""Firmware figures: AVR build size, SIL throughput, PIL wall time of the 15-s benchmark move.

Issue 16 targets: flash <= 16 KiB, RAM <= 1 KiB, SIL >= 100 000 vectors per controller kind in
seconds, a 15-s PIL move in <= 5 s of wall time, CPU load < 10 %.  Flash, RAM and CPU are
printed for two loops: the built-in (thesis) loop and the issue-14 loop (PI 16/10 +
feed-forward + conditional integration, S-curve 500/460/2000/8000, MZV shaper, nonlinear
plant), which the project makes the default.  Prints figures; asserts nothing (shared, noisy
machines).
Run: python benchmarks/bench_firmware.py
"""

from __future__ import annotations

import tempfile
import time

from vsatctl.firmware.build import build
from vsatctl.firmware.params import firmware_loop
from vsatctl.firmware.pil import run_pil
from vsatctl.firmware.sil import run_sil
from vsatctl.profile import THESIS_LOOP, load_profile


def loop_figures(name: str, profile, out: str) -> None:
    """Flash, RAM and the worst control ISR of the benchmark move and a 100-BITS move."""
    t0 = time.perf_counter()
    b = build(firmware_loop(profile), out)
    print(
        f"{name}: build {time.perf_counter() - t0:.2f} s, flash {b.flash_bytes} B "
        f"({b.flash_pct:.1f} % of 64 KiB), RAM {b.ram_bytes} B ({b.ram_pct:.1f} % of 4 KiB)"
    )
    for a, z in ((1000, 4000), (1000, 1100)):
        d = run_pil(profile, a, z, out_dir=out).to_dict()
        print(
            f"  PIL {a} -> {z}: ISR {d['isr_cycles_min']}..{d['isr_cycles_max']} cycles, "
            f"CPU load {d['cpu_load_pct']:.2f} %, stack {d['stack_high_water_bytes']} B, "
            f"max |diff| {d['max_abs_diff_bits']:g} BITS / {d['max_abs_diff_u_bits']:g} bits u "
            f"vs simulate --fixed-point, wall {d['wall_s']:.2f} s"
        )


def main() -> None:
    profile = load_profile()
    out = tempfile.mkdtemp(prefix="bench-fw-")
    loop_figures("built-in loop (beyond-PI)", profile, out)
    loop_figures("thesis loop", profile.replace(loop=THESIS_LOOP), out)

    t0 = time.perf_counter()
    s = run_sil(profile, n=100_000)
    dt = time.perf_counter() - t0
    print(
        f"SIL: {s.vectors:,} vectors over {len(s.per_kind)} kinds in {dt:.2f} s "
        f"({s.vectors / dt:,.0f} vectors/s incl. the host compile), {s.mismatches} mismatches "
        f"vs the Python blocks ({s.exact_halves:,} exact halves among the vectors)"
    )

    run_pil(profile, 1000, 4000, out_dir=out)  # warm-up: harness compile
    walls = []
    for _ in range(3):
        r = run_pil(profile, 1000, 4000, out_dir=out)
        walls.append(r.wall_s)
    d = r.to_dict()
    print(
        f"PIL 15-s move 1000 -> 4000: wall {min(walls):.2f} s (emulator + plant, best of 3), "
        f"ISR {d['isr_cycles_min']}..{d['isr_cycles_max']} cycles, CPU load "
        f"{d['cpu_load_pct']:.2f} %, stack {d['stack_high_water_bytes']} B, "
        f"max |diff| {d['max_abs_diff_bits']:g} BITS vs simulate --fixed-point"
    )

    # issue 17: `firmware run` must sustain --speed 10 (1 ms of wall time per 10-ms period)
    # with the USART busy: 60 s of emulated time with telemetry on (27 B per period)
    from vsatctl.firmware.emulator import Emulator
    from vsatctl.plant.effects import HardwareEffects

    with Emulator(profile, out_dir=out, effects=HardwareEffects(correction=1.0)) as emu:
        emu.send(b"XT1\n")
        emu.send(b"XG4000\n")
        t0 = time.perf_counter()
        n_out = len(emu.run_for(60.0))
        dt = time.perf_counter() - t0
    print(
        f"firmware run: 60 s emulated (a move, telemetry on, {n_out} bytes out) in {dt:.2f} s "
        f"wall = {60 / dt:.0f}x real time at most (--speed 10 needs 10x), ISR max "
        f"{emu.stats.isr_cycles_max} cycles"
    )


if __name__ == "__main__":
    main()
