"""``vsatctl record``: the firmware's telemetry frames (through a pty, pyserial) to the CSV
that ``vsatctl identify`` reads."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from vsatctl.cli.main import main
from vsatctl.firmware.toolchain import ToolchainError, avr_tools, simavr_flags

try:
    avr_tools()
    simavr_flags()
except ToolchainError as exc:  # pragma: no cover - depends on the machine
    pytest.skip(str(exc), allow_module_level=True)

from test_firmware_wire_helpers import served  # noqa: E402


@pytest.fixture(scope="module")
def emulated(profile, tmp_path_factory):
    with served(profile, tmp_path_factory.mktemp("fw")) as (path, emu):
        yield path, emu


def test_record_writes_frames_at_the_control_rate(emulated, tmp_path, capsys):
    path, emu = emulated
    out = tmp_path / "log.csv"
    code = main(["record", "--port", path, "--out", str(out), "--duration", "2", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert code in (0, None)
    assert d["frames"] == 201 and d["bad_frames"] == 0 and d["missed_frames"] == 0
    rows = list(csv.DictReader(open(out)))
    t = np.array([float(r["time_s"]) for r in rows])
    np.testing.assert_allclose(np.diff(t), 0.01)  # one frame per control period
    per = np.array([int(r["period"]) for r in rows])
    assert np.all(np.diff(per) == 1)
    # at rest at park: position = target = desired, zero error, the closed loop running
    pos = np.array([float(r["position_bits"]) for r in rows])
    assert np.ptp(pos) <= 1
    assert all(int(r["flags"]) & 1 for r in rows)
    for r in rows:
        e = float(r["desired_bits"]) - float(r["position_bits"])
        assert abs(float(r["error_bits"]) - e) < 1e-9


def test_recorded_move_matches_the_firmware_command(emulated, tmp_path):
    """A move under telemetry: the frames carry the target, the trajectory and the command."""
    from vsatctl.firmware.telemetry import SerialLink, collect, frames_to_recording

    path, emu = emulated
    with SerialLink(path) as link:
        link.telemetry(True)
        collect(link, 0.2, 100)
        start = link.frames[-1][3]
        link.send(f"XG{start + 600}")
        frames = collect(link, 6.0, 100)
    rec = frames_to_recording(frames, 100)
    c = rec.columns
    assert c["target_bits"][-1] == start + 600
    # the profile's S-curve: the desired position moves by at most Vmax T a period (5 BITS
    # up at 500 BITS/s, 5.4 down)
    tr = emu.fl.trajectory
    vmax = max(tr.vmax_bits_s, tr.vmax_down_bits_s or 0.0)
    assert np.max(np.abs(np.diff(c["desired_bits"]))) <= vmax * emu.fl.period_s + 1e-9
    assert abs(c["position_bits"][-1] - (start + 600)) <= 10
    assert np.max(np.abs(c["u_bits"])) <= 255
    assert np.any(c["u_calc_bits"] != c["u_bits"]) or np.max(np.abs(c["u_calc_bits"])) <= 255


def test_record_bad_port_is_one_line_exit_2(tmp_path, capsys):
    code = main(["record", "--port", str(tmp_path / "nope"), "--out", str(tmp_path / "x.csv")])
    err = capsys.readouterr().err
    assert code == 2 and "--port" in err and len(err.strip().splitlines()) == 1


def test_record_bad_duration_exit_2(emulated, tmp_path, capsys):
    path, _ = emulated
    code = main(["record", "--port", path, "--out", str(tmp_path / "x.csv"), "--duration", "-1"])
    assert code == 2 and "--duration" in capsys.readouterr().err


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_an_interrupted_recording_keeps_what_it_recorded(profile, tmp_path_factory, sig):
    """Ctrl-C (or SIGTERM) part way: the frames so far are written, atomically, over an older
    log, the one line names them, and the status is 128 + the signal's number."""
    import signal
    import subprocess
    import sys
    import time

    signum = getattr(signal, sig)
    folder = tmp_path_factory.mktemp("rec-int")
    out = folder / "log.csv"
    out.write_text("an older log\n")
    with served(profile, folder / "fw", speed=1.0) as (path, emu):
        p = subprocess.Popen(
            [sys.executable, "-m", "vsatctl", "record", "--port", path, "--out", str(out),
             "--duration", "600"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        try:
            deadline = time.monotonic() + 120  # a cold numba cache compiles first
            while emu.stats.bytes_in == 0 and p.poll() is None and time.monotonic() < deadline:
                time.sleep(0.05)  # until the recorder switched the telemetry on (XT1)
            time.sleep(2.0)
            assert p.poll() is None, p.communicate()
            p.send_signal(signum)
            _, err = p.communicate(timeout=30)
        finally:
            p.kill()
    assert p.returncode == 128 + signum, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert f"interrupted ({sig}); kept" in err and str(out) in err
    rows = list(csv.DictReader(open(out)))
    assert len(rows) > 50  # seconds of frames at 100 Hz
    per = np.array([int(r["period"]) for r in rows])
    assert np.all(np.diff(per) >= 1)  # every row whole
    assert not list(folder.glob(".log.csv.*"))
