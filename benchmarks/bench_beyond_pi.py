"""Issue 14 blocks: the figures they give on the built-in SF1200 (printed, never asserted).

Partial until the blocks are wired into the shared closed-loop step (issue 12): the closed-loop
figures below run the blocks' step primitives inside today's reference engine through
``_beyond_loop.py`` (its trajectory and controller objects substituted; sim/ unchanged), so
the Monte-Carlo target waits for the kernel.  Printed: the time-optimal bound, the S-curve's
duration against the trapezoid's, the shapers' table, the PI's frequency figures per
elevation, the closed-loop targets of issue 14 for the thesis loop and two new ones, and the
cost of each step primitive per call.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from vsatctl import load_profile
from vsatctl.analysis.frequency import analyze_frequency
from vsatctl.analysis.time_optimal import ActuatorLimits, bang_bang
from vsatctl.control import ControllerSpec
from vsatctl.control.antiwindup import AntiWindupPI, AntiWindupSpec
from vsatctl.control.feedforward import FeedForward, FeedForwardSpec
from vsatctl.control.scurve import SCurveSpec, SCurveTrajectory
from vsatctl.control.shaper import InputShaper, ShaperSpec, compare_shapers
from vsatctl.control.trajectory import TrajectorySpec, TrapezoidTrajectory
from vsatctl.plant.effects import HardwareEffects
from vsatctl.sim.engine import Simulator

sys.path.insert(0, str(Path(__file__).parent))
from _beyond_loop import Loop, run_move  # noqa: E402


def _per_call(fn, n=20000):
    fn()
    t = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t) / n * 1e6


LOOPS = (
    Loop(label="thesis: PI 2.4/5 + trapezoid 350/350"),
    Loop(8, 5, 1, "conditional", "scurve", 500, 530, 2000, 2000 / 0.15, "mzv", 0.05,
         label="fast: FF 1 + PI 8/5 conditional + S-curve 500(530 down)/2000/13333 + MZV"),
    Loop(8, 5, 1, "conditional", "scurve", 500, 530, 1200, 6000, "2hump-ei", 0.05,
         label="smooth: FF 1 + PI 8/5 conditional + S-curve 500(530)/1200/6000 + 2-hump EI"),
)  # fmt: skip


def closed_loop(prof, lim) -> None:
    """The issue's targets (band 0.05 deg, every effect incl. the one-period delay)."""
    sim = Simulator(prof)
    full = HardwareEffects(correction=1.5, delay=True)
    ideal = HardwareEffects.ideal().replace(correction=1.5)
    ref_f = ref_i = None
    for loop in LOOPS:
        print(loop.label)
        for a, b in ((1000, 4000), (4000, 1000)):
            bound = bang_bang(float(b - a), lim).time_s  # per direction
            for plant in ("nonlinear", "flexible"):
                m = run_move(loop, a, b, plant=plant, sim=sim, effects=full)
                line = (
                    f"  {a}->{b} {plant:9s} settling_abs_s {m.settling_abs_s:.2f} "
                    f"(time_ratio {m.settling_abs_s / bound:.3f}) overshoot "
                    f"{m.overshoot_deg:.3f} deg final {m.final_error_bits:+.0f} BITS"
                )
                if plant == "flexible":
                    ref_f = ref_f or m.feedhorn_residual_mm
                    x = ref_f / m.feedhorn_residual_mm
                    line += f" feedhorn {m.feedhorn_residual_mm:.4f} mm ({x:.1f}x lower)"
                print(line)
        mi = run_move(loop, 1000, 4000, plant="flexible", sim=sim, effects=ideal)
        ref_i = ref_i or mi.feedhorn_residual_mm
        x = ref_i / mi.feedhorn_residual_mm
        print(
            f"  ideal loop feedhorn {mi.feedhorn_residual_mm:.5f} mm ({x:.1f}x lower); "
            f"planned move {mi.planned_s:.2f} s"
        )
        for el in (20, 60, 110):
            b0 = float(round(float(sim.linkage.bits_from_elevation(el))))
            ts = [run_move(loop, b0, b0 + d, plant="nonlinear", sim=sim, effects=full)
                  for d in (100, -100)]  # fmt: skip
            print(f"  100 BITS at {el:3d} deg: settling_abs_s up {ts[0].settling_abs_s:.2f} "
                  f"down {ts[1].settling_abs_s:.2f}, overshoot <= "
                  f"{max(t.overshoot_deg for t in ts):.3f} deg")  # fmt: skip


def feedhorn_by_shaper(prof) -> None:
    """Issue 14 item 6: the feedhorn residual for the trapezoid, the S-curve and each shaper
    (flexible plant, every effect, 1000 -> 4000; fast loop's S-curve 500/2000/13333)."""
    sim = Simulator(prof)
    full = HardwareEffects(correction=1.5, delay=True)
    rows = [("thesis trapezoid 350/350", Loop())]
    rows.append(("FF+PI 8/5 trapezoid 500/2000", Loop(8, 5, 1, "conditional", "trapezoid", 500,
                                                      None, 2000)))  # fmt: skip
    for sh in (None, "zv", "zvd", "mzv", "ei", "2hump-ei"):
        rows.append((f"FF+PI 8/5 S-curve + {sh or 'no shaper'}",
                     Loop(8, 5, 1, "conditional", "scurve", 500, 530, 2000, 2000 / 0.15, sh,
                          0.05)))  # fmt: skip
    for label, loop in rows:
        m = run_move(loop, 1000, 4000, plant="flexible", sim=sim, effects=full)
        print(f"  {label:36s} feedhorn_residual_mm {m.feedhorn_residual_mm:.4f} "
              f"settling_abs_s {m.settling_abs_s:.2f} planned {m.planned_s:.2f} s")  # fmt: skip


def main() -> None:
    prof = load_profile()
    lim = ActuatorLimits.from_profile(prof, correction=1.5)
    for d in (3000.0, -3000.0, 100.0, -100.0):
        b = bang_bang(d, lim)
        print(f"time_optimal_s {d:+7.0f} BITS: {b.time_s:.3f} s (accel {b.t_accel_s:.3f} s, "
              f"brake {b.t_brake_s:.3f} s, peak {b.peak_speed_bits_s:.1f} BITS/s)")  # fmt: skip
    trap = TrapezoidTrajectory(TrajectorySpec(350, 350)).duration_s(1000, 4000)
    for j in (1750.0, 3500.0, 7000.0):
        sc = SCurveTrajectory(SCurveSpec(350, 350, j)).duration_s(1000, 4000)
        print(f"1000->4000 trapezoid 350/350 {trap:.2f} s, S-curve J={j:g}: {sc:.2f} s")
    an = prof.antenna
    for r in compare_shapers(an.feedhorn_wd_rad_s / (2 * np.pi), an.feedhorn_zeta):
        print(f"shaper {r.kind:9s} adds {r.duration_s:.3f} s  residual {r.residual_pct:5.2f} % "
              f"-20 % {r.residual_minus20_pct:5.1f} %  "
              f"+20 % {r.residual_plus20_pct:5.1f} %")  # fmt: skip
    fa = analyze_frequency(ControllerSpec("pi", kp=2.4, ki=5), profile=prof)
    for p in fa.points:
        print(f"PI 2.4/5 at {p.elevation_deg:5.1f} deg: bandwidth {p.bandwidth_hz:.3f} Hz "
              f"Ms {p.ms:.3f} Mt {p.mt:.3f} GM {p.gain_margin_db:.1f} dB PM "
              f"{p.phase_margin_deg:.1f} deg")  # fmt: skip
    closed_loop(prof, lim)
    print("feedhorn residual (max |tip deflection| over 3 s after the planned move):")
    feedhorn_by_shaper(prof)
    ff = FeedForward(FeedForwardSpec.from_profile(prof, correction=1.5))
    pi = AntiWindupPI(2.4, 5.0, anti_windup=AntiWindupSpec("conditional"))
    sc = SCurveTrajectory(SCurveSpec(350, 350, 3500))
    sc.reset(1000, 4000)
    sh = InputShaper(ShaperSpec.from_profile(prof, "zvd"))
    print("per call through the Python wrapper (the kernel calls the compiled primitive):")
    print(
        f"  feedforward {_per_call(lambda: ff.step(350.0, 0.0)):.2f} us, "
        f"anti-windup PI {_per_call(lambda: pi.step(12.0, 100.0)):.2f} us, "
        f"S-curve {_per_call(sc.step):.2f} us, shaper {_per_call(lambda: sh.step(1.0)):.2f} us"
    )


if __name__ == "__main__":
    main()
