"""The firmware's fault handling (issue 26): the detector (vsat_faults.c) compiled on the host
against its bounds, derived from the profile; the latched safe state, the watchdog, the reset
cause, the service mode and the status queries on the emulated MCU; the fault-injection suite
(`vsatctl firmware faults`) and its judgement shown failing on an undetectable fault."""

from __future__ import annotations

import ctypes
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from vsatctl.firmware import faults as fsuite
from vsatctl.firmware.faults_params import CODE_OF, SERVICE_KEY, fault_params
from vsatctl.firmware.generate import generate
from vsatctl.firmware.params import firmware_loop
from vsatctl.firmware.toolchain import ToolchainError, avr_tools, host_cc, simavr_flags

SRC = str(Path(__file__).resolve().parents[1] / "src")


def _needs_sim():
    try:
        avr_tools()
        simavr_flags()
    except ToolchainError as exc:  # pragma: no cover - depends on the machine
        pytest.skip(str(exc))


# --- the bounds, from the profile -------------------------------------------------------------
def test_fault_bounds_follow_from_the_profile(profile):
    fl = firmware_loop(profile)
    f = fault_params(fl)
    # SPEC 10: the hardware reaches 1.5 x c u_max = 574 counts/s: 6 a period, + 2 x 3 noise + 1
    assert f.rate_step == 13 and f.noise_peak == 3
    assert f.u_hard == 143  # dead zone 30 + (255 - 30) / 2
    assert (f.stall_periods, f.stall_band) == (15, 8)
    assert (f.limit_lo, f.limit_hi) == (fl.limit_lo - 5, fl.limit_hi + 5)
    assert f.lock_counts == 8131 and f.limit_hi < f.lock_counts - 50  # SPEC 3: lock 0.2017 m
    assert f.following_max == 400 and f.open_timeout_periods == 1000
    assert f.service_timeout_periods == 12000 and f.kp_max_x100 == 12750
    noisy = profile.replace(sensor={"noise_counts_sigma": 2.0})
    fn = fault_params(firmware_loop(noisy))
    assert fn.rate_step == 6 + 2 * 12 + 1 and fn.stall_band == 26
    assert fn.stall_periods == 36  # the window grows until the model travels 2 x 26 counts


def test_the_generated_header_carries_each_bound_with_its_source(profile, tmp_path):
    generate(firmware_loop(profile), tmp_path)
    h = (tmp_path / "vsat_config.h").read_text()
    assert "#define VSAT_FAULT_RATE_STEP 13 /* 1.5 x c 1.5 x u_max 255 = 574 counts/s" in h
    assert "#define VSAT_FAULT_LOCK 8131 /* lock stroke 0.2017 m" in h
    assert "following_error_max_bits = 400" in h and "VSAT_SERVICE_KEY 2626L" in h


# --- the detector on the host -----------------------------------------------------------------
class Faults(ctypes.Structure):
    _fields_ = [("code", ctypes.c_uint8), ("have_last", ctypes.c_uint8),
                ("last", ctypes.c_uint16), ("win_lo", ctypes.c_uint16),
                ("win_hi", ctypes.c_uint16), ("hard_periods", ctypes.c_uint8)]  # fmt: skip


class Drive(ctypes.Structure):
    _fields_ = [("u", ctypes.c_int16), ("desired_q", ctypes.c_int32),
                ("position_q", ctypes.c_int32), ("closed", ctypes.c_uint8),
                ("has_traj", ctypes.c_uint8), ("open_loop", ctypes.c_uint8),
                ("open_age", ctypes.c_uint16)]  # fmt: skip


@pytest.fixture(scope="module")
def det(profile, tmp_path_factory):
    d = tmp_path_factory.mktemp("faults")
    generate(firmware_loop(profile), d)
    lib = d / "libfaults.so"
    subprocess.run(
        [host_cc(), "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-shared", "-fPIC",
         "-o", str(lib), str(d / "vsat_faults.c")],
        check=True, capture_output=True,
    )  # fmt: skip
    so = ctypes.CDLL(str(lib))
    so.vsat_fault_reading.restype = so.vsat_fault_drive.restype = ctypes.c_uint8
    so.vsat_fault_reading.argtypes = [ctypes.POINTER(Faults), ctypes.c_uint16]
    so.vsat_fault_drive.argtypes = [ctypes.POINTER(Faults), ctypes.c_uint16, ctypes.POINTER(Drive)]
    return so


def _fresh(det):
    f = Faults()
    det.vsat_faults_clear(ctypes.byref(f))
    return f


def _readings(det, seq):
    f = _fresh(det)
    return [det.vsat_fault_reading(ctypes.byref(f), int(c)) for c in seq], f


def test_rails_lock_limits_and_rate(det, profile):
    fl = firmware_loop(profile)
    for bad, code in (
        (0, "sensor"),
        (8, "sensor"),
        (8183, "sensor"),
        (8191, "sensor"),
        (8131, "sensor"),
        (fl.limit_lo - 6, "limit"),
        (fl.limit_hi + 6, "limit"),
    ):
        got, _ = _readings(det, [bad])
        assert got == [CODE_OF[code]], bad
    ok, _ = _readings(det, [fl.limit_lo - 5, fl.limit_hi + 5])
    assert ok == [0, CODE_OF["rate"]]  # inside the limits; the jump between them is a rate
    # 13 counts a period is the hardware's speed plus noise; 14 is not
    assert _readings(det, [3000, 3013, 3000])[0] == [0, 0, 0]
    got, f = _readings(det, [3000, 3014, 3000, 9000])
    assert got == [0, 2, 2, 2] and f.code == 2  # latched: the first fault's code stays


def _drive(det, f, counts, **kw):
    d = Drive(**{"u": 0, "desired_q": counts * 10_000, "position_q": counts * 10_000,
                 "closed": 1, "has_traj": 1, "open_loop": 0, "open_age": 0, **kw})  # fmt: skip
    return det.vsat_fault_drive(ctypes.byref(f), counts, ctypes.byref(d))


def test_stall_window_following_error_command_and_timeout(det):
    f = _fresh(det)
    # driven hard (143) for 14 periods within 8 counts: not yet; the 15th: a stall
    assert [_drive(det, f, 3000 + (k % 9), u=143) for k in range(14)] == [0] * 14
    assert _drive(det, f, 3000, u=143) == CODE_OF["stall"]
    f = _fresh(det)  # moving 9 counts over the window, or driven at 142: never
    assert not any(_drive(det, f, 3000 + k, u=-255) for k in range(0, 200, 1))
    assert not any(_drive(det, f, 3000, u=142) for _ in range(200))
    f = _fresh(det)
    assert _drive(det, f, 3000, desired_q=3400 * 10_000) == 0
    assert _drive(det, f, 3000, desired_q=3401 * 10_000) == CODE_OF["following"]
    f = _fresh(det)  # no trajectory (P control, a bare step): no following error
    assert _drive(det, f, 3000, desired_q=4000 * 10_000, has_traj=0) == 0
    assert _drive(det, f, 3000, desired_q=20 * 10_000) == CODE_OF["command"]
    f = _fresh(det)
    assert _drive(det, f, 3000, closed=0, open_loop=1, u=100, open_age=999) == 0
    assert _drive(det, f, 3000, closed=0, open_loop=1, u=0, open_age=5000) == 0
    assert _drive(det, f, 3000, closed=0, open_loop=1, u=100, open_age=1000) == 7


# --- on the emulated MCU ----------------------------------------------------------------------
@pytest.fixture(scope="module")
def suite(profile, tmp_path_factory):
    _needs_sim()
    return fsuite.Suite(profile, tmp_path_factory.mktemp("fw"))


def _reply(b, line: bytes, periods: int = 5) -> bytes:
    b.mcu.uart_read()
    b.send(line)
    b.step(periods)
    return b.mcu.uart_read()


def test_status_queries_fault_latch_and_explicit_reset(suite):
    b = suite.bench()
    try:
        assert _reply(b, b"GS\n") == b"GS1\n" and _reply(b, b"GE\n") == b"GE1\n"
        assert _reply(b, b"XF\n") == b"XF0 R1 S0\n"  # R1: power-on (MCUCSR PORF)
        b.reading_fn = lambda t: 8191  # open wiper
        b.step(3)
        assert b.code() == "sensor" and b.mcu.drive == 0
        assert _reply(b, b"GS\n") == b"GS8\n" and _reply(b, b"GE\n") == b"GE2\n"
        assert _reply(b, b"XF\n") == b"XF1 R1 S0\n"
        b.reading_fn = None
        b.send(b"XG3000\n")  # refused while latched, even with the wiper back
        b.step(30)
        assert b.code() == "sensor" and not any(b.log["u"][-25:])
        assert b.log["flags"][-1] & 0x90 == 0x90  # fault + refused in the telemetry flags
        b.send(b"XR1\nXG3000\n")
        b.step(100)
        assert b.code() == "none" and max(b.log["u"][-90:]) > 0
    finally:
        b.close()


def test_watchdog_and_brown_out_resets_leave_the_drive_off(suite):
    for kind, code, cause in (("watchdog reset", "watchdog", b"R8"), ("brown-out", "brown-out",
                                                                      b"R4")):  # fmt: skip
        b = suite.bench()
        try:
            b.send(b"XG3000\n")
            b.step(60)
            assert b.mcu.drive != 0
            suite.inject(b, kind)
            b.step(8)
            assert b.code() == code and b.mcu.drive == 0, kind
            assert _reply(b, b"XF\n").startswith(b"XF%d " % CODE_OF[code] + cause)
        finally:
            b.close()


def test_the_service_mode_gates_xk_xp_xt_and_ends_by_itself(profile, tmp_path):
    _needs_sim()
    short = profile.replace(firmware={"service_timeout_s": 0.5})
    s = fsuite.Suite(short, tmp_path)
    b = s.bench()
    nm = avr_tools()["avr-nm"]

    def var(name, n=1):
        addr = fsuite._symbol(s.build.elf, name, nm)
        return int.from_bytes(b.mcu.peek(addr, n), "little", signed=True)

    try:
        for line in (b"XK50\n", b"XT1\n", b"XP200\n", b"XS2625\n", b"XS 2626\n"):
            b.send(line)
            b.step(3)
        assert var("kp_x100", 4) == 0 and var("telemetry_on") == 0 and var("service_on") == 0
        assert not any(b.log["u"])
        b.send(b"XS%d\nXK12751\n" % SERVICE_KEY)  # above u_max / 2 counts: refused
        b.step(3)
        assert var("service_on") == 1 and var("kp_x100", 4) == 0
        b.send(b"XK12750\nXP100\n")
        b.step(5)
        assert var("kp_x100", 4) == 12750 and b.mcu.drive == 100
        b.step(50)  # 0.5 s after the last service command: it ends, and its drive with it
        assert var("service_on") == 0 and var("kp_x100", 4) == 0 and b.mcu.drive == 0
        assert b.code() == "none"
    finally:
        b.close()


def test_injected_faults_pass_at_the_middle_of_the_move(suite):
    kinds = ["open wiper", "shorted wiper", "spike", "frozen reading", "watchdog reset",
             "brown-out", "stray bytes"]  # fmt: skip
    runs = [suite.run(k, 0.5) for k in kinds]
    for r in runs:
        assert r.passed, (r.fault, r.notes)
        assert r.code == fsuite.EXPECTED[r.fault][0]
        assert r.past_limit_counts == 0 and r.lock_margin_counts >= 50
    zero = {r.fault: r.drive_zero_ms for r in runs}
    assert zero["open wiper"] == 0 and zero["spike"] == 0  # the same period
    assert 0 < zero["watchdog reset"] <= 50  # the hung MCU's pins until the watchdog's reset


def test_the_judgement_fails_on_an_undetectable_fault(suite, monkeypatch):
    """A 4-count spike on a move of 5 counts a period stays within the rate check's 13 counts:
    no fault, so the run must fail."""
    monkeypatch.setattr(fsuite, "SPIKE_COUNTS", 4)
    r = suite.run("spike", 0.5)
    assert not r.passed and r.code == "none"


def test_no_false_trips_on_fault_free_moves_with_noise_loads_and_wind(suite):
    moves, trips = suite.no_fault()
    assert moves == 5 and trips == 0


# --- the command, out of process ----------------------------------------------------------------
def _cli(*args, timeout=900):
    env = {**os.environ, "PYTHONPATH": SRC}
    return subprocess.run([sys.executable, "-m", "vsatctl", "firmware", "faults", *args],
                          capture_output=True, text=True, timeout=timeout, env=env)  # fmt: skip


def test_cli_faults_json(tmp_path):
    _needs_sim()
    r = _cli("--only", "open wiper,brown-out", "--rest", "2", "--no-fault-free", "--json",
             "--out", str(tmp_path))  # fmt: skip
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert [f["fault"] for f in d["faults"]] == ["open wiper"] * 3 + ["brown-out"] * 3
    keys = {"fault", "at_s", "detect_ms", "drive_zero_ms", "excursion_counts",
            "past_limit_counts", "lock_margin_counts", "code", "passed"}  # fmt: skip
    assert all(keys <= set(f) and f["passed"] for f in d["faults"])
    assert d["no_fault_runs"] == {"moves": 0, "false_trips": 0} and d["rest"]["seconds"] == 2
    assert d["cpu_load_pct"] <= 10


@pytest.mark.parametrize("args", [["--only", "gremlins"], ["--rest", "-1"], ["--from", "10"]])
def test_cli_faults_bad_input_is_one_line(args, tmp_path):
    _needs_sim()
    r = _cli(*args, "--out", str(tmp_path), timeout=300)
    assert r.returncode == 2 and r.stdout == ""
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr


def test_quiet_at_rest_with_noise(suite):
    """+-3 counts of noise on the reading at rest: the in-position gate parks the drive at 0,
    no reversal, and a move afterwards runs normally."""
    r = suite.rest(10.0, noise=3)
    assert r["drive_nonzero_periods"] == 0 and r["reversals"] == 0 and r["false_trips"] == 0


def test_noise_counts_are_bounded(suite):
    b = suite.bench(seed=3)
    b.noise = 3
    r = np.array([b.reading() for _ in range(500)]) - b.true
    assert r.min() == -3 and r.max() == 3
    b.close()
