"""Wall time of the full design report on the built-in SF1200 profile (issue 9 target: <= 60 s
on the 2-core machine).  Prints the total and the time of each section; asserts nothing.
Run: python benchmarks/bench_report.py [OUT_DIR]
"""

from __future__ import annotations

import sys
import tempfile
import time

from vsatctl.report import build_report


def main() -> None:
    out = sys.argv[1] if len(sys.argv) > 1 else tempfile.mkdtemp(prefix="vsatctl-report-")
    t0 = time.perf_counter()
    res = build_report(out)
    total = time.perf_counter() - t0
    print(
        f"report: {total:.1f} s wall ({res.n_figures} figures, {res.n_tables} tables) "
        f"-> {res.index_html}"
    )
    for key, s in sorted(res.section_seconds.items(), key=lambda kv: -kv[1]):
        print(f"  {key:15s} {s:6.2f} s")


if __name__ == "__main__":
    main()
