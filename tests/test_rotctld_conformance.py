"""Conformance: the same scripted conversation to Hamlib's own ``rotctld -m 1`` (the dummy
rotator, Debian's libhamlib-utils) and to ``vsatctl serve``; the replies must agree, values
aside (positions, limits and info text differ between a dummy and the SF1200).

Hamlib is installed by .ci/run from .ci/system-packages; without it these tests are skipped.
"""

import re
import shutil
import socket
import subprocess
import time

import pytest

from vsatctl.server import Positioner, ServerConfig, ServerThread

ROTCTLD = shutil.which("rotctld")
pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        ROTCTLD is None,
        reason="Hamlib's rotctld not found (apt-get install libhamlib-utils; CI installs it)",
    ),
]

# a_sp2a_lp 123.5 -> "303.500000": one line both servers answer alike, unlike any reply of
# the script; sent after each request, it marks where the request's reply ends
SENTINEL = b"A 123.5\n"


QUICKACK = getattr(socket, "TCP_QUICKACK", None)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def hamlib():
    port = free_port()
    proc = subprocess.Popen(
        [ROTCTLD, "-m", "1", "-T", "127.0.0.1", "-t", str(port)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 10
    while True:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
            break
        except OSError:
            if time.monotonic() > deadline or proc.poll() is not None:
                proc.kill()
                pytest.fail("rotctld -m 1 did not start")
            time.sleep(0.05)
    yield port
    proc.terminate()
    try:
        proc.wait(5)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


@pytest.fixture(scope="module")
def vsatctl(profile):
    cfg = ServerConfig.from_profile(profile, port=0, rate_limit_per_s=1e5, rate_burst=10**5)
    with ServerThread(Positioner(profile), cfg, speed=20.0) as srv:
        yield srv.port


class Session:
    def __init__(self, port):
        self.sock = socket.create_connection(("127.0.0.1", port), timeout=5)
        self.mark = b"303.500000\n"
        self.sock.sendall(b"_\n")
        self.info = self._until(lambda b: b.endswith(b"\n"))  # the get_info text

    def _until(self, done):
        buf = b""
        while not done(buf):
            if QUICKACK is not None:  # no delayed ACK: rotctld's 2nd reply is not held by Nagle
                self.sock.setsockopt(socket.IPPROTO_TCP, QUICKACK, 1)
            chunk = self.sock.recv(65536)
            if not chunk:
                raise ConnectionError(f"closed after {buf!r}")
            buf += chunk
        return buf

    def ask(self, request):
        """The reply to ``request`` (everything before the sentinel's reply)."""
        self.sock.sendall(request + SENTINEL)
        buf = self._until(lambda b: b.endswith(self.mark))
        return buf[: -len(self.mark)]

    def close(self):
        self.sock.close()


_NUMBER = re.compile(rb"-?\d+(?:\.\d+)?")
_FLAG = re.compile(rb"(?:(?:BUSY|MOVING\w*|LIMIT_\w+|OVERLAP_\w+) )+")


_RPRT = re.compile(rb"RPRT (-?\d+)")


def _keep_code(m):
    return b"RPRT " + m.group(1).translate(bytes.maketrans(b"-0123456789", b"mabcdefghij"))


def normalise(reply, info):
    """Values aside: the info text, status flags (the state differs) and every number but
    the RPRT codes."""
    out = reply.replace(info.rstrip(b"\n"), b"INFO")
    out = _FLAG.sub(b"", out)
    out = _RPRT.sub(_keep_code, out)
    return _NUMBER.sub(b"N", out)


def test_the_comparison_keeps_what_matters():
    info = b"x\n"
    assert normalise(b"RPRT 0\n", info) != normalise(b"RPRT -1\n", info)
    assert normalise(b"RPRT -1\n", info) != normalise(b"RPRT -11\n", info)
    assert normalise(b"1.00\n2.00\n", info) == normalise(b"-31.5\n7\n", info)
    assert normalise(b"1.00\n2.00\n", info) != normalise(b"1.00\n", info)
    assert normalise(b"min_az=0.0\n", info) != normalise(b"max_az=0.0\n", info)


# The conversation: the reference probes of rotctld-protocol.md (Appendix A), with targets
# inside both servers' limits (dummy: az -180..450, el 0..90; SF1200: 0..360, 11.6..118).
SCRIPT = [
    # basic short commands
    b"p\n",
    b"P 180 45\n",
    b"p\n",
    b"S\n",
    b"K\n",
    b"M 16 50\n",
    b"S\n",
    b"M 2 50\n",
    b"S\n",
    b"M UP 5\n",
    b"M CCW 5\n",
    b"S\n",
    b"R 1\n",
    # long names
    b"\\dump_state\n",
    b"\\dump_state \n",
    b"\\get_pos\n",
    b"\\set_pos 10 20\n",
    b"\\stop\n",
    b"\\park\n",
    b"\\move 8 10\n",
    b"\\stop\n",
    b"\\get_info\n",
    b"\\reset 1\n",
    b"\\get_status\n",
    # extended response
    b"+p\n",
    b"+\\get_pos\n",
    b"+P 10 20\n",
    b"+\\set_pos 10.5 20.25\n",
    b"+S\n",
    b"+K\n",
    b"+M 16 50\n",
    b"+S\n",
    b"+_\n",
    b"+s\n",
    b"+R 1\n",
    b"+\\dump_state\n",
    b";p\n",
    b"|p\n",
    b",p\n",
    b"*p\n",
    b":p\n",
    b"?p\n",
    b"++p\n",
    b"+;p\n",
    b";\\get_pos\n",
    b"|\\set_pos 10 20\n",
    b";S\n",
    b";P 10 20\n",
    b"|\\dump_state\n",
    b"|_\n",
    # errors
    b"P 500 100\n",
    b"P -181 10\n",
    b"P 10 -1\n",
    b"P 10 200\n",
    b"+P 500 100\n",
    b";P 500 100\n",
    b"P abc def\n",
    b"P abc\np\n",
    b"P - 20\n",
    b"M 3 50\n",
    b"M 32 50\n",
    b"M x y\n",
    b"M up 5\n",
    b"R x\n",
    b"w foo\n",
    b"+w foo bar\n",
    b"u FOO\n",
    b"U FOO 1\n",
    b"x FOO\n",
    b"X FOO 1\n",
    b"C foo 1\n",
    b"\\pause x\n",
    # unknown: no reply at all
    b"Z\n",
    b"\\foo_bar\n",
    b"\\GET_POS\n",
    b"+Z\n",
    b"\\quit\n",
    b"\\\n",
    # numbers
    b"P 10,5 20\n",
    b"+P 10,5,5 20,1\n",
    b"P 1e1 2e1\n",
    b"P +10 20.\n",
    b"P\t15\t16\n",
    b"P .5 20\n",
    b"P 0x10 20\n",
    b"P 1e 20\n",
    b"P 15 20;p\n",
    # issue 30: number forms of other languages, as rotctld's sscanf reads them
    b"P 0x 20\n",
    b"P -0X 20\n",
    b"P 0xg 20\n",
    b"P 0x. 20\n",
    b"P 1_0 20\n",
    b"P 0b101 20\n",
    b"P 1e+ 20\n",
    b"P 1.5e 20\n",
    b"P 15 0x\n",
    # empty lines, CRLF, comments
    b"\n",
    b"\r\n",
    b"\n\n",
    b"# comment p\n",
    b"p\r\n",
    b"S\r\n",
    b"+\\get_pos\r\n",
    # several commands on one line, no newline
    b"p p\n",
    b"S p\n",
    b"P 15 20 p\n",
    b"P 10 20 extra\n",
    b"exit\n",
    b"p",
    b"\\get_pos\\get_pos\n",
    b"\\" + b"a" * 40 + b"p\n",
    # levels, pause, usage
    b"v SPEED\n",
    b"+v SPEED\n",
    b"\\pause 0\n",
    b"+\\pause 0\n",
    b"??\n",
    # locator helpers (pure functions: the values must agree too)
    b"L 10.5 48.2 6\n",
    b"+L -0.0001 -0.0001 12\n",
    b"L 10 48 1\n",
    b"l JN58ue\n",
    b"+l JN58UE00AA00XX\n",
    b"l J\n",
    b"D 10 30 15 1\n",
    b"+D -10 -30 -15 0\n",
    b"d -10.5042\n",
    b"+d 200\n",
    b"E 10 30.25 1\n",
    b"e -200.25\n",
    b"+e 10.5042\n",
    b"B 10 48 11 49\n",
    b"+B -122.3 47.6 151.2 -33.9\n",
    b"B 0 91 0 0\n",
    b"A 45\n",
    b"+A 270\n",
    b"A 400\n",
    b"a 1000\n",
    b"+a -5\n",
]
EXACT = (b"L", b"+L", b"l", b"+l", b"D", b"+D", b"d", b"+d", b"E", b"e", b"+e", b"B", b"+B")
EXACT_ALSO = (b"A", b"+A", b"a", b"+a", b"??")


def exact(request):
    head = request.split(b" ")[0]
    return head in EXACT or head in EXACT_ALSO


def test_the_scripted_conversation_gets_the_same_replies(hamlib, vsatctl):
    ref, ours = Session(hamlib), Session(vsatctl)
    mismatches = []
    try:
        for request in SCRIPT:
            a, b = ref.ask(request), ours.ask(request)
            if exact(request):
                same = a == b
            else:
                same = normalise(a, ref.info) == normalise(b, ours.info)
            if not same:
                mismatches.append((request, a, b))
    finally:
        ref.close()
        ours.close()
    assert not mismatches, "\n".join(
        f"{q!r}: rotctld {a!r} vsatctl {b!r}" for q, a, b in mismatches
    )


def test_the_dump_state_keys_and_shape_agree(hamlib, vsatctl):
    ref, ours = Session(hamlib), Session(vsatctl)
    a, b = ref.ask(b"\\dump_state\n"), ours.ask(b"\\dump_state\n")
    ref.close()
    ours.close()
    keys = [line.split(b"=")[0] for line in a.split(b"\n")]
    assert keys == [line.split(b"=")[0] for line in b.split(b"\n")]
    assert b.split(b"\n")[2:6] == [
        b"min_az=0.000000",
        b"max_az=360.000000",
        b"min_el=11.600000",
        b"max_el=118.000000",
    ]


def test_the_limits_are_inclusive_on_both(hamlib, vsatctl):
    ref, ours = Session(hamlib), Session(vsatctl)
    assert ref.ask(b"P 450 90\n") == ref.ask(b"P -180 0\n") == b"RPRT 0\n"
    assert ours.ask(b"P 360 118\n") == ours.ask(b"P 0 11.6\n") == b"RPRT 0\n"
    assert ref.ask(b"P 450.01 90\n") == ours.ask(b"P 360.01 118\n") == b"RPRT -1\n"
    ref.close()
    ours.close()


def _partial(port):
    s = socket.create_connection(("127.0.0.1", port), timeout=5)
    s.sendall(b"P 15\n")
    s.settimeout(0.3)
    try:
        early = s.recv(64)
    except TimeoutError:
        early = b""
    s.settimeout(5)
    s.sendall(b"20\n")
    late = s.recv(64)
    s.close()
    return early, late


def _quit(port, request):
    s = socket.create_connection(("127.0.0.1", port), timeout=5)
    s.sendall(request)
    data = s.recv(64)  # b'' = closed without a reply
    s.close()
    return data


def _half_close(port):
    s = socket.create_connection(("127.0.0.1", port), timeout=5)
    s.sendall(b"p")
    s.shutdown(socket.SHUT_WR)
    buf = b""
    while chunk := s.recv(4096):
        buf += chunk
    s.close()
    return buf.count(b"\n")


def _banner(port):
    s = socket.create_connection(("127.0.0.1", port), timeout=5)
    s.settimeout(0.3)
    try:
        data = s.recv(64)
    except TimeoutError:
        data = b""
    s.close()
    return data


def test_connection_behaviour_agrees(hamlib, vsatctl):
    for port in (hamlib, vsatctl):
        assert _banner(port) == b""
        assert _partial(port) == (b"", b"RPRT 0\n")  # arguments span lines
        for req in (b"q\n", b"Q\n", b"+q\n"):
            assert _quit(port, req) == b""
        assert _half_close(port) == 2  # answered, then closed
