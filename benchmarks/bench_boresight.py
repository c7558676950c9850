"""Issue 24: the loop judged where the beam points.  Prints, for the profile's default loop and
the thesis's, every move the issue names on the flexible plant with every effect (the delay
included, and the sensor noise) at the boresight: overshoot, residual after settling, settling
to +-0.05 deg and its ratio to the gravity-aware bound, time saturated, peak current; the plan's
speeds against the actuator's top speed along the range; then a flexible Monte-Carlo with
+-20 % actuator gain and pole spread judged at the boresight with the 95 % interval of its
failure rate; each target with PASS/FAIL (printed, never asserted).

    python benchmarks/bench_boresight.py            # 2 000 Monte-Carlo runs
    python benchmarks/bench_boresight.py --n 20000  # the issue's sweep (about 10 min on 2 cores)
"""

from __future__ import annotations

import argparse
import time

from vsatctl import load_profile, resolve_loop
from vsatctl.kinematics import ElevationLinkage
from vsatctl.sim import Scenario, Simulator
from vsatctl.sim.montecarlo.spread import Relative, SpreadSpec
from vsatctl.sim.montecarlo.sweep import run_montecarlo

BAND_DEG = 0.05
PROFILE = load_profile()
LK = ElevationLinkage(PROFILE)


def _bits(deg):
    return round(float(LK.bits_from_elevation(deg)))


def moves():
    """Issue 24's moves: (name, start, target, kind) with kind long | short | tiny."""
    out = [("1000->4000", 1000, 4000, "long"), ("4000->1000", 4000, 1000, "long"),
           ("7000->5000", 7000, 5000, "long"), ("159->7546", 159, 7546, "long"),
           ("7546->159", 7546, 159, "long")]  # fmt: skip
    for deg in (20, 60, 110):
        b = _bits(deg)
        out += [(f"{deg} deg +100", b, b + 100, "short"), (f"{deg} deg -100", b, b - 100, "short")]
    b = _bits(60)
    out += [("60 deg +5", b, b + 5, "tiny"), ("60 deg -5", b, b - 5, "tiny")]
    top = int(float(LK.bits_from_elevation(118.0)))  # inside the operating range
    out += [("118 deg -100", top, top - 100, "short")]
    return out


def run(base: str, sim: Simulator):
    opts = {"plant": "flexible", "delay": True, "noise": True}
    loop = resolve_loop(PROFILE, base=base, options=opts)
    rows = []
    for name, a, b, kind in moves():
        sc = Scenario.from_loop(loop, start_bits=a, target_bits=b)
        r = sim.run_until_settled(sc, band_deg=BAND_DEG)
        m = r.metrics
        dur = float(r.time_s[-1] + (r.time_s[1] - r.time_s[0]))
        rows.append({
            "move": name, "kind": kind,
            "os": m.boresight_overshoot_deg, "res": m.boresight_residual_deg,
            "settle": m.boresight_settling_s, "bound": r.time_optimal_band_s,
            "ratio": m.boresight_settling_s / r.time_optimal_band_s
            if r.time_optimal_band_s > 0 else float("nan"),
            "sat_pct": 100 * m.saturated_s / dur, "i_peak": m.peak_current_a,
        })  # fmt: skip
    return loop, rows


def _f(v, d=3):
    return "n/a" if v != v else f"{v:.{d}f}"


def report(label, rows):
    print(f"\n{label}")
    print(f"{'move':>14} {'OS deg':>7} {'resid deg':>9} {'settle s':>8} {'bound s':>7} "
          f"{'ratio':>6} {'sat %':>6} {'I pk A':>6}")  # fmt: skip
    for r in rows:
        print(f"{r['move']:>14} {_f(r['os']):>7} {_f(r['res']):>9} {_f(r['settle'], 2):>8} "
              f"{_f(r['bound'], 2):>7} {_f(r['ratio'], 2):>6} {_f(r['sat_pct'], 1):>6} "
              f"{_f(r['i_peak'], 2):>6}")  # fmt: skip


def verdicts(rows, thesis_rows):
    def ok(cond):
        return "PASS" if cond else "FAIL"

    os_ok = all(r["os"] <= 0.05 for r in rows if r["os"] == r["os"])
    res_ok = all(r["res"] == r["res"] and r["res"] <= 0.02 for r in rows)
    sat_ok = all(r["sat_pct"] <= 10 for r in rows)
    long_ok = all(r["ratio"] <= 1.20 for r in rows if r["kind"] == "long")
    short_ok = all(r["ratio"] <= 2.0 for r in rows if r["kind"] == "short")
    near_top = [r for r in rows if r["move"] == "118 deg -100"]
    top_ok = all(r["settle"] < 1.0 for r in near_top)
    bench = [r for r in rows if r["move"] == "1000->4000"][0]
    thesis_bench = [r for r in thesis_rows if r["move"] == "1000->4000"][0]
    print("\ntargets (default loop, boresight, flexible plant, every effect)")
    print(f"  overshoot <= 0.05 deg on every move:            {ok(os_ok)}")
    print(f"  residual after settling <= 0.02 deg:            {ok(res_ok)}")
    print(f"  saturated <= 10 % of each move:                 {ok(sat_ok)}")
    print(f"  long moves settle within 1.20 x the bound:      {ok(long_ok)}")
    print(f"  100-BITS moves within 2.0 x the bound:          {ok(short_ok)}")
    print(f"  small downward move near 118 deg in < 1 s:      {ok(top_ok)}")
    print(f"  peak current <= the thesis loop's (benchmark):  "
          f"{ok(bench['i_peak'] <= thesis_bench['i_peak'])} "
          f"({bench['i_peak']:.2f} A vs {thesis_bench['i_peak']:.2f} A)")


#: the issue's sweep: the default spread plus +-20 % on the actuator's gain and pole
SPREAD = SpreadSpec(model_gain_c=Relative(20), model_pole_a_per_s=Relative(20))


def montecarlo(loop, n):
    t = time.perf_counter()
    r = run_montecarlo(n, seed=1, controller=loop.controller, trajectory=loop.trajectory,
                       shaper=loop.shaper, plant="flexible", effects=loop.effects,
                       spread=SPREAD, profile=PROFILE)  # fmt: skip
    f = r.failures
    lo, hi = f.rate_ci95
    print(f"\nMonte-Carlo: {n} runs, flexible plant, judged at the {f.judged_at}: "
          f"{f.count} failed ({100 * f.rate:.2f} %, 95 % interval {100 * lo:.2f}..{100 * hi:.2f} %)"
          f" in {time.perf_counter() - t:.0f} s")  # fmt: skip
    print(f"  failures <= 1 % with the 95 % upper bound < 1 %: "
          f"{'PASS' if f.rate <= 0.01 and hi < 0.01 else 'FAIL'}")


def planning_margin(loop):
    """The plan's speeds against the identified model's top speed along the range."""
    import numpy as np

    from vsatctl.control.feedforward import FeedForwardSpec

    ff = FeedForwardSpec.from_profile(PROFILE, correction=loop.effects.correction,
                                      gravity=loop.effects.gravity)  # fmt: skip
    el = np.array([11.6, 20.0, 37.3, 60.0, 90.0, 105.0, 110.0, 118.0])
    up, down = ff.top_speed_bits_s(LK.bits_from_elevation(el))
    tr = loop.trajectory
    m = tr.speed_margin or 0.0
    v_up = np.minimum(tr.vmax_bits_s, (1 - m) * up)
    v_down = np.minimum(tr.vmax_down_bits_s or tr.vmax_bits_s, (1 - m) * -down)
    print(f"\nplanned speed (vmax {tr.vmax_bits_s:g}/{tr.vmax_down_bits_s:g} BITS/s, "
          f"{100 * m:g} % below the top speed) against the model's top speed "
          "c (u_max - |dead zone(x)|):")  # fmt: skip
    for e, u, d, pu, pd in zip(el, up, down, v_up, v_down, strict=True):
        print(f"  {e:6.1f} deg: up {pu:4.0f} of {u:4.0f} BITS/s ({100 * (1 - pu / u):4.1f} % "
              f"margin), down {pd:4.0f} of {-d:4.0f} ({100 * (1 - pd / -d):4.1f} %)")  # fmt: skip


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=2000, help="Monte-Carlo runs (default 2000)")
    args = ap.parse_args(argv)
    sim = Simulator(PROFILE)
    loop, rows = run("profile", sim)
    _, thesis_rows = run("thesis", sim)
    report(f"default loop: {loop.label()}", rows)
    planning_margin(loop)
    report("thesis loop (PI 2.4/5, trapezoid 350/350)", thesis_rows)
    verdicts(rows, thesis_rows)
    montecarlo(loop, args.n)


if __name__ == "__main__":
    main()
