"""Feed-forward and anti-windup in the generated firmware (issue 16 with the issue-14 blocks):
the C against an exact-integer oracle of the documented equations, against the Python
fixed-point blocks (SIL), and in closed loop on the emulated AVR (PIL) bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from vsatctl.control import ControllerSpec
from vsatctl.errors import ConfigError
from vsatctl.firmware import sil, sil_beyond
from vsatctl.firmware.params import beyond_params, firmware_loop
from vsatctl.firmware.toolchain import ToolchainError, avr_tools, host_cc, simavr_flags
from vsatctl.loop import resolve_loop

try:
    host_cc()
except ToolchainError as exc:  # pragma: no cover - depends on the machine
    pytest.skip(str(exc), allow_module_level=True)

#: the loop of the task: PI 16/10, feed-forward K = 1, conditional integration
LOOP = {"kp": 16.0, "ki": 10.0, "feedforward": 1.0, "anti_windup": "conditional"}


@pytest.fixture(scope="module")
def profile(thesis_profile):
    """These tests add the blocks one at a time to the thesis's loop (PI 2.4/5 + trapezoid)."""
    return thesis_profile


@pytest.fixture(scope="module")
def ff_profile(profile):
    return profile.replace(loop=LOOP)


@pytest.fixture(scope="module")
def fl(ff_profile):
    return firmware_loop(ff_profile)


@pytest.fixture(scope="module")
def lib(fl):
    return sil.core_library(fl)


def rdiv(num: int, den: int) -> int:
    """num/den rounded half away from zero, exactly (Python ints)."""
    m = (2 * abs(num) + den) // (2 * den)
    return m if num >= 0 else -m


def exact_dz(table, counts: int) -> int:
    """The table's dead zone at a reading: linear between breakpoints every 256 counts,
    rounded half away from zero (Python ints)."""
    r = min(counts, 256 * (len(table) - 1))
    i = min(r // 256, len(table) - 2)
    return table[i] + rdiv((table[i + 1] - table[i]) * (r - 256 * i), 256)


def exact_ff(bp, v_q: int, a_q: int, scale: int, q: int, counts: int = 2100) -> int:
    """u_ff = K (v/c + a/(c a) + dz) with the x100 integer coefficients, v and a in q, dz
    the dead zone in the direction of motion (from the table at the reading when it has one)."""
    if bp.ff_gain == 0:
        return 0
    d = v_q if v_q != 0 else a_q
    up, down = bp.ff_dz_up, bp.ff_dz_down
    if bp.ff_dz_up_table:
        up, down = exact_dz(bp.ff_dz_up_table, counts), exact_dz(bp.ff_dz_down_table, counts)
    dz = up if d > 0 else (down if d < 0 else 0)
    num = bp.ff_inv_c * v_q + bp.ff_inv_ca * a_q + dz * scale * q
    return rdiv(bp.ff_gain * num, scale * scale * q)


def exact_aw(bp, x: int, e: int, u: int, u_max: int, scale: int, q: int) -> int:
    sat = max(-u_max, min(u_max, u))
    if bp.aw_mode == 2:
        nx = x if (sat != u and e * u > 0) else x + e
    else:
        nx = x + e + rdiv(bp.aw_kt_ki * (sat - u), scale) * q
    return max(-bp.aw_limit_q, min(bp.aw_limit_q, nx))


def test_the_firmware_accepts_the_loop_and_derives_its_integers(ff_profile, fl):
    spec = resolve_loop(ff_profile).controller
    assert spec.feedforward == 1.0 and spec.anti_windup == "conditional"
    b = fl.beyond
    # SF1200: c 1.5 x correction 1.5 = 2.25 -> 1/c = 0.44, 1/(c a) = 1/45 = 0.02, dead zone
    # +30/-15 counts (profile [friction]); |Ki T x| <= 255: x <= floor(255 / 0.1) = 2550
    assert (b.ff_gain, b.ff_inv_c, b.ff_inv_ca, b.ff_dz_up, b.ff_dz_down) == (100, 44, 2, 30, -15)
    # the dead zone along the travel, whole bits every 256 counts: at 2048 and 2304 counts
    # around the measuring position 2100 the measured +30/-15 lies between them
    i = 2100 // 256
    assert b.ff_dz_up_table[i] >= 30 >= b.ff_dz_up_table[i + 1]
    assert b.ff_dz_down_table[i] >= -15 >= b.ff_dz_down_table[i + 1]
    assert b.aw_mode == 2 and b.aw_limit_q == 2550 * fl.q


def test_feedforward_c_equals_exact_integers(fl, lib):
    rng = np.random.default_rng(5)
    v, a = sil_beyond.feedforward_inputs(20_000, rng, fl.q, fl.rate_hz)
    counts = sil_beyond.feedforward_readings(len(v), rng)
    for spec in sil_beyond.feedforward_specs(fl).values():
        bp = beyond_params(fl.profile, fl.loop.effects, spec, None, fl.period_s, fl.scale, fl.q)
        assert len(bp.ff_dz_up_table) == 33  # gravity through the linkage: the table is on
        u_c = sil.c_feedforward(lib, bp.flat(), v, a, counts)
        rows = zip(v.tolist(), a.tolist(), counts.tolist(), strict=True)
        u_x = [exact_ff(bp, x, y, fl.scale, fl.q, c) for x, y, c in rows]
        assert u_c.tolist() == u_x
        assert np.count_nonzero(u_c) > len(u_c) // 2  # the vectors exercise the block


def test_antiwindup_c_equals_exact_integers(fl, lib):
    rng = np.random.default_rng(6)
    for spec in sil_beyond.antiwindup_specs(fl).values():
        bp = beyond_params(fl.profile, fl.loop.effects, spec, None, fl.period_s, fl.scale, fl.q)
        x, e, u = sil_beyond.antiwindup_inputs(20_000, rng, fl.q, 8191, bp.aw_limit_q, fl.u_max)
        x_c = sil.c_antiwindup(lib, bp.flat(), fl.u_max, x, e, u)
        x_x = [exact_aw(bp, *t, fl.u_max, fl.scale, fl.q)
               for t in zip(x.tolist(), e.tolist(), u.tolist(), strict=True)]  # fmt: skip
        assert x_c.tolist() == x_x
        held = np.count_nonzero(x_c == x)  # conditional: frozen; back-calc: pulled back
        assert 0 < held < len(x)
        assert np.any(np.abs(x_c) == bp.aw_limit_q)  # the bound |Ki T x| <= u_max reached


def test_sil_of_the_blocks_100k_vectors_each_bit_exact(fl, lib):
    rng = np.random.default_rng(9)
    rows = sil_beyond.compare_feedforward(lib, fl, rng, 100_000)
    rows += sil_beyond.compare_antiwindup(lib, fl, rng, 100_000)
    assert len(rows) == 7
    for name, vectors, mism, first, _ in rows:
        assert vectors >= 100_000, name
        assert mism == 0 and first is None, (name, first)
    halves = {name: h for name, *_, h in rows}
    assert sum(h for n, h in halves.items() if n.startswith("feed-forward")) > 0
    assert halves["anti-windup back-calculation"] > 0


def test_sil_reports_a_feedforward_off_by_one(fl, lib, monkeypatch):
    """The comparison can fail: a Python feed-forward one count high is every mismatch."""
    real = sil_beyond.feedforward_step

    def off(*args):
        return real(*args) + 1.0

    monkeypatch.setattr(sil_beyond, "feedforward_step", off)
    rows = sil_beyond.compare_feedforward(lib, fl, np.random.default_rng(1), 1000)
    assert all(m == vectors for _, vectors, m, _, _ in rows)
    assert rows[0][3]["u_python"] == rows[0][3]["u_c"] + 1


def test_sil_reports_a_dead_zone_table_entry_off_by_one(fl, lib, monkeypatch):
    """A C table one count off at one breakpoint is found, at the readings around it, moving
    up (the other direction's entry and the rest of the travel agree)."""
    from vsatctl.firmware.params import BeyondParams

    real = BeyondParams.flat

    def mutated(self):
        f = real(self)
        f[9 + 20] += 1  # the up table at 20 x 256 = 5120 counts
        return f

    monkeypatch.setattr(BeyondParams, "flat", mutated)
    rows = sil_beyond.compare_feedforward(lib, fl, np.random.default_rng(2), 20_000)
    for name, vectors, mism, first, _ in rows:
        assert 0 < mism < vectors // 10, name
        assert 4864 < first["reading_bits"] < 5376, name


def test_headroom_is_checked():
    spec = ControllerSpec("pi", kp=2.4, ki=5.0, feedforward=10.0, fixed_point=True)
    from vsatctl.control import TrajectorySpec
    from vsatctl.profile import load_profile

    prof = load_profile()
    bp = beyond_params(prof, resolve_loop(prof).effects, spec, TrajectorySpec(350, 350), 0.01,
                       100, 10_000)  # fmt: skip
    assert bp.ff_gain == 1000
    from vsatctl.control.feedforward import FeedForwardSpec

    with pytest.raises(ConfigError, match="64-bit"):
        FeedForwardSpec(gain=10.0, c_bits_per_bit_s=1e-6).check_headroom(1e5, 1e5, 0.002)


def _pil(profile, start, target, tmp_path):
    try:
        avr_tools()
        simavr_flags()
    except ToolchainError as exc:  # pragma: no cover - depends on the machine
        pytest.skip(str(exc))
    from vsatctl.firmware.pil import run_pil

    return run_pil(profile, start, target, out_dir=tmp_path).to_dict()


def test_pil_feedforward_conditional_move_bit_exact(ff_profile, tmp_path):
    """The benchmark move with PI 16/10 + feed-forward + conditional integration on the
    emulated AVR: identical to `simulate --fixed-point` of the same loop over the whole move."""
    d = _pil(ff_profile, 1000, 4000, tmp_path)
    assert d["max_abs_diff_bits"] == 0 and d["max_abs_diff_u_bits"] == 0
    assert d["max_abs_diff_u_vs_host_core_bits"] == 0 and d["first_divergence"] is None
    assert "FF=1" in d["scenario"] and "conditional" in d["scenario"]
    assert d["metrics"]["final_bits"] == 4000
    assert d["cpu_load_pct"] < 10 and d["flash_bytes"] <= 32768 and d["ram_bytes"] <= 2048


def test_pil_back_calculation_saturating_step_bit_exact(profile, tmp_path):
    """A step without trajectory saturates the drive for seconds: the back-calculation pulls
    the integral back identically on the AVR and in the simulation."""
    prof = profile.replace(loop={**LOOP, "anti_windup": "back-calculation", "trajectory": "none"})
    d = _pil(prof, 1000, 4000, tmp_path)
    assert d["max_abs_diff_bits"] == 0 and d["max_abs_diff_u_bits"] == 0
    assert d["metrics"]["peak_u_applied_bits"] == 255  # saturated
    assert d["metrics"]["final_bits"] == 4000


def test_simulate_refuses_a_fixed_point_feedforward_beyond_int64():
    """The kernel's integer grid has the firmware's headroom check: a model gain so small that
    1/c x v could overflow int64 is one clear error, not a wrapped value."""
    from vsatctl.control import TrajectorySpec
    from vsatctl.profile import load_profile
    from vsatctl.sim import Scenario, Simulator

    prof = load_profile().replace(actuator={"model_gain_c": 1e-6})
    spec = ControllerSpec("pi", kp=2.4, ki=5.0, feedforward=10.0, fixed_point=True)
    sc = Scenario(1000, 4000, controller=spec, trajectory=TrajectorySpec(1e5, 1e5))
    with pytest.raises(ConfigError, match="64-bit"):
        Simulator(prof).run(sc)


# --- the input shaper -------------------------------------------------------------------------
def test_shaper_c_equals_exact_integers_and_python(profile):
    """y = sum A_i r(k - n_i) with the x100 amplitudes (summing to 100), rounded half away to
    1/100 count: the C, an exact-integer oracle and the Python block agree on every sample."""
    fl = firmware_loop(profile.replace(loop={"shaper": "2hump-ei"}))
    assert sum(fl.shaper_amps) == fl.scale and len(fl.shaper_taps) >= 4
    lib = sil.core_library(fl)
    r, reset = sil_beyond.shaper_inputs(20_000, np.random.default_rng(4), fl.q, 8191)
    y_c = sil.c_shaper(lib, fl, r, reset).tolist()
    hist: list[int] = []
    step = fl.q // fl.scale
    for k, (x, z) in enumerate(zip(r.tolist(), reset.tolist(), strict=True)):
        if z or k == 0:
            hist = [x] * (fl.shaper_taps[-1] + 1)
        hist = [x, *hist[:-1]]  # hist[i] = r(k - i)
        num = sum(a * hist[n] for n, a in zip(fl.shaper_taps, fl.shaper_amps, strict=True))
        assert y_c[k] == rdiv(num, fl.q) * step, k


def test_sil_every_shaper_100k_references_bit_exact(profile):
    rows = sil_beyond.compare_shapers(profile, np.random.default_rng(11), 100_000)
    assert len(rows) == 5
    for name, vectors, mism, first, halves in rows:
        assert halves > 0, name  # sums landing exactly on k + 1/2 hundredths are reached
        assert vectors >= 100_000, name
        assert mism == 0 and first is None, (name, first)


def test_pil_zvd_shaped_move_bit_exact(profile, tmp_path):
    """The benchmark move with the ZVD shaper for the feedhorn mode on the emulated AVR:
    identical to the simulation of the same shaped loop (which differs from the unshaped one
    by tens of BITS mid-move, so the shaper is really in both)."""
    prof = profile.replace(loop={"shaper": "zvd"})
    d = _pil(prof, 1000, 4000, tmp_path)
    assert d["max_abs_diff_bits"] == 0 and d["max_abs_diff_u_bits"] == 0
    assert d["max_abs_diff_u_vs_host_core_bits"] == 0 and d["first_divergence"] is None
    assert d["metrics"]["final_bits"] == 4000
    assert d["cpu_load_pct"] < 10 and d["flash_bytes"] <= 32768 and d["ram_bytes"] <= 2048


def test_pil_trapezoid_feedforward_with_shaper_bit_exact(ff_profile, tmp_path):
    """The shaper with the feed-forward on the trapezoid: the trajectory's velocity and
    acceleration shaped alike (two more histories) on the AVR and in the simulation."""
    d = _pil(ff_profile.replace(loop={"shaper": "zvd"}), 1000, 4000, tmp_path)
    assert d["max_abs_diff_bits"] == 0 and d["max_abs_diff_u_bits"] == 0
    assert d["max_abs_diff_u_vs_host_core_bits"] == 0 and d["first_divergence"] is None
    assert "ZVD shaper" in d["scenario"] and "trapezoid" in d["scenario"]
    assert d["metrics"]["final_bits"] == 4000
    assert d["cpu_load_pct"] < 10 and d["flash_bytes"] <= 32768 and d["ram_bytes"] <= 2048
