"""Whole-process time of `vsatctl --help` (issue 12 target: <= 0.3 s), median of 7 runs."""

from __future__ import annotations

import statistics
import subprocess
import sys
import time


def main(n: int = 7) -> None:
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "vsatctl", "--help"], capture_output=True, check=True)
        times.append(time.perf_counter() - t0)
    base = []
    for _ in range(n):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", "pass"], check=True)
        base.append(time.perf_counter() - t0)
    print(f"vsatctl --help: median {statistics.median(times):.3f} s (target <= 0.3 s)")
    print(f"python -c pass: median {statistics.median(base):.3f} s")


if __name__ == "__main__":
    main()
