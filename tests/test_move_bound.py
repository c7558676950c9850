"""The time-optimal bound on the simulator's own plant (issue 24, item 4): gravity through the
linkage, friction and the lock, saturation.

Checked by brute force through the simulator's external-controller path
(``ClosedLoop.step(u_bits=...)``, the drive chain and the plant every move runs): a scan of
every switch period (full drive, then full reverse until the axis stops) finds no move that
comes to rest at the target sooner than the bound, and the best it finds is within a few
controller periods of it (the scan switches only on period boundaries); inputs of random
levels and switch times do no better."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vsatctl import load_profile, resolve_loop
from vsatctl.sim import Scenario, Simulator
from vsatctl.sim.run.bound import move_bound

PROFILE = load_profile()
SIM = Simulator(PROFILE)
LOOP = resolve_loop(PROFILE, options={"plant": "nonlinear", "delay": False})
T = LOOP.period_s
U = float(PROFILE.limits.u_max_bits)
#: issue 24's moves: full travel both ways, 100 BITS near the top, the benchmark move and back
MOVES = [(159, 7546), (7546, 159), (7225, 7325), (7325, 7225), (1000, 4000), (4000, 1000)]


def _scenario(start, target):
    return Scenario.from_loop(LOOP, start_bits=start, target_bits=target, duration_s=60.0)


def _open_loop(sc, levels):
    """Drive ``levels(k)`` [bits] period by period until the axis, having moved, stops;
    returns (time at rest [s], reading at rest [BITS])."""
    loop = SIM.loop(sc)
    sgn = math.copysign(1.0, sc.target_bits - sc.start_bits)
    moved = False
    for k in range(6000):
        smp = loop.step(u_bits=levels(k))
        v = smp.velocity_bits_s * sgn
        moved = moved or v > 0
        if moved and v <= 0:
            return smp.time_s, smp.position_bits
    return math.inf, math.nan


def _bang(sc, k_switch):
    sgn = math.copysign(1.0, sc.target_bits - sc.start_bits)
    return _open_loop(sc, lambda k: sgn * U if k < k_switch else -sgn * U)


def _reaches(sc, reading):
    return (reading - sc.target_bits) * math.copysign(1.0, sc.target_bits - sc.start_bits) >= -0.5


def _best_scan(sc, bound):
    """The fastest rest at (or past) the target over a scan of the switch period."""
    n = int(bound.rest_s / T) + 5
    stride = max(1, n // 40)
    coarse = [k for k in range(0, n, stride) if _reaches(sc, _bang(sc, k)[1])]
    k0 = coarse[0] if coarse else n
    fine = range(max(0, k0 - stride), k0 + 1)
    times = [t for t, y in (_bang(sc, k) for k in fine) if _reaches(sc, y)]
    return min(times)


@pytest.mark.parametrize(("start", "target"), MOVES)
def test_no_switch_period_beats_the_bound_and_the_best_is_close(start, target):
    sc = _scenario(start, target)
    bound = move_bound(sc, PROFILE)
    best = _best_scan(sc, bound)
    assert bound.rest_s <= best <= bound.rest_s + 3 * T, (bound, best)


def test_random_inputs_do_no_better():
    rng = np.random.default_rng(24)
    for start, target in [(7225, 7325), (7325, 7225), (800, 900)]:
        sc = _scenario(start, target)
        bound = move_bound(sc, PROFILE)
        sgn = math.copysign(1.0, target - start)
        for _ in range(40):
            k1 = int(rng.integers(1, int(2 * bound.rest_s / T)))
            a, b = rng.uniform(0.5, 1.0, 2)
            t, y = _open_loop(sc, lambda k, k1=k1, a=a, b=b, s=sgn: s * U * (a if k < k1 else -b))
            if _reaches(sc, y):
                assert t >= bound.rest_s, (start, target, k1, a, b, t, bound)


def test_gravity_through_the_linkage_is_in_the_bound():
    # issue 24: 7225 -> 7325 (near the top, against gravity's pull on the linkage): a
    # gravity-aware bang-bang takes 0.246 s; the first-order model said 0.263 s
    bound = move_bound(_scenario(7225, 7325), PROFILE)
    assert bound.rest_s == pytest.approx(0.246, abs=0.005)
    # up against gravity is slower than down with it over the same 100 BITS at the top
    assert move_bound(_scenario(7325, 7225), PROFILE).rest_s != bound.rest_s


def test_the_band_bound_is_shorter_and_a_move_inside_the_band_has_none():
    sc = _scenario(1000, 4000)
    b = move_bound(sc, PROFILE, band_deg=0.1)
    assert 0 < b.band_s < b.rest_s
    assert move_bound(_scenario(3000, 3002), PROFILE, band_deg=0.1).band_s == 0.0


def test_the_simulated_loop_never_beats_its_bound():
    # issue 24: `simulate --controller p --kp 10 --from 800 --to 900` reported 0.95
    sc = Scenario.from_loop(
        resolve_loop(PROFILE, base="bare", options={"controller": "p", "kp": 10.0}),
        start_bits=800, target_bits=900,
    )  # fmt: skip
    s = SIM.run(sc).summary()
    assert s["time_ratio"] >= 1.0, s
