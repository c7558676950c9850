"""The jerk-limited S-curve and the shaped feed-forward in the generated firmware (issue 16 with
the issue-14 loop): integers derived from the profile, the C against the Python fixed-point
blocks (SIL, >= 100 000 periods per configuration), the build within the ATmega64 budget
without warnings, and the loop on the emulated AVR (PIL) bit for bit."""

from __future__ import annotations

import re
import subprocess

import numpy as np
import pytest

from vsatctl import load_profile
from vsatctl.errors import ConfigError
from vsatctl.firmware import sil, sil_beyond
from vsatctl.firmware.params import firmware_loop
from vsatctl.firmware.toolchain import BudgetError, ToolchainError, avr_tools, host_cc, simavr_flags

try:
    host_cc()
except ToolchainError as exc:  # pragma: no cover - depends on the machine
    pytest.skip(str(exc), allow_module_level=True)

#: the loop the project makes the built-in default (issue 14's targets): PI 16/10 with
#: feed-forward and conditional integration, the S-curve 500 (460 down) / 2000 / 8000 and the
#: MZV shaper for the profile's feedhorn mode, nonlinear plant
ISSUE14_LOOP = {
    "controller": "pi", "kp": 16.0, "ki": 10.0, "feedforward": 1.0,
    "anti_windup": "conditional", "trajectory": "scurve", "vmax_bits_s": 500.0,
    "vmax_down_bits_s": 460.0, "accel_bits_s2": 2000.0, "jerk_bits_s3": 8000.0,
    "shaper": "mzv", "shaper_zeta": 0.05, "correction": 1.5, "plant": "nonlinear",
}  # fmt: skip


@pytest.fixture(scope="module")
def loop_profile(profile):
    return profile.replace(loop=ISSUE14_LOOP)


@pytest.fixture(scope="module")
def fl(loop_profile):
    return firmware_loop(loop_profile)


@pytest.fixture(scope="module")
def lib(fl):
    return sil.core_library(fl)


def test_the_loop_s_integers(fl):
    sc = fl.scurve
    assert fl.traj is None and fl.traj_kind == 2
    # 0.01 counts/s: 500, 460 BITS/s; A T = 2000 x 0.01 = 20 BITS/s a period; N = ceil(A/(J T))
    # = ceil(2000 / 80) = 25; at 100 Hz a period's step is the speed (1e-4 count per
    # 0.01 counts/s); v = dS 100^3 / (1e4 25) = 4 dS, a = ddS 100^4 / (1e4 25) = 400 ddS
    assert (sc.vmax_up, sc.vmax_down, sc.at, sc.n, sc.step) == (50_000, 46_000, 2000, 25, 1)
    assert (sc.v_num, sc.v_den, sc.a_num, sc.a_den, sc.sum_bits) == (4, 1, 400, 1, 32)
    # MZV for the feedhorn's 16 rad/s at T = 0.01 s: taps over 0..30 periods, sized exactly
    assert fl.shaper.kind == "mzv" and fl.shaper_taps[0] == 0 and fl.shaper_taps[-1] == 30
    assert sum(fl.shaper_amps) == fl.scale
    assert fl.beyond.ff_gain == 100 and fl.beyond.aw_mode == 2


def test_firmware_refusals_are_one_clear_error(loop_profile):
    with pytest.raises(ConfigError, match="S-curve needs a control rate that divides 100 Hz"):
        firmware_loop(loop_profile.replace(controller={"period_s": 1 / 40}))
    huge = {"vmax_bits_s": 1e5, "accel_bits_s2": 1.0, "jerk_bits_s3": 100.0}
    with pytest.raises(ConfigError, match="32-bit shaped feed-forward"):
        firmware_loop(loop_profile.replace(loop=huge))
    with pytest.raises(ConfigError, match="S-curve limits too large"):
        firmware_loop(loop_profile.replace(loop={**huge, "feedforward": 0.0}))


def test_sil_of_the_s_curves_100k_periods_each_bit_exact(loop_profile):
    """The loop's S-curve (its stop sums and break-point search without division, N = 25) and
    the thesis-limit one (V / A T = 100 > 40: divisions and the integer square root), random,
    short and at-the-limit moves, retargets mid-move (reversals) and stops: the desired
    position, the velocity and acceleration handed to the feed-forward and done, every
    period."""
    # with the following-error governor fed a lead that crosses its limit both ways (the
    # loop's 40-BITS one, and one that fires on any lead over 0.5 BIT)
    rows = sil_beyond.compare_scurves(loop_profile, np.random.default_rng(21), 100_000)
    names = [r[0] for r in rows]
    assert len(rows) == 3 and any("governor 0.5/5000" in n for n in names), names
    for name, vectors, mism, first, _ in rows:
        assert vectors >= 100_000, name
        assert mism == 0 and first is None, (name, first)
    thesis = next(r for r in rows if "V=350/350" in r[0])
    assert thesis[4] > 0  # the references reach exact halves (rounded away by both)


def test_sil_reports_an_s_curve_off_by_a_hundredth(fl, lib, monkeypatch):
    """The comparison can fail: a Python S-curve 0.01 BIT high mismatches every period."""
    from vsatctl.control.scurve import SCurveTrajectory

    real = SCurveTrajectory.step
    monkeypatch.setattr(SCurveTrajectory, "step", lambda self, lag=0.0: real(self, lag) + 0.01)
    name, vectors, mism, first, _ = sil_beyond.compare_scurve(
        lib, fl, np.random.default_rng(1), 3000
    )
    assert mism == vectors and first["desired_python"] == pytest.approx(first["desired_c"] + 0.01)


def test_sil_of_the_shaped_velocity_and_acceleration_bit_exact(profile):
    row = sil_beyond.compare_shaper_signal(profile, np.random.default_rng(22), 100_000)
    name, vectors, mism, first, halves = row
    assert vectors >= 100_000 and mism == 0 and first is None, first
    assert halves > 0


def test_the_stop_brakes_to_a_whole_count_ahead(fl, lib):
    """A stop while cruising up: the C S-curve retargets to the nearest whole count its inner
    generator can stop at (ahead of it) and comes to rest there without reversing."""
    n = 1500
    op = np.zeros(n, dtype=np.uint8)
    op[0], op[300] = 1, 3
    out, v, _, done = sil.c_scurve(lib, fl.scurve.flat(), op, np.full(n, 1000),
                                   np.full(n, 4000))  # fmt: skip
    assert done[-1] and out[-1] % fl.q == 0
    assert out[299] < out[-1] < 4000 * fl.q
    assert np.diff(out).min() >= 0 and v.min() >= 0


def _needs_avr():
    try:
        avr_tools()
    except ToolchainError as exc:  # pragma: no cover - depends on the machine
        pytest.skip(str(exc))


def test_the_loop_builds_within_budget_without_warnings(fl, tmp_path):
    _needs_avr()
    from vsatctl.firmware.build import build

    res = build(fl, tmp_path)  # -Wall -Wextra -Werror
    assert res.warnings == 0
    assert res.flash_bytes <= 32 * 1024 and res.ram_bytes <= 2048
    syms = subprocess.run(["avr-nm", str(res.elf)], capture_output=True, text=True).stdout
    assert not re.search(r"\b(__addsf3|__mulsf3|__divsf3|__fixsfsi|malloc)\b", syms)
    # the loop parameters live in flash; the S-curve window and three shaper histories in RAM
    assert "vsat_scurve_step" in syms and "vsat_shaper_step_signal" in syms
    assert "vsat_traj_step" not in syms  # the trapezoid is left out


def test_a_build_over_the_ram_budget_fails_clearly(loop_profile, tmp_path):
    _needs_avr()
    from vsatctl.firmware.build import build

    tight = loop_profile.replace(firmware={"ram_budget_bytes": 800})
    with pytest.raises(BudgetError, match=r"RAM \d+ B > budget 800 B"):
        build(firmware_loop(tight), tmp_path)


@pytest.mark.parametrize("start,target", [(1000, 4000), (1000, 1100), (4000, 1000)])
def test_pil_of_the_loop_bit_exact_within_budget(loop_profile, start, target, tmp_path):
    """The benchmark move, a 100-BITS move and the move down with the issue-14 loop on the
    emulated AVR: identical to `simulate --fixed-point` of the same loop over the whole move,
    within the CPU, flash and RAM budgets."""
    _needs_avr()
    try:
        simavr_flags()
    except ToolchainError as exc:  # pragma: no cover - depends on the machine
        pytest.skip(str(exc))
    from vsatctl.firmware.pil import run_pil

    d = run_pil(loop_profile, start, target, out_dir=tmp_path).to_dict()
    assert d["max_abs_diff_bits"] == 0 and d["max_abs_diff_u_bits"] == 0
    assert d["max_abs_diff_u_vs_host_core_bits"] == 0 and d["first_divergence"] is None
    assert "S-curve" in d["scenario"] and "MZV shaper" in d["scenario"] and "FF=1" in d["scenario"]
    assert d["metrics"]["final_bits"] == target
    assert d["cpu_load_pct"] < 10 and d["flash_bytes"] <= 32768 and d["ram_bytes"] <= 2048
    assert d["ram_with_stack_bytes"] < 4096


def test_pil_with_the_governor_firing_bit_exact(loop_profile, tmp_path):
    """The following-error governor on the emulated AVR: at a 0.5-BIT lead it fires through
    the benchmark move (the plan slows: the move differs from the ungoverned one), and the
    firmware still equals `simulate --fixed-point` period for period."""
    _needs_avr()
    try:
        simavr_flags()
    except ToolchainError as exc:  # pragma: no cover - depends on the machine
        pytest.skip(str(exc))
    from vsatctl.firmware.pil import run_pil

    # planned past the top speed (560 BITS/s, no margin) the drive lags the plan: the
    # governor fires
    fast = {"vmax_bits_s": 560.0, "speed_margin": None}
    tight = loop_profile.replace(loop={"governor_bits": 0.5, "governor_decel_bits_s2": 5000.0,
                                       **fast})  # fmt: skip
    d = run_pil(tight, 1000, 4000, out_dir=tmp_path / "tight").to_dict()
    assert d["max_abs_diff_bits"] == 0 and d["max_abs_diff_u_bits"] == 0
    assert d["first_divergence"] is None and d["metrics"]["final_bits"] == 4000
    loose = loop_profile.replace(loop={"governor_bits": 200.0, "governor_decel_bits_s2": 200.0,
                                       **fast})  # fmt: skip
    free = run_pil(loose, 1000, 4000, out_dir=tmp_path / "free").to_dict()
    assert d["metrics"]["settling_time_s"] != free["metrics"]["settling_time_s"]
    assert d["cpu_load_pct"] < 10


def test_a_new_target_mid_move_continues_the_s_curve(loop_profile, tmp_path):
    """On the emulated controller a new target while the S-curve moves retargets it (no reset
    to rest): the reference (telemetry) reverses from cruising up to 2000 with its speed and
    acceleration within the limits every period, and arrives."""
    _needs_avr()
    try:
        simavr_flags()
    except ToolchainError as exc:  # pragma: no cover - depends on the machine
        pytest.skip(str(exc))
    from vsatctl.firmware.emulator import Emulator
    from vsatctl.firmware.faults_params import SERVICE_KEY
    from vsatctl.firmware.wire import FIELD_NAMES, FrameDecoder

    with Emulator(loop_profile, start_bits=1000, out_dir=tmp_path) as emu:
        emu.send(b"XS%d\nXT1\n" % SERVICE_KEY)  # telemetry: in the service mode only
        emu.send(b"XG4000\n")
        data = emu.run_for(2.0)
        emu.send(b"XG2000\n")  # while cruising up at ~500 BITS/s
        data += emu.run_for(8.0)
        q = emu.fl.q
    frames = FrameDecoder().feed(data)
    desired = np.array([f[FIELD_NAMES.index("desired_q")] for f in frames]) / q
    target = np.array([f[FIELD_NAMES.index("target")] for f in frames])
    moving = np.flatnonzero(target == 4000)
    assert len(moving) > 100 and target[-1] == 2000
    step = np.diff(desired[moving[0] :])
    # |v| <= 500 BITS/s: 5 BITS a period; |a| <= 2000 BITS/s^2: 0.2 BITS a period^2 (each
    # reference rounded to 0.01 BIT: +0.02 on a step, +0.04 on its change); a reset to rest at
    # the reversal would change the step by ~5 BITS at once
    assert np.abs(step).max() <= 5.0 + 0.02
    assert np.abs(np.diff(step)).max() <= 0.2 + 0.04
    assert desired.max() < 4000 and desired[-1] == 2000


def test_pil_s_compared_with_command_is_the_same_scenario(loop_profile):
    """`firmware pil` prints the `vsatctl simulate` command of its comparison: with the
    profile's [loop] as simulate's defaults it must build the very scenario the PIL ran."""
    import dataclasses

    from vsatctl.firmware.pil import pil_scenario
    from vsatctl.kinematics import ElevationLinkage
    from vsatctl.sim.run.options import scenario_from_options

    opts = {"from": 1000, "to": 1100, "duration": 15.0, "fixed_point": True}
    cli = scenario_from_options(opts, ElevationLinkage(loop_profile))
    pil = pil_scenario(firmware_loop(loop_profile), 1000, 1100, 15.0)
    fields = [f.name for f in dataclasses.fields(cli) if f.name != "label"]
    diff = {n: (getattr(cli, n), getattr(pil, n)) for n in fields
            if n != "shaper" and getattr(cli, n) != getattr(pil, n)}  # fmt: skip
    assert not diff
    assert dataclasses.replace(cli.shaper, fixed_point=True) == pil.shaper


def test_pil_finds_a_speed_cap_one_unit_off(tmp_path, monkeypatch):
    """The comparison can fail: the C's cap coefficient one 0.01 below the simulator's (the
    profile's own capped loop, 4000 -> 1000) diverges within the move (measured: period 27,
    17 BITS apart)."""
    _needs_avr()
    try:
        simavr_flags()
    except ToolchainError as exc:  # pragma: no cover - depends on the machine
        pytest.skip(str(exc))
    import dataclasses

    import vsatctl.firmware.params as params
    from vsatctl.firmware.pil import run_pil

    real = params._speed_capped

    def off(sc, *args):
        out = real(sc, *args)
        return dataclasses.replace(out, cap_k=out.cap_k - 1)

    monkeypatch.setattr(params, "_speed_capped", off)
    d = run_pil(load_profile(), 4000, 1000, out_dir=tmp_path).to_dict()
    assert d["max_abs_diff_bits"] > 0 and d["first_divergence"] is not None
