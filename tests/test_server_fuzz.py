"""Fuzzing vsatctl serve over TCP: random bytes, huge lines, partial lines, commands with
absurd arguments, abrupt disconnects.  The server must never crash, must keep serving other
clients, and the antenna must never be commanded outside its limits (so never towards the
lock); an invariant checker runs after every controller period inside the server."""

import socket
import struct
import time

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from vsatctl.server import Positioner, ServerConfig, ServerThread


class Invariants:
    """Checked after every period, in the server's thread."""

    def __init__(self, pos):
        self.pos = pos
        lk = pos.linkage
        bpm = lk.units.bits_per_m
        self.bits_lo, self.bits_hi = (x * bpm for x in lk.operating_stroke_range_m)
        self.lock_m = lk.lock_stroke_m - lk.profile.linkage.lock_margin_m
        self.violations = []
        self.steps = 0
        self.max_el = -1e9
        self.min_el = 1e9

    def __call__(self):
        pos, loop = self.pos, self.pos.loop
        self.steps += 1
        az, tgt_az = pos.azimuth.position_deg, pos.azimuth.target_deg
        el = pos.elevation_deg
        self.max_el, self.min_el = max(self.max_el, el), min(self.min_el, el)
        problems = []
        if not 0.0 <= az <= 360.0 or not 0.0 <= tgt_az <= 360.0:
            problems.append(f"azimuth {az} target {tgt_az}")
        if not self.bits_lo - 1e-6 <= loop.target_bits <= self.bits_hi + 1e-6:
            problems.append(f"elevation target {loop.target_bits} BITS outside the range")
        if loop.stroke_m >= self.lock_m - 0.005:
            problems.append(f"stroke {loop.stroke_m} near the lock")
        if not 11.6 - 1.5 <= el <= 118.0 + 1.5:  # overshoot of the loop, not a command
            problems.append(f"elevation {el}")
        if problems and len(self.violations) < 10:
            self.violations.append((pos.time_s, problems))


@pytest.fixture(scope="module")
def fuzz_server(profile):
    pos = Positioner(profile)
    inv = Invariants(pos)
    cfg = ServerConfig.from_profile(
        profile, port=0, rate_limit_per_s=1e6, rate_burst=10**6, max_clients=64
    )
    notes = []  # the server's incident log: drops are expected, internal errors are not
    with ServerThread(pos, cfg, speed=50.0, after_step=inv, log=notes.append) as srv:
        yield srv, inv, notes
        assert srv.alive


def numbers():
    return st.one_of(
        st.floats(allow_nan=True, allow_infinity=True).map(repr),
        st.floats(-1000, 1000).map(lambda v: f"{v:.2f}"),
        st.floats(-1000, 1000).map(lambda v: f"{v:.2f}".replace(".", ",")),
        st.integers(-(2**70), 2**70).map(str),
        st.sampled_from(["nan", "-inf", "1e400", "-0", "0x1p9", "1e", ".", "", "+", "9" * 300]),
        st.text("0123456789.,eE+-x", max_size=40),
    )


COMMANDS = [
    "P", "p", "S", "K", "M", "R", "_", "s", "v", "V", "w", "1", "u", "U", "x", "X", "C", "L",
    "l", "D", "d", "E", "e", "B", "A", "a", "?", "#", "\\set_pos", "\\get_pos", "\\move",
    "\\stop", "\\park", "\\dump_state", "\\get_status", "\\reset", "\\pause", "\\nope", "+",
    ";", "|", "UP", "DOWN", "CW", "CCW", "SPEED", "Z",
]  # fmt: skip


@st.composite
def conversations(draw):
    kind = draw(st.sampled_from(["bytes", "commands", "motion", "huge", "mixed"]))
    if kind == "motion":  # well-formed motion commands with any numbers
        lines = []
        for _ in range(draw(st.integers(1, 12))):
            head = draw(st.sampled_from(["P", "\\set_pos", "+P", ";P", "M", "K", "S", "R"]))
            n = 2 if head.endswith(("P", "set_pos", "M")) else (1 if head == "R" else 0)
            args = [draw(numbers()) for _ in range(n)]
            if head == "M" and draw(st.booleans()):
                args[0] = draw(st.sampled_from(["UP", "DOWN", "LEFT", "RIGHT", "CW", "CCW"]))
            lines.append(" ".join([head, *args]) + draw(st.sampled_from(["\n", "\r\n"])))
        data = "".join(lines).encode("latin-1", "replace")
    elif kind == "bytes":
        data = draw(st.binary(max_size=1500))
    elif kind == "huge":
        fill = draw(st.sampled_from([b"1", b"P", b" ", b"\\", b"+", b"#", b"x"]))
        data = draw(st.sampled_from([b"", b"P ", b"\\", b"w "])) + fill * draw(
            st.integers(900, 5000)
        )
    else:
        parts = []
        for _ in range(draw(st.integers(1, 25))):
            parts.append(draw(st.sampled_from(COMMANDS)))
            for _ in range(draw(st.integers(0, 3))):
                parts.append(draw(st.sampled_from([" ", "\t", ""])) + draw(numbers()))
            parts.append(draw(st.sampled_from(["\n", "\r\n", " ", "", "\n\n"])))
        data = "".join(parts).encode("latin-1", "replace")
        if kind == "mixed":
            data += draw(st.binary(max_size=200))
    cuts = sorted(draw(st.lists(st.integers(0, max(len(data), 1)), max_size=6)))
    chunks, last = [], 0
    for c in cuts:
        chunks.append(data[last:c])
        last = c
    chunks.append(data[last:])
    ending = draw(st.sampled_from(["reset", "close", "half-close", "read-then-reset"]))
    return chunks, ending


def send_conversation(port, chunks, ending):
    s = socket.create_connection(("127.0.0.1", port), timeout=5)
    try:
        for chunk in chunks:
            if chunk:
                s.sendall(chunk)
        if ending == "half-close":
            s.shutdown(socket.SHUT_WR)
            s.settimeout(2.0)
            while s.recv(65536):
                pass
        elif ending == "read-then-reset":
            s.settimeout(0.02)
            try:
                s.recv(65536)
            except TimeoutError:
                pass
        if ending in ("reset", "read-then-reset"):
            s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
    except (ConnectionError, TimeoutError, OSError):
        pass  # the server may drop us (line too long, quit): that is allowed
    finally:
        s.close()


def healthy(port):
    with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
        s.sendall(b"\\dump_state\n")
        buf = b""
        while not buf.endswith(b"done\n"):
            chunk = s.recv(4096)
            assert chunk, "the server closed a healthy connection"
            buf += chunk
        s.sendall(b"p\n")
        reply = s.recv(4096)
    az, el = (float(x) for x in reply.split())
    return buf.startswith(b"1\n1\nmin_az=0.000000\n") and 0 <= az <= 360


@settings(
    max_examples=120,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(conversation=conversations())
def test_fuzzed_connections_never_crash_the_server_nor_break_the_limits(fuzz_server, conversation):
    srv, inv, notes = fuzz_server
    send_conversation(srv.port, *conversation)
    assert srv.alive
    assert not inv.violations, inv.violations
    assert not [n for n in notes if "internal error" in n], notes


def test_after_the_fuzzing_the_server_still_serves_and_the_antenna_obeyed(fuzz_server):
    srv, inv, notes = fuzz_server
    time.sleep(0.1)
    assert healthy(srv.port)
    assert inv.steps > 0 and not inv.violations
    assert srv.call(lambda: srv.server.stats["commands"]) > 0
    # a huge line is dropped (sent here for certain: the fuzz may send none, and its own may
    # meet another limit first, e.g. a client on probation dropped before 1 KiB arrives).  Not
    # "1" x 3000: "1" is a whole command (dump_caps) and is answered 3000 times.  A newcomer may
    # find the probation pool full of the fuzz's protected clients, so it is sent again until
    # the server has taken one whole
    def dropped():
        return any("without a complete command" in n for n in notes)

    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and not dropped():
        with socket.create_connection(("127.0.0.1", srv.port), timeout=5) as s:
            try:
                s.sendall(b"P 1" + b"0" * 3000)  # an argument that never ends
                s.recv(16)
            except OSError:
                pass
        for _ in range(20):
            if dropped():
                break
            time.sleep(0.05)
    assert dropped(), notes[-5:]
    assert not [n for n in notes if "internal error" in n]
    # many clients were dropped, none is left hanging beyond the ones still pausing
    assert srv.call(lambda: srv.server.clients) <= 64
