"""Wall and CPU time of `vsatctl tune --budget 200 --seed 1 --json` (issue 15 target: <= 10 min
on the 2-core machine; a verified failure rate <= 1 % with its upper 95 % bound <= 1.5 %; a
mean time to transmit at least 30 % below the thesis loop's).  Runs the command twice as a
subprocess and checks the JSON is the same.  The machine is shared: the 1-minute load average
before and after each run is printed beside its time.  Prints the figures; asserts nothing.
Run: python benchmarks/bench_tune.py [BUDGET] [SEED]
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import time


def run(budget: str, seed: str) -> tuple[dict, str, float, float]:
    load0 = os.getloadavg()[0]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    cmd = [sys.executable, "-m", "vsatctl", "tune", "--budget", budget, "--seed", seed, "--json"]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    print(
        f"  (load average {load0:.2f} before, {os.getloadavg()[0]:.2f} after; "
        f"{os.cpu_count()} cores)"
    )
    return json.loads(out), out, wall, cpu


def main() -> None:
    budget = sys.argv[1] if len(sys.argv) > 1 else "200"
    seed = sys.argv[2] if len(sys.argv) > 2 else "1"
    d, text, wall, cpu = run(budget, seed)
    b = d["baseline"]
    lo, hi = d["failure_rate_ci95"]
    print(
        f"tune --budget {budget} --seed {seed}: {wall:.1f} s wall, {cpu:.1f} s CPU "
        f"(target <= 600 s wall on 2 cores)"
    )
    print(f"  winner (trial {d['winner_trial']}): {d['label']}")
    for t in d["trials"][:2]:  # the seeds: the thesis's loop, the beyond-PI loop
        print(
            f"  seed trial {t['number']}: {t['label']}: {t['objective_s']:.3f} s, "
            f"{100 * t['failure_rate']:.2f} % on the tuning sample"
        )
    print(
        f"  verified on {d['verify_n']}: failure rate {100 * d['failure_rate']:.3f} % "
        f"[95 % Wilson {100 * lo:.3f}, {100 * hi:.3f}] (targets <= 1 %, upper <= 1.5 %)"
    )
    print(
        f"  mean time to transmit {d['objective_s']:.3f} s vs thesis {b['objective_s']:.3f} s: "
        f"{d['improvement_pct']:.1f} % lower (target >= 30 %)"
    )
    print(
        f"  thesis loop on the same sample: {100 * b['failure_rate']:.2f} % "
        f"[{100 * b['failure_rate_ci95'][0]:.2f}, {100 * b['failure_rate_ci95'][1]:.2f}]"
    )
    print(f"  by spec (tuned): {d['by_spec']}; windup runs: {d['windup']}")
    print(
        f"  feasible trials: {sum(t['feasible'] for t in d['trials'])} of {len(d['trials'])}; "
        f"Pareto points: {len(d['pareto'])}"
    )
    _, text2, wall2, _ = run(budget, seed)
    print(f"  second run: {wall2:.1f} s wall; same JSON: {text2 == text}")


if __name__ == "__main__":
    main()
