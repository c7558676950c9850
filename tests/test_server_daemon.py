"""vsatctl serve over TCP: Gpredict's pattern, many clients, the limits and the policies.

Every test runs its own server on an ephemeral port of 127.0.0.1 (ServerThread) and closes it.
"""

import json
import socket
import struct
import threading
import time

import pytest

from vsatctl.server import Positioner, ServerConfig, ServerThread, Telemetry

SPEED = 50.0  # 50x real time: a 20 -> 40 deg move takes ~0.1 s


def server(profile, speed=SPEED, **config):
    cfg = ServerConfig.from_profile(profile, port=0, **config)
    return ServerThread(Positioner(profile), cfg, speed=speed)


def connect(srv, timeout=5.0):
    s = socket.create_connection(("127.0.0.1", srv.port), timeout=timeout)
    s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    return s


def ask(sock, data, size=4096):
    """Send, then one recv() -- exactly how Gpredict reads a reply."""
    sock.sendall(data)
    return sock.recv(size)


def abort(sock):
    """Close with a TCP reset (an abrupt disconnect)."""
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
    sock.close()


def quiet(sock, wait=0.2):
    """What arrives within ``wait`` seconds (b'' if nothing, None if the peer closed)."""
    sock.settimeout(wait)
    try:
        data = sock.recv(4096)
    except TimeoutError:
        return b""
    return data if data else None


def wait_for(cond, timeout=5.0, step=0.01):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(step)
    return False


def test_no_banner_and_nothing_unsolicited(profile):
    with server(profile) as srv:
        s = connect(srv)
        assert quiet(s, 0.3) == b""
        assert ask(s, b"P 200 60\n") == b"RPRT 0\n"
        assert quiet(s, 0.2) == b""  # moving: still nothing unsolicited
        s.close()


class Gpredict:
    """A client that behaves exactly as Gpredict (src/gtk-rot-ctrl.c): one persistent
    connection, P "%.2f %.2f" (commas in a comma locale), one recv(128) per command, p
    split on newlines and read with g_strtod, S then q on disengage."""

    def __init__(self, port, comma=False):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.sock.settimeout(5.0)
        self.sock.connect(("127.0.0.1", port))
        self.comma = comma
        self.replies = []

    def _cmd(self, text):
        self.sock.send(text.encode())
        buf = self.sock.recv(128)
        self.replies.append(buf)
        return buf.decode()

    def set_pos(self, az, el):
        text = f"P {az:.2f} {el:.2f}\n"
        if self.comma:
            text = text.replace(".", ",")
        buf = self._cmd(text)
        return int(float(buf[4:].split()[0])) if buf.startswith("RPRT") else 1

    def get_pos(self):
        buf = self._cmd("p\n")
        assert not buf.startswith("RPRT"), buf
        parts = buf.split("\n", 2)
        return float(parts[0]), float(parts[1])

    def disengage(self):
        assert self._cmd("S\n") == "RPRT 0\n"
        self.sock.send(b"q\n")
        self.sock.shutdown(socket.SHUT_WR)
        closed = self.sock.recv(128)
        self.sock.close()
        return closed


@pytest.mark.parametrize("comma", [False, True], ids=["C locale", "comma locale"])
def test_a_gpredict_client_tracks_and_disengages(profile, comma):
    with server(profile) as srv:
        g = Gpredict(srv.port, comma=comma)
        assert g.get_pos() == (180.0, 20.0)
        assert g.set_pos(150.5, 35.25) == 0
        target = srv.call(lambda: srv.positioner.target_el_deg)
        assert target == pytest.approx(35.25, abs=1e-4)
        reached = False
        for _ in range(200):  # Gpredict's cycle: P if the target moved, 100 ms, p, >= 0.7 s
            time.sleep(0.016)  # 0.8 s of antenna time at x50
            az, el = g.get_pos()
            if abs(el - 35.25) <= 0.5 and abs(az - 150.5) <= 0.01:
                reached = True
                break
        assert reached
        assert g.set_pos(150.5, 35.25) == 0  # the same target again: acknowledged
        assert g.disengage() == b""  # S answered, q closes without a reply
        for buf in g.replies:  # every reply arrived whole in its single recv()
            assert buf.endswith(b"\n") and len(buf) < 128
            assert buf == b"RPRT 0\n" or buf.count(b"\n") == 2


def test_a_gpredict_out_of_range_target_is_a_soft_error(profile):
    with server(profile) as srv:
        g = Gpredict(srv.port)
        assert g.set_pos(150.0, 5.0) == -1  # below 11.6 deg: RPRT -1, never driven
        assert srv.call(lambda: srv.positioner.target_el_deg) == pytest.approx(20.0, abs=0.01)
        g.disengage()


def test_twenty_clients_poll_while_one_commands(profile):
    n_pollers = 20
    with server(profile) as srv:
        results = {}
        errors = []
        stop = threading.Event()
        go = threading.Barrier(n_pollers + 1)

        def poller(i):
            try:
                s = connect(srv)
                go.wait(5)
                seen = results[i] = []  # read live below
                while not stop.is_set():
                    buf = ask(s, b"p\n")
                    lines = buf.split(b"\n")
                    assert len(lines) == 3 and lines[2] == b"", buf
                    seen.append((float(lines[0]), float(lines[1])))
                    time.sleep(0.02)
                s.sendall(b"q\n")
                s.close()
            except Exception as err:  # reported below
                errors.append(err)

        threads = [threading.Thread(target=poller, args=(i,)) for i in range(n_pollers)]
        for t in threads:
            t.start()
        go.wait(5)
        cmd = connect(srv)
        assert ask(cmd, b"P 200 60\n") == b"RPRT 0\n"
        assert wait_for(
            lambda: abs(srv.call(lambda: srv.positioner.elevation_deg) - 60.0) < 0.5, 10.0
        )
        assert ask(cmd, b"S\n") == b"RPRT 0\n"
        assert ask(cmd, b"+\\get_pos\n").startswith(b"get_pos:\nAzimuth: ")
        cmd.close()
        # the move takes under a second of wall time at the test server's speed: each poller
        # keeps polling at rest until it has a few samples (a loaded machine starves threads)
        assert wait_for(lambda: all(len(results.get(i, ())) >= 5 for i in range(n_pollers)), 10)
        stop.set()
        for t in threads:
            t.join(10)
        assert not errors, errors
        assert len(results) == n_pollers
        for seen in results.values():
            assert len(seen) >= 5
            assert all(0 <= az <= 360 and 11.5 <= el <= 61.0 for az, el in seen)
            els = [el for _, el in seen]
            assert els[-1] > els[0] + 30  # everyone saw the move to 60 deg
        assert wait_for(lambda: srv.call(lambda: srv.server.clients) == 0, 3.0)


def test_more_than_1_kib_without_a_newline_drops_the_client_only(profile):
    with server(profile) as srv:
        other = connect(srv)
        s = connect(srv)
        s.sendall(b"P " + b"1" * 2000)
        assert wait_for(lambda: quiet(s, 0.05) is None, 3.0)  # the server closed it
        assert ask(other, b"p\n") == b"180.00\n20.00\n"
        big = connect(srv)
        big.sendall(b"#" + b"x" * 1500)  # a comment line that never ends
        assert wait_for(lambda: quiet(big, 0.05) is None, 3.0)
        other.close()


def test_a_long_but_complete_input_is_served(profile):
    with server(profile) as srv:
        s = connect(srv)
        s.sendall(b"p\n" * 30)  # many commands at once: all answered, in order
        buf = b""
        while buf.count(b"\n") < 60:
            buf += s.recv(4096)
        assert buf == b"180.00\n20.00\n" * 30
        s.close()


def test_idle_clients_are_dropped(profile):
    with server(profile, idle_timeout_s=0.3) as srv:
        s = connect(srv)
        assert ask(s, b"p\n") == b"180.00\n20.00\n"
        t0 = time.monotonic()
        assert wait_for(lambda: quiet(s, 0.05) is None, 3.0)
        assert 0.2 < time.monotonic() - t0 < 2.0


def test_the_number_of_clients_is_capped(profile):
    with server(profile, max_clients=2) as srv:
        a, b = connect(srv), connect(srv)
        assert ask(a, b"p\n") and ask(b, b"p\n")
        c = connect(srv)
        assert wait_for(lambda: quiet(c, 0.05) is None, 3.0)  # closed at once, no reply
        a.close()
        assert wait_for(lambda: srv.call(lambda: srv.server.clients) == 1, 3.0)
        d = connect(srv)
        assert ask(d, b"p\n") == b"180.00\n20.00\n"
        for x in (b, d):
            x.close()


def test_the_rate_limit_delays_commands_but_answers_all(profile):
    with server(profile, rate_limit_per_s=50.0, rate_burst=5) as srv:
        s = connect(srv)
        t0 = time.monotonic()
        s.sendall(b"p\n" * 25)
        buf = b""
        while buf.count(b"\n") < 50:
            buf += s.recv(4096)
        dt = time.monotonic() - t0
        assert buf == b"180.00\n20.00\n" * 25
        assert dt >= (25 - 5) / 50.0 * 0.9  # 20 commands over the burst at 50/s: >= 0.4 s
        s.close()


def test_a_client_that_disconnects_after_a_command_leaves_the_motion_going(profile):
    with server(profile) as srv:
        s = connect(srv)
        s.sendall(b"P 100 50\n")
        abort(s)  # reset without reading the reply, without q
        assert wait_for(
            lambda: srv.call(lambda: abs(srv.positioner.elevation_deg - 50.0) < 0.5), 10.0
        )
        assert srv.call(lambda: srv.positioner.azimuth.target_deg) == 100.0


def test_a_partial_command_at_disconnect_is_discarded(profile):
    with server(profile) as srv:
        s = connect(srv)
        s.sendall(b"P 100")  # the second argument never comes
        time.sleep(0.05)
        abort(s)
        s = connect(srv)
        s.sendall(b"P 100 ")
        s.shutdown(socket.SHUT_WR)  # half-close: no second token
        assert quiet(s, 1.0) is None
        time.sleep(0.05)
        assert srv.call(lambda: (srv.positioner.azimuth.target_deg, srv.positioner.moving)) == (
            180.0,
            False,
        )


def test_a_half_close_gets_the_answer_then_the_close(profile):
    with server(profile) as srv:
        s = connect(srv)
        s.sendall(b"p")
        s.shutdown(socket.SHUT_WR)
        buf = b""
        while (chunk := s.recv(4096)) != b"":
            buf += chunk
        assert buf == b"180.00\n20.00\n"


def test_unknown_commands_get_no_reply_and_the_connection_stays(profile):
    with server(profile) as srv:
        s = connect(srv)
        s.sendall(b"Z\n\\foo\n+Z\n")
        assert quiet(s, 0.2) == b""
        assert ask(s, b"p\n") == b"180.00\n20.00\n"


def test_pause_delays_only_its_own_connection(profile):
    with server(profile) as srv:
        a, b = connect(srv), connect(srv)
        a.sendall(b"\\pause 1\n")
        t0 = time.monotonic()
        assert ask(b, b"p\n") == b"180.00\n20.00\n"
        assert time.monotonic() - t0 < 0.5
        assert a.recv(64) == b"RPRT 0\n" and time.monotonic() - t0 >= 0.9


def test_telemetry_logs_samples_and_commands(profile, tmp_path):
    pos = Positioner(profile)
    path = tmp_path / "tel.jsonl"
    tel = Telemetry(path, pos, rate_hz=20.0)
    cfg = ServerConfig.from_profile(profile, port=0)
    with ServerThread(pos, cfg, speed=SPEED, telemetry=tel) as srv:
        s = connect(srv)
        assert ask(s, b"P 100 50\n") == b"RPRT 0\n"
        assert ask(s, b"P 100 5\n") == b"RPRT -1\n"
        time.sleep(0.2)
        assert ask(s, b"S\n") == b"RPRT 0\n"
        s.sendall(b"q\n")
        s.close()
        time.sleep(0.05)
        lines_before_close = path.read_text().splitlines()
        assert lines_before_close  # flushed as it goes, not at exit
    tel.close()
    records = [json.loads(line) for line in path.read_text().splitlines()]
    assert records[0]["type"] == "event" and records[0]["event"] == "start"
    assert records[-1] == {**records[-1], "type": "event", "event": "shutdown"}
    samples = [r for r in records if r["type"] == "sample"]
    keys = {
        "t_s",
        "wall_s",
        "azimuth_deg",
        "elevation_deg",
        "target_azimuth_deg",
        "target_elevation_deg",
        "azimuth_rate_deg_s",
        "elevation_rate_deg_s",
        "target_bits",
        "desired_bits",
        "position_bits",
        "velocity_bits_s",
        "u_bits",
        "u_calculated_bits",
        "saturated",
        "moving",
        "stalled",
    }
    assert keys <= set(samples[0])
    ts = [r["t_s"] for r in samples]
    dts = {round(b - a, 6) for a, b in zip(ts[1:-2], ts[2:-1], strict=True)}
    assert dts == {0.05}  # 20 Hz of antenna time
    assert any(r["moving"] for r in samples) and max(r["elevation_deg"] for r in samples) > 30
    events = [(r["event"], r.get("result")) for r in records if r["type"] == "event"]
    assert ("set_pos", 0) in events and ("set_pos", -1) in events and ("stop", 0) in events
    refused = next(r for r in records if r.get("event") == "set_pos" and r["result"] == -1)
    assert refused["args"] == ["100", "5"] and refused["client"].startswith("127.0.0.1:")
    assert [e for e, _ in events].count("connect") == 1
    assert ("disconnect", None) in events


def test_a_failing_real_time_loop_is_reported_not_silent(profile):
    notes = []
    pos = Positioner(profile)
    cfg = ServerConfig.from_profile(profile, port=0)

    def broken():
        if pos.time_s > 0.5:
            raise RuntimeError("boom")

    with ServerThread(pos, cfg, speed=SPEED, after_step=broken, log=notes.append) as srv:
        assert wait_for(lambda: notes, 3.0)
        assert notes == ["the real-time loop stopped: RuntimeError: boom"]
        assert ask(connect(srv), b"p\n") == b"180.00\n20.00\n"  # still answering


def test_each_reply_leaves_in_exactly_one_write(profile, monkeypatch):
    import asyncio

    from vsatctl.server import PositionerServer

    writes = []
    original = asyncio.StreamWriter.write

    def recording_write(self, data):
        writes.append(bytes(data))
        return original(self, data)

    monkeypatch.setattr(asyncio.StreamWriter, "write", recording_write)
    requests = [b"p\n", b"\\dump_state\n", b"??\n", b"+p\n", b"P 100 50\n", b"1\n"]

    async def main():
        cfg = ServerConfig.from_profile(profile, port=0)
        async with PositionerServer(Positioner(profile), cfg, speed=SPEED) as srv:
            reader, writer = await asyncio.open_connection("127.0.0.1", srv.port)
            original(writer, b"".join(requests))  # the client's own write is not counted
            await writer.drain()
            received = b""
            while not received.endswith(b"Overall backend warnings: 0\nRPRT 0\n"):
                received += await asyncio.wait_for(reader.read(65536), 5)
            writer.close()
            return received

    received = asyncio.run(main())
    server_writes = [w for w in writes if w]
    assert len(server_writes) == len(requests)
    assert b"".join(server_writes) == received
    assert server_writes[0] == b"180.00\n20.00\n" and server_writes[1].endswith(b"done\n")
    assert server_writes[2].startswith(b"Commands (some") and server_writes[4] == b"RPRT 0\n"
