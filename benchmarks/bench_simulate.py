"""Wall time of one 15-s large move (1000 -> 4000 BITS, PI + trapezoid) with all effects on.

Issue 3 target: <= 50 ms.  Prints figures; asserts nothing (shared, noisy machines).
Run: python benchmarks/bench_simulate.py
"""

from __future__ import annotations

import statistics
import time

from vsatctl.control import ControllerSpec, TrajectorySpec
from vsatctl.plant import Disturbances, HardwareEffects
from vsatctl.sim import Scenario, Simulator


def main(repeats: int = 20) -> None:
    sim = Simulator()
    effects = HardwareEffects(correction=1.5, delay=True, gravity="linkage")
    for plant in ("actuator", "linearized", "nonlinear", "flexible"):
        sc = Scenario(
            1000,
            4000,
            ControllerSpec("pi", kp=2.4, ki=5, acc_limit=2500),
            TrajectorySpec(350, 350),
            plant=plant,
            effects=effects,
            disturbances=Disturbances(wind_m_s=7.0, load_kg=7.0, load_at="feedhorn"),
            duration_s=15.0,
        )
        sim.run(sc)  # warm-up
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            r = sim.run(sc)
            times.append(time.perf_counter() - t0)
        print(
            f"{plant:10s} 15-s move, all effects: median {statistics.median(times) * 1e3:7.2f} ms"
            f"  (min {min(times) * 1e3:6.2f} ms, {len(r.time_s)} controller steps, "
            f"overshoot {r.metrics.overshoot_pct:.2f} %, final {r.metrics.final_bits:g} BITS)"
        )


if __name__ == "__main__":
    main()
