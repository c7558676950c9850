"""Large logs through `vsatctl identify` (issue 18): time, peak memory, and agreement with a
decimated copy.

Generates, in a temporary folder:

* a 9-million-row, ~200 MB accelerometer log (2.5 h at 1 kHz): the feedhorn mode of the
  SF1200 (wd 16 rad/s, zeta 0.0133) excited once at t = 600 s, two vibration lines (13 Hz,
  24 Hz), white noise, and an unused temperature column;
* a 2-million-row open-loop PWM-150 step logged at 100 kHz (20 s; c 1.5, a 20 1/s, 0.5 BITS of
  noise, whole-BIT quantisation), and a 9-million-row one (90 s);

and a decimated copy of each (every 10th row of the accelerometer log: 100 Hz; every 100th
row of the step: 1 kHz).  Each command runs in its own process (`python -m vsatctl ... --json`)
and is timed; its peak resident memory comes from ``os.wait4``.  Targets: <= 30 s and
<= 1 GiB each, and the same result as on the decimated copy within the tolerances printed.

Run: ``PYTHONPATH=src python benchmarks/bench_large_logs.py [--keep DIR]``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
from pyarrow import csv as pacsv

TARGET_S = 30.0
TARGET_RSS_MB = 1024.0
WD, ZETA = 16.0, 0.0133  # SF1200 feedhorn (profile), rad/s and 1
C, A = 1.5, 20.0  # SF1200 actuator model (profile)


def write_csv(path: Path, columns: dict[str, np.ndarray]) -> None:
    table = pa.table(columns)
    pacsv.write_csv(table, path, write_options=pacsv.WriteOptions(quoting_style="none"))


def accel_log(n: int, dt: float, seed: int = 7) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    t = np.round(np.arange(n) * dt, 4)
    x = rng.normal(0.0, 0.01, n)
    x += 0.05 * np.sin(2 * np.pi * 13.0 * t) + 0.03 * np.sin(2 * np.pi * 24.0 * t + 1.0)
    t0 = 600.0
    m = t >= t0
    tau = t[m] - t0
    sigma = ZETA * WD / np.sqrt(1 - ZETA**2)
    x[m] += 2.0 * np.exp(-sigma * tau) * np.cos(WD * tau)
    temp = np.round(25.0 + 0.001 * np.cumsum(rng.normal(0, 1, n)) / np.sqrt(n), 2)
    return {"time_s": t, "accel": np.round(x, 6), "temp_c": temp}


def step_log(n: int, dt: float, seed: int = 11) -> dict[str, np.ndarray]:
    from vsatctl.ident import synthetic

    pre = 0.5
    log = synthetic.openloop_step_log(
        c=C,
        a_per_s=A,
        pwm_bits=150,
        dt_s=dt,
        pre_s=pre,
        duration_s=(n - 1) * dt - pre,
        noise_bits=0.5,
        seed=seed,
    )
    return {
        "time_s": np.round(log.time_s, 6),
        "position_bits": log["position_bits"],
        "u_bits": log["u_bits"],
    }


def decimated(cols: dict[str, np.ndarray], k: int) -> dict[str, np.ndarray]:
    return {name: v[::k] for name, v in cols.items()}


def generate(root: Path) -> None:
    big = accel_log(9_000_000, 1e-3)
    write_csv(root / "accel.csv", big)
    write_csv(root / "accel_dec10.csv", decimated(big, 10))
    del big
    step = step_log(2_000_000, 1e-5)
    write_csv(root / "step.csv", step)
    write_csv(root / "step_dec100.csv", decimated(step, 100))
    del step
    step = step_log(9_000_000, 1e-5)  # the issue's own case: 9 M rows (90 s at 100 kHz)
    write_csv(root / "step9m.csv", step)
    write_csv(root / "step9m_dec100.csv", decimated(step, 100))
    del step


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1] / "src")}


def run_measured(args: list[str]) -> tuple[dict, float, float]:
    """As :func:`run`, but with the peak RSS of this very process (wait4 before reaping)."""
    env = _env()
    out_f = tempfile.TemporaryFile()
    err_f = tempfile.TemporaryFile()
    t0 = time.perf_counter()
    p = subprocess.Popen(
        [sys.executable, "-m", "vsatctl", *args, "--json"], stdout=out_f, stderr=err_f, env=env
    )
    _, status, usage = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t0
    p.returncode = os.waitstatus_to_exitcode(status)
    out_f.seek(0)
    err_f.seek(0)
    if p.returncode != 0:
        raise SystemExit(f"vsatctl {' '.join(args)} failed: {err_f.read().decode().strip()}")
    return json.loads(out_f.read()), wall, usage.ru_maxrss / 1024


def near(peaks, f):
    peaks = np.asarray(peaks)
    return float(peaks[np.argmin(np.abs(peaks - f))]) if peaks.size else float("nan")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--keep", type=Path, help="generate the logs here and keep them")
    ap.add_argument("--generate", type=Path, help=argparse.SUPPRESS)
    opts = ap.parse_args()
    if opts.generate is not None:
        generate(opts.generate)
        return 0
    tmp = tempfile.TemporaryDirectory() if opts.keep is None else None
    root = Path(tmp.name) if tmp else opts.keep
    root.mkdir(parents=True, exist_ok=True)

    t0 = time.perf_counter()
    # in a child process: Linux carries a process's peak RSS over fork and exec, so the
    # parent must stay small for the commands' figures to be their own
    subprocess.run([sys.executable, __file__, "--generate", str(root)], check=True, env=_env())
    print(f"generated the logs in {time.perf_counter() - t0:.1f} s in {root}")
    for f in sorted(p.name for p in root.glob("*.csv")):
        p = root / f
        rows = sum(1 for _ in open(p, "rb")) - 1 if p.stat().st_size < 5e7 else None
        print(f"  {f:18s} {p.stat().st_size / 1e6:7.1f} MB" + (f", {rows} rows" if rows else ""))

    rows = []
    checks = []

    # spectrum
    sp, t_sp, m_sp = run_measured(
        ["identify", "spectrum", str(root / "accel.csv"), "--column", "accel"]
    )
    sd, _, _ = run_measured(
        ["identify", "spectrum", str(root / "accel_dec10.csv"), "--column", "accel"]
    )
    rows.append(("identify spectrum", "9 000 000", t_sp, m_sp))
    tol_hz = 0.01
    for f in (13.0, 24.0):
        a, b = near(sp["peaks_hz"], f), near(sd["peaks_hz"], f)
        checks.append((f"spectrum peak near {f:g} Hz", a, b, abs(a - b), tol_hz, "Hz"))
    checks.append(
        (
            "suggested cutoff",
            sp["suggested_cutoff_hz"],
            sd["suggested_cutoff_hz"],
            abs(sp["suggested_cutoff_hz"] - sd["suggested_cutoff_hz"]),
            tol_hz,
            "Hz",
        )
    )

    # mode
    mo, t_mo, m_mo = run_measured(
        ["identify", "mode", str(root / "accel.csv"), "--column", "accel"]
    )
    md, _, _ = run_measured(
        ["identify", "mode", str(root / "accel_dec10.csv"), "--column", "accel"]
    )
    rows.append(("identify mode", "9 000 000", t_mo, m_mo))
    checks.append(
        (
            "mode wd [rad/s]",
            mo["wd_rad_s"],
            md["wd_rad_s"],
            abs(mo["wd_rad_s"] / md["wd_rad_s"] - 1),
            1e-3,
            "rel",
        )
    )
    checks.append(
        ("mode zeta", mo["zeta"], md["zeta"], abs(mo["zeta"] / md["zeta"] - 1), 0.01, "rel")
    )

    # open loop
    ol, t_ol, m_ol = run_measured(["identify", "openloop", str(root / "step.csv")])
    od, _, _ = run_measured(["identify", "openloop", str(root / "step_dec100.csv")])
    rows.append(("identify openloop", "2 000 000", t_ol, m_ol))
    checks.append(("openloop c", ol["c"], od["c"], abs(ol["c"] / od["c"] - 1), 2e-3, "rel"))
    checks.append(("openloop a [1/s]", ol["a"], od["a"], abs(ol["a"] / od["a"] - 1), 0.005, "rel"))

    o9, t_o9, m_o9 = run_measured(["identify", "openloop", str(root / "step9m.csv")])
    d9, _, _ = run_measured(["identify", "openloop", str(root / "step9m_dec100.csv")])
    rows.append(("identify openloop", "9 000 000", t_o9, m_o9))
    checks.append(("openloop 9 M c", o9["c"], d9["c"], abs(o9["c"] / d9["c"] - 1), 2e-3, "rel"))
    checks.append(
        ("openloop 9 M a [1/s]", o9["a"], d9["a"], abs(o9["a"] / d9["a"] - 1), 0.005, "rel")
    )

    print()
    print(f"{'command':20s} {'rows':>10s} {'time s':>8s} {'peak RSS MiB':>13s}  target")
    ok = True
    for name, n, t, m in rows:
        met = t <= TARGET_S and m <= TARGET_RSS_MB
        ok &= met
        print(f"{name:20s} {n:>10s} {t:8.2f} {m:13.0f}  {'met' if met else 'MISSED'}")
    print()
    print(
        f"{'result':26s} {'full log':>12s} {'decimated':>12s} {'difference':>11s} "
        f"{'tolerance':>10s}"
    )
    for name, a, b, diff, tol, unit in checks:
        met = diff <= tol
        ok &= met
        print(
            f"{name:26s} {a:12.6g} {b:12.6g} {diff:11.3g} {tol:9.3g} {unit:3s}"
            f" {'ok' if met else 'MISSED'}"
        )
    print(
        f"\ntruth: wd {WD:g} rad/s, zeta {ZETA:g}; c {C:g}, a {A:g} 1/s; "
        f"openloop 95 % CI of a (full log): {ol['ci95']['a'][0]:.5g} .. {ol['ci95']['a'][1]:.5g}"
    )
    print("all targets met" if ok else "SOME TARGETS MISSED")
    if tmp:
        tmp.cleanup()
    return 0


if __name__ == "__main__":
    sys.exit(main())
