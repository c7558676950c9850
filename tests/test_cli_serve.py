"""`vsatctl serve` as a process: where it listens, the host warning, telemetry that survives
a kill, clean shutdown on SIGINT and SIGTERM; option errors through the CLI runner."""

import json
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from vsatctl.cli.main import app, main
from vsatctl.cli.serve_cmd import is_loopback

LISTEN = re.compile(r"listening on 127\.0\.0\.1:(\d+)")


def start(*args):
    proc = subprocess.Popen(
        [sys.executable, "-m", "vsatctl", "serve", "--port", "0", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    line = proc.stderr.readline()
    m = LISTEN.search(line)
    if m is None:
        proc.kill()
        out = proc.communicate()
        pytest.fail(f"vsatctl serve did not start: {line!r} {out!r}")
    return proc, int(m.group(1)), line


def talk(port, data, replies=1):
    with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
        s.sendall(data)
        buf = b""
        while buf.count(b"\n") < replies:
            chunk = s.recv(4096)
            if not chunk:
                break
            buf += chunk
        return buf


def finish(proc, sig):
    proc.send_signal(sig)
    try:
        out, err = proc.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        pytest.fail("vsatctl serve did not stop")
    return proc.returncode, out, err


@pytest.mark.parametrize(
    "sig", [signal.SIGTERM, signal.SIGINT, signal.SIGHUP], ids=["SIGTERM", "SIGINT", "SIGHUP"]
)
def test_serve_listens_logs_and_stops_cleanly(tmp_path, sig):
    log = tmp_path / "tel.jsonl"
    proc, port, line = start("--speed", "20", "--log", str(log), "--log-rate", "5")
    assert "rotctld protocol" in line and "speed x20" in line and "profile SF1200" in line
    assert talk(port, b"p\n", 2) == b"180.00\n20.00\n"
    assert talk(port, b"P 150 30\n") == b"RPRT 0\n"
    client = socket.create_connection(("127.0.0.1", port), timeout=5)  # still connected
    time.sleep(0.3)
    rc, out, err = finish(proc, sig)
    assert rc == 0 and out == ""
    assert "stopped after" in err and "Traceback" not in err
    assert client.recv(64) == b""  # the server closed its clients
    client.close()
    records = [json.loads(x) for x in log.read_text().splitlines()]
    assert records[0]["event"] == "start" and records[-1]["event"] == "shutdown"
    samples = [r for r in records if r["type"] == "sample"]
    assert len(samples) >= 10 and samples[-1]["target_elevation_deg"] == pytest.approx(30.0)
    dts = {round(b["t_s"] - a["t_s"], 6) for a, b in zip(samples[1:-2], samples[2:-1], strict=True)}
    assert dts == {0.2}  # 5 Hz of antenna time
    assert any(r.get("event") == "set_pos" and r["result"] == 0 for r in records)


def test_telemetry_already_written_survives_a_kill(tmp_path):
    log = tmp_path / "tel.jsonl"
    proc, port, _ = start("--speed", "10", "--log", str(log))
    assert talk(port, b"P 100 50\n") == b"RPRT 0\n"
    time.sleep(0.4)
    proc.kill()  # SIGKILL: no chance to clean up
    proc.communicate(timeout=10)
    text = log.read_text()
    lines = text.splitlines()
    assert len(lines) > 20 and text.endswith("\n")
    for line in lines:
        json.loads(line)  # every line complete


def test_a_non_loopback_host_is_warned_about(capsys):
    # 192.0.2.1 (TEST-NET-1) is not ours: the warning comes first, then the bind fails
    assert main(["serve", "--host", "192.0.2.1", "--port", "0"]) == 2
    err = capsys.readouterr().err
    assert "warning: listening on 192.0.2.1 exposes the antenna" in err
    assert "cannot listen on 192.0.2.1" in err and "Traceback" not in err


def test_a_busy_port_is_one_line_and_exit_2(capsys):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        assert main(["serve", "--port", str(port)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and f"cannot listen on 127.0.0.1:{port}" in lines[0]


def test_loopback_detection():
    for host in ("127.0.0.1", "127.0.0.2", "::1", "[::1]", "localhost"):
        assert is_loopback(host)
    for host in ("0.0.0.0", "192.168.1.10", "::", "example.org"):
        assert not is_loopback(host)


@pytest.mark.parametrize(
    "args, message",
    [
        (["--speed", "0"], "--speed must be within 0..1000"),
        (["--speed", "2000"], "--speed must be within 0..1000"),
        (["--port", "70000"], "--port must be within 0..65535"),
        (["--max-clients", "0"], "--max-clients must be within 1..1024"),
        (["--idle-timeout", "-1"], "--idle-timeout must be within 0..86400 s"),
        (["--log-rate", "0", "--log", "x.jsonl"], "--log-rate must be a positive"),
        (["--log-rate", "1000", "--log", "x.jsonl"], "--log-rate must be at most 100 Hz"),
        (["--profile", "missing.toml"], "missing.toml: file not found"),
    ],
)
def test_bad_options_are_one_line_errors(tmp_path, monkeypatch, capsys, args, message):
    monkeypatch.chdir(tmp_path)
    assert main(["serve", "--port", "0", *args]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x.jsonl").exists()


def test_help_lists_the_options():
    result = CliRunner().invoke(app, ["serve", "--help"])
    assert result.exit_code == 0
    for opt in ("--host", "--port", "--speed", "--profile", "--log", "--log-rate"):
        assert opt in result.output


def test_the_gpredict_example_runs():
    script = Path(__file__).resolve().parents[1] / "examples" / "07_serve_gpredict_client.py"
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert "on target" in r.stdout and "RPRT -1 (refused" in r.stdout
