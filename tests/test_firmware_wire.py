"""The firmware on the wire: EasyComm II as Hamlib's backend 202 speaks it, driven by the real
``rotctl -m 202`` through ``vsatctl firmware run --pty``; the kinematics tables against
``vsatctl kinematics``; a 10 000-line fuzz of the serial parser with the loop on time."""

from __future__ import annotations

import ctypes
import os
import random
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from vsatctl.firmware import kintable
from vsatctl.firmware.emulator import Emulator, open_pty, serve_pty
from vsatctl.firmware.generate import generate
from vsatctl.firmware.params import firmware_loop
from vsatctl.firmware.toolchain import ToolchainError, avr_tools, host_cc, simavr_flags
from vsatctl.firmware.wire import FRAME_BYTES, FrameDecoder, encode_frame
from vsatctl.kinematics import ElevationLinkage
from vsatctl.loop import resolve_loop

try:
    avr_tools()
    simavr_flags()
except ToolchainError as exc:  # pragma: no cover - depends on the machine
    pytest.skip(str(exc), allow_module_level=True)

ROTCTL = shutil.which("rotctl")
needs_rotctl = pytest.mark.skipif(
    ROTCTL is None,
    reason="Hamlib's rotctl not found (apt-get install libhamlib-utils; CI installs it)",
)
SRC = str(Path(__file__).resolve().parents[1] / "src")


# --- kinematics tables: the C on the host against ElevationLinkage ------------------------
@pytest.fixture(scope="module")
def kin_lib(profile, tmp_path_factory):
    d = tmp_path_factory.mktemp("kin")
    generate(firmware_loop(profile), d)
    lib = d / "libkin.so"
    subprocess.run(
        [host_cc(), "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-shared", "-fPIC",
         "-o", str(lib), str(d / "vsat_kin.c"), str(d / "vsat_tables.c")],
        check=True, capture_output=True,
    )  # fmt: skip
    so = ctypes.CDLL(str(lib))
    so.vsat_counts_from_el.argtypes = [ctypes.c_int32]
    so.vsat_counts_from_el.restype = ctypes.c_int16
    so.vsat_el_from_counts.argtypes = [ctypes.c_uint16]
    so.vsat_el_from_counts.restype = ctypes.c_int32
    so.vsat_el_in_range.argtypes = [ctypes.c_int32]
    so.vsat_el_in_range.restype = ctypes.c_uint8
    return so


def test_elevation_to_counts_within_0_01_deg_of_vsatctl_kinematics(profile, kin_lib):
    lk = ElevationLinkage(profile)
    t = kintable.kin_tables(lk, profile.sensor.adc_resolution_bits)
    mdeg = np.arange(t.el_min_mdeg, t.el_max_mdeg + 1, 13)
    c_counts = np.array([kin_lib.vsat_counts_from_el(int(m)) for m in mdeg])
    # the Python oracle computes the same integers
    np.testing.assert_array_equal(c_counts, kintable.counts_from_el(t, mdeg))
    # interpolation before rounding: within the stated 0.01 deg (measured ~0.004 deg)
    assert t.forward_err_deg <= 0.01
    exact = np.asarray(lk.bits_from_elevation(mdeg / 1000.0), dtype=float)
    # the commanded whole count is the nearest count of the exact stroke, except within the
    # table's error (<= 0.004 deg, a quarter count at most) of a half count
    diff = c_counts - np.round(exact)
    assert np.max(np.abs(diff)) <= 1
    assert np.mean(diff == 0) > 0.9
    assert np.max(np.abs(c_counts - exact)) <= 0.5 + 0.3
    # and its elevation is within half a count of the target (the 13-bit sensor's limit)
    got_deg = lk.elevation_from_bits(c_counts.astype(float), limits="mechanical")
    slope = np.abs(np.gradient(mdeg / 1000.0, exact))
    assert np.all(np.abs(got_deg - mdeg / 1000.0) <= 0.5 * slope * 1.05 + 0.01)


def test_counts_to_elevation_within_0_01_deg_over_the_operating_range(profile, kin_lib):
    lk = ElevationLinkage(profile)
    fl = firmware_loop(profile)
    counts = np.arange(fl.limit_lo, fl.limit_hi + 1)
    c_mdeg = np.array([kin_lib.vsat_el_from_counts(int(c)) for c in counts])
    exact = np.asarray(lk.elevation_from_bits(counts.astype(float), limits="mechanical"))
    err = np.max(np.abs(c_mdeg / 1000.0 - exact))
    assert err <= 0.01, err  # stated accuracy (measured ~0.003 deg)
    t = kintable.kin_tables(lk, profile.sensor.adc_resolution_bits)
    np.testing.assert_array_equal(c_mdeg, kintable.el_from_counts(t, counts))


def test_operating_range_in_degrees(profile, kin_lib):
    lo, hi = ElevationLinkage(profile).operating_range_deg
    assert kin_lib.vsat_el_in_range(round(lo * 1000)) == 1
    assert kin_lib.vsat_el_in_range(round(hi * 1000)) == 1
    assert kin_lib.vsat_el_in_range(round(lo * 1000) - 1) == 0
    assert kin_lib.vsat_el_in_range(round(hi * 1000) + 1) == 0


def test_telemetry_frame_round_trip():
    fields = dict(period=65535, target=4000, desired_q=-123456, counts=8191, error_q=-7,
                  acc_q=2**31 - 1, u_calc=-32768, u_applied=-255, flags=0x45)  # fmt: skip
    frame = encode_frame(fields)
    assert len(frame) == FRAME_BYTES == 27
    dec = FrameDecoder()
    noise = b"AZ180.00 EL40.00\n\xa5\x00"
    got = dec.feed(noise + frame[:10]) + dec.feed(frame[10:] + frame[:-1] + b"\x00" + frame)
    assert [tuple(fields.values())] * 1 == got[:1] and len(got) == 2
    assert dec.bad_crc >= 1  # the corrupted copy is rejected, the next frame found again


# --- the real Hamlib client through the pty ------------------------------------------------
def rotctl(path, *args, timeout=10):
    r = subprocess.run(
        [ROTCTL, "-m", "202", "-r", path, *args], capture_output=True, text=True, timeout=timeout
    )
    return r.returncode, r.stdout.strip()


def position(path):
    rc, out = rotctl(path, "p")
    assert rc == 0, out
    az, el = (float(v) for v in out.split())
    return az, el


@pytest.fixture(scope="module")
def running(tmp_path_factory):
    """`vsatctl firmware run --pty --speed 10` in a subprocess; yields (pty path, process)."""
    out = tmp_path_factory.mktemp("fwrun")
    env = {**os.environ, "PYTHONPATH": SRC}
    proc = subprocess.Popen(
        [sys.executable, "-m", "vsatctl", "firmware", "run", "--pty", "--speed", "10",
         "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
    )  # fmt: skip
    path = proc.stdout.readline().strip()
    assert path.startswith("/dev/"), (path, proc.stderr.read() if proc.poll() else "")
    yield path, proc
    if proc.poll() is None:
        proc.send_signal(2)
        proc.wait(timeout=10)


def wait_for(pred, timeout_s=15.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        v = pred()
        if v:
            return v
        time.sleep(0.2)
    return pred()


@needs_rotctl
def test_rotctl_202_sets_gets_and_stops(running, profile):
    path, _ = running
    az, el = position(path)
    assert az == 180.0  # [park] azimuth, the azimuth model's start
    assert abs(el - profile.park.elevation_deg) <= 0.02
    assert rotctl(path, "P", "180", "40") == (0, "")
    # 10x real time: the move of 20 deg settles within a few wall seconds
    assert wait_for(lambda: abs(position(path)[1] - 40.0) <= 0.05), position(path)
    # a move up, stopped on the way: the trajectory brakes (as the simulator's stop) and the
    # antenna comes to rest on the way, far short of the 100 deg target
    assert rotctl(path, "P", "300", "100") == (0, "")
    time.sleep(0.5)
    assert rotctl(path, "S") == (0, "")

    def at_rest():
        a = position(path)
        time.sleep(0.5)  # 5 s emulated
        b = position(path)
        return (a, b) if abs(b[1] - a[1]) < 0.02 else None

    (az1, el1), (az2, el2) = wait_for(at_rest, 20)
    assert 40.5 < el1 < 99.0
    assert 180.0 < az1 < 300.0 and az2 == az1  # the azimuth model turned, then stopped


@needs_rotctl
def test_targets_outside_the_operating_range_are_refused_by_the_firmware(running, profile):
    path, _ = running
    lo, hi = ElevationLinkage(profile).operating_range_deg
    assert rotctl(path, "P", "180", "45") == (0, "")
    assert wait_for(lambda: abs(position(path)[1] - 45.0) <= 0.05)
    # inside Hamlib's 0..180 limits, outside the profile's operating range: rotctl sends them
    for el in (lo - 0.5, hi + 0.5, 0.0, 179.0):
        assert rotctl(path, "P", "90", f"{el:g}") == (0, "")
    time.sleep(1.0)
    az, el = position(path)
    assert abs(el - 45.0) <= 0.05 and az == 180.0  # neither axis moved


@needs_rotctl
def test_sigint_stops_the_emulator_cleanly(tmp_path):
    env = {**os.environ, "PYTHONPATH": SRC}
    proc = subprocess.Popen(
        [sys.executable, "-m", "vsatctl", "firmware", "run", "--pty", "--speed", "5",
         "--out", str(tmp_path)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
    )  # fmt: skip
    path = proc.stdout.readline().strip()
    proc.stdout.readline()
    assert rotctl(path, "p")[0] == 0
    proc.send_signal(2)
    out, err = proc.communicate(timeout=10)
    assert proc.returncode == 0, err
    assert "stopped after" in out and "Traceback" not in err


# --- fuzz of the serial parser over the pty ------------------------------------------------
def fuzz_lines(n, seed=7):
    """Valid queries (answered), valid sets, and lines the parser must drop: garbage
    with an invalid token, binary, oversized, out-of-range and half-formed commands."""
    rng = random.Random(seed)
    lines, queries = [], 0
    for _ in range(n):
        kind = rng.random()
        if kind < 0.15:
            lines.append(b"AZ EL \n")
            queries += 1
        elif kind < 0.25:
            lines.append(f"AZ{rng.uniform(0, 360):.1f} EL{rng.uniform(20, 70):.1f}\n".encode())
        elif kind < 0.40:
            k = rng.randint(1, 30)
            text = "".join(rng.choice("AZEL SXTPKG0123456789.-+ ") for _ in range(k))
            lines.append((text + " #\n").encode())  # '#' makes some token invalid
        elif kind < 0.55:
            lines.append(bytes(rng.randint(0x80, 0xFF) for _ in range(rng.randint(1, 60))) + b"\n")
        elif kind < 0.65:
            lines.append(b"EL" + b"9" * rng.randint(41, 400) + b"\n")  # oversized
        elif kind < 0.75:
            lines.append(rng.choice([b"EL-\n", b"EL.\n", b"EL1e5\n", b"AZ EL \x00\n",
                                     b"XP999999\n", b"XT2\n", b"EL40..0\n", b"AZ-1 EL40\n",
                                     b"EL999999999\n", b"XG1 XG2\n", b"\r\n", b"\n"]))  # fmt: skip
        elif kind < 0.85:
            lines.append(rng.choice([b"SA SE \n", b"XK0\n", b"SE\r\n"]))
        else:
            lines.append(bytes(rng.randint(0, 255) for _ in range(rng.randint(1, 80))) + b"#\n")
    return lines, queries


@needs_rotctl
def test_fuzz_10000_lines_over_the_pty_loop_on_time(profile, tmp_path):
    lines, queries = fuzz_lines(10_000)
    data = b"".join(lines)
    emu = Emulator(profile, out_dir=tmp_path, record_cycles=True)
    master, slave, path = open_pty()
    stop = threading.Event()
    stats = {}
    th = threading.Thread(
        target=lambda: stats.update(s=serve_pty(emu, master, speed=1000, should_stop=stop.is_set))
    )
    th.start()
    try:
        fd = os.open(path, os.O_RDWR | os.O_NOCTTY)
        replies = bytearray()
        reader_done = threading.Event()

        def reader():
            while not reader_done.is_set():
                try:
                    replies.extend(os.read(fd, 65536))
                except BlockingIOError:
                    time.sleep(0.01)

        os.set_blocking(fd, False)
        rd = threading.Thread(target=reader)
        rd.start()
        view = memoryview(data)
        while view:
            try:
                w = os.write(fd, view[:1024])
                view = view[w:]
            except BlockingIOError:
                time.sleep(0.002)
        # all of it through the emulated 38400 baud, then the answers
        assert wait_for(lambda: replies.count(b"\n") >= queries, 120)
        time.sleep(0.3)
        reader_done.set()
        rd.join()
        os.close(fd)
        # the firmware still answers Hamlib and still moves
        assert rotctl(path, "P", "180", "30")[0] == 0
        assert wait_for(lambda: abs(position(path)[1] - 30.0) <= 0.05, 30)
    finally:
        stop.set()
        th.join()
        emu.close()
        os.close(master)
        os.close(slave)
    # exactly one answer per valid query: nothing malformed was answered, nothing lost
    text = bytes(replies).decode()
    assert text.count("\n") == queries
    assert all(ln.startswith("AZ") and " EL" in ln for ln in text.splitlines())
    s = stats["s"]
    assert s.bytes_in >= len(data)
    # the loop stayed on time: one control interrupt per period, its entry jitter only the
    # USART interrupts' latency, and its cycle count within the unchanged budget
    entries = np.diff(np.asarray(s.isr_entries, dtype=np.int64))
    fl = emu.fl
    assert np.all(np.abs(entries - fl.cycles_per_period) <= 200), (entries.min(), entries.max())
    cyc = np.asarray(s.isr_cycles)
    budget = fl.cycles_per_period * profile.firmware.cpu_budget_pct / 100
    # a period that takes a new command also resets the S-curve's window and the shaper's
    # three histories (the built-in loop: measured 16 036 cycles = 10.02 % of the period,
    # where a moving period takes at most 14 348): those periods only may pass the budget,
    # by at most 1 % of the period, and never come near the period itself
    print(f"control ISR cycles under the fuzz: max {cyc.max()}, budget {budget:.0f}, "
          f"{np.count_nonzero(cyc > budget)} of {cyc.size} periods over it")
    assert np.count_nonzero(cyc > budget) <= 0.01 * cyc.size
    assert cyc.max() <= budget + fl.cycles_per_period / 100
    assert s.periods * fl.period_s >= len(data) * 10 / 38400  # the baud rate was honoured


@needs_rotctl
def test_rotctld_202_serves_the_pty_to_network_clients(running):
    """rotctld -m 202 on the pty, rotctl -m 2 (NET) through it: Hamlib only in the path."""
    import socket

    rotctld = shutil.which("rotctld")
    if rotctld is None:  # pragma: no cover - part of libhamlib-utils
        pytest.skip("rotctld not found")
    path, _ = running
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    d = subprocess.Popen([rotctld, "-m", "202", "-r", path, "-T", "127.0.0.1", "-t", str(port)])
    try:
        net = [ROTCTL, "-m", "2", "-r", f"127.0.0.1:{port}"]

        def net_p():
            r = subprocess.run([*net, "p"], capture_output=True, text=True, timeout=10)
            return r.stdout.split() if r.returncode == 0 and len(r.stdout.split()) == 2 else None

        assert wait_for(net_p, 10)
        subprocess.run([*net, "P", "180", "35"], check=True, timeout=10)
        assert wait_for(lambda: abs(float(net_p()[1]) - 35.0) <= 0.05)
    finally:
        d.terminate()
        d.wait(timeout=10)


@needs_rotctl
def test_rotctl_202_park_move_and_reset(running, profile):
    path, _ = running
    assert rotctl(path, "P", "100", "50") == (0, "")
    assert wait_for(lambda: abs(position(path)[1] - 50.0) <= 0.05)
    assert rotctl(path, "M", "2", "0") == (0, "")  # rotctl M 2: up ("MU")
    time.sleep(0.5)
    assert rotctl(path, "R", "1") == (0, "")  # "RESET": a stop of both axes
    time.sleep(0.5)
    el1 = position(path)[1]
    assert el1 > 50.5
    assert rotctl(path, "K") == (0, "")  # "PARK": [park] 180 deg, 20 deg
    assert wait_for(lambda: abs(position(path)[1] - profile.park.elevation_deg) <= 0.05)
    assert wait_for(lambda: position(path)[0] == profile.park.azimuth_deg, 60)


def test_stop_brakes_along_the_trajectory_without_reversing(profile, tmp_path):
    """SE mid-move: the trajectory brakes at its deceleration D to a whole count; the
    position never comes back (an abrupt hold would pull the coasting antenna back)."""
    from test_firmware_wire_helpers import served
    from vsatctl.firmware.telemetry import SerialLink, collect, frames_to_recording

    # the plant the profile's loop is tuned on (correction 1.5): it keeps up with the
    # trajectory (with correction 1 the PWM saturates below Vmax and the integrator winds up)
    with served(profile, tmp_path, correction=1.5) as (path, emu), SerialLink(path) as link:
        link.telemetry(True)
        collect(link, 0.2, 100)
        start = link.frames[-1][3]
        link.send(f"XG{start + 3000}")
        collect(link, 3.0, 100)  # cruising at Vmax
        link.send("SE")
        frames = collect(link, 5.0, 100)
    c = frames_to_recording(frames, 100).columns
    pos, des, tgt = c["position_bits"], c["desired_bits"], c["target_bits"]
    k = int(np.argmax(tgt != tgt[0]))  # the period the stop was taken
    assert 0 < k < 20
    # the profile's S-curve: the new target is the whole count where its inner generator
    # stops braking at once, ahead of the (averaged, shaped) reference by at most its stopping
    # distance v^2/2A plus the window's and the shaper's lag (each at most v T a period)
    tr, fl = resolve_loop(profile).trajectory, emu.fl
    v, n = tr.vmax_bits_s, tr.scurve().window(fl.period_s) + fl.shaper_taps[-1] + 1
    ahead = tgt[k] - des[k - 1]
    assert 0 < ahead <= v * v / (2 * tr.accel_bits_s2) + n * v * fl.period_s + 1
    assert np.all(np.diff(des[k:]) >= 0)  # the desired position decelerates, never back
    # the loop ends this move as any other: overshoot within ~1 % of the 3000-BITS move
    # (SPEC 10: 1000 -> 4000 with < 1 % overshoot), then at the stop point
    assert pos[k:].max() - tgt[k] <= 40
    assert abs(pos[-1] - tgt[k]) <= 10
    assert pos[-1] > pos[k]  # it went on braking forward, not back to where the stop came
