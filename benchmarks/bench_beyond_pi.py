"""Issue 14 blocks: the figures they give on the built-in SF1200 (printed, never asserted).

Partial until the blocks are wired into the shared closed-loop step (issue 12): the closed-loop
targets (settling within 1.10 x the time-optimal bound, feedhorn residual, Monte-Carlo failures)
need the kernel.  Printed here: the time-optimal bound of the benchmark move, the S-curve's
duration against the trapezoid's, the shapers' table, the PI's frequency figures per
elevation, and the cost of each step primitive per call.
"""

from __future__ import annotations

import time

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


def _per_call(fn, n=20000):
    fn()
    t = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t) / n * 1e6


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
