"""Issue 14 blocks on the shared closed-loop step: the figures they give on the built-in SF1200,
and the issue's targets, each printed with PASS/FAIL (printed, never asserted).

Every closed-loop figure is a :meth:`Simulator.run` of an ordinary Scenario (the blocks are in
the kernel, ``_beyond_loop.py`` only builds the scenario and judges the move in degrees), so
they are the figures of ``vsatctl simulate`` with the same options.  Printed: the time-optimal
bound, the S-curve's duration against the trapezoid's, the shapers' table, the PI's frequency
figures per elevation, the closed-loop targets for the thesis loop and two new ones, the
feedhorn residual per trajectory and shaper, and the cost of each step primitive per call.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from vsatctl import load_profile
from vsatctl.analysis.frequency import analyze_frequency
from vsatctl.control import ControllerSpec
from vsatctl.control.antiwindup import AntiWindupPI, AntiWindupSpec
from vsatctl.control.feedforward import FeedForward, FeedForwardSpec
from vsatctl.control.scurve import SCurveSpec, SCurveTrajectory
from vsatctl.control.shaper import InputShaper, ShaperSpec, compare_shapers
from vsatctl.control.trajectory import TrajectorySpec, TrapezoidTrajectory
from vsatctl.plant.effects import HardwareEffects
from vsatctl.plant.time_optimal import ActuatorLimits, bang_bang
from vsatctl.sim.run.engine import Simulator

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
    Loop(16, 10, 1, "conditional", "scurve", 500, 540, 2000, 8000, "mzv", 0.05,
         label="ungoverned: FF 1 + PI 16/10 conditional + S-curve 500(540 down)/2000/8000 "
               "+ MZV"),
)  # fmt: skip


def builtin_loop(prof) -> Loop:
    """The profile's own [loop] (the SF1200's: the beyond-PI loop with its governor)."""
    lp = prof.loop
    return Loop(lp.kp, lp.ki, lp.feedforward, lp.anti_windup, lp.trajectory, lp.vmax_bits_s,
                lp.vmax_down_bits_s, lp.accel_bits_s2, lp.jerk_bits_s3, lp.shaper, lp.shaper_zeta,
                label=f"the {prof.name} profile's [loop] (PI {lp.kp:g}/{lp.ki:g}, FF "
                      f"{lp.feedforward:g}, {lp.anti_windup}, {lp.trajectory} "
                      f"{lp.vmax_bits_s:g}/{lp.accel_bits_s2:g}, governor {lp.governor_bits}, "
                      f"{lp.shaper})",
                governor_bits=lp.governor_bits,
                governor_decel=lp.governor_decel_bits_s2)  # fmt: skip


#: every hardware effect of the loop (the one-period delay included); gravity is a force of
#: the plant, judged both ways: off (as engineer F measured) and through the linkage
EFFECTS = {
    "every effect": HardwareEffects(correction=1.5, delay=True),
    "every effect + linkage gravity": HardwareEffects(correction=1.5, delay=True,
                                                      gravity="linkage"),
}  # fmt: skip
IDEAL = HardwareEffects.ideal().replace(correction=1.5)


def _mark(ok: bool) -> str:
    return "PASS" if ok else "FAIL"


def closed_loop(prof) -> None:
    """The issue's targets (band 0.05 deg) for each loop."""
    sim = Simulator(prof)
    base = {}
    for loop in (*LOOPS, builtin_loop(prof)):
        print(loop.label)
        for name, fx in EFFECTS.items():
            for a, b in ((1000, 4000), (4000, 1000)):
                m = run_move(loop, a, b, plant="nonlinear", sim=sim, effects=fx)
                ok = (m.time_ratio <= 1.10 and m.overshoot_deg <= 0.05
                      and abs(m.final_error_bits) <= 1)  # fmt: skip
                print(
                    f"  {a}->{b} nonlinear, {name}: settling_abs_s {m.settling_abs_s:.2f} "
                    f"time_optimal_s {m.time_optimal_s:.3f} time_ratio {m.time_ratio:.3f} "
                    f"(<= 1.10) overshoot {m.overshoot_deg:.3f} deg (<= 0.05) final "
                    f"{m.final_error_bits:+.0f} BITS (<= 1)  {_mark(ok)}"
                )
            ts = []
            for el in (20, 60, 110):
                b0 = float(round(float(sim.linkage.bits_from_elevation(el))))
                for d in (100, -100):
                    ts.append((el, d, run_move(loop, b0, b0 + d, sim=sim, effects=fx)))
            worst = max(t[2].settling_abs_s for t in ts)
            print(f"  100 BITS at 20/60/110 deg both ways, {name}: settling_abs_s "
                  + " ".join(f"{e}{'+' if d > 0 else '-'} {m.settling_abs_s:.2f}"
                             for e, d, m in ts)
                  + f"  (< 1.0 s)  {_mark(worst < 1.0)}")  # fmt: skip
        for name, fx in (("every effect", EFFECTS["every effect"]), ("ideal loop", IDEAL)):
            m = run_move(loop, 1000, 4000, plant="flexible", sim=sim, effects=fx)
            ref = base.setdefault(name, m)
            x = ref.feedhorn_residual_mm / m.feedhorn_residual_mm
            need = 3.0 if name == "every effect" else 50.0
            longer = m.planned_s - ref.planned_s
            verdict = "" if m is ref else (
                f"{x:.1f}x lower (>= {need:g}x), planned move {longer:+.2f} s (<= +0.4 s)  "
                f"{_mark(x >= need and longer <= 0.4)}"
            )  # fmt: skip
            print(f"  feedhorn residual, flexible plant, {name}: {m.feedhorn_residual_mm:.5f} mm "
                  f"{verdict}")  # fmt: skip


def feedhorn_by_shaper(prof) -> None:
    """Issue 14 item 6: the feedhorn residual for the trapezoid, the S-curve and each shaper
    (flexible plant, every effect, 1000 -> 4000; fast loop's S-curve 500/2000/13333)."""
    sim = Simulator(prof)
    full = EFFECTS["every effect"]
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


def done_when(prof) -> None:
    """The issue's command: simulate --from 1000 --to 4000 --feedforward 1 --anti-windup
    conditional --trajectory scurve --shaper zvd (its defaults: PI 2.4/5, S-curve 350/350/3500,
    the actuator plant, correction 1), and the same on the benchmark's conditions."""
    sim = Simulator(prof)
    loop = Loop(2.4, 5, 1, "conditional", "scurve", 350, None, 350, 3500, "zvd")
    for label, plant, fx in (
        ("CLI defaults (actuator plant, default effects)", "actuator", HardwareEffects()),
        ("nonlinear plant, every effect", "nonlinear", EFFECTS["every effect"]),
    ):
        for a, b in ((1000, 4000), (4000, 1000)):
            m = run_move(loop, a, b, plant=plant, sim=sim, effects=fx)
            print(f"  {label} {a}->{b}: settling_abs_s {m.settling_abs_s:.2f} time_optimal_s "
                  f"{m.time_optimal_s:.2f} time_ratio {m.time_ratio:.3f} overshoot "
                  f"{m.overshoot_deg:.3f} deg final {m.final_error_bits:+.0f} BITS")  # fmt: skip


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
    closed_loop(prof)
    print("feedhorn residual (max |tip deflection| over 3 s after the planned move):")
    feedhorn_by_shaper(prof)
    print("the issue's done-when command (PI 2.4/5, S-curve 350/350/3500, ZVD):")
    done_when(prof)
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
