"""Slow and abusive clients cannot lock the daemon out (issue 18).  127.0.0.1 only, bounded."""

from __future__ import annotations

import socket
import threading
import time

import pytest

from vsatctl.server import Positioner, ServerConfig, ServerThread

P_REPLY = b"180.00\n20.00\n"  # the park position of the built-in profile


def connect(port, timeout=5.0):
    s = socket.create_connection(("127.0.0.1", port), timeout=timeout)
    s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    return s


def ask(sock, data):
    sock.sendall(data)
    return sock.recv(4096)


class Tricklers:
    """``n`` clients that each begin a command and then send one byte of it a second, never
    a newline; with ``reconnect`` a closed one connects again at once (an abuser)."""

    def __init__(self, port: int, n: int, reconnect: bool):
        self.port, self.n, self.reconnect = port, n, reconnect
        self.socks: list[socket.socket | None] = [None] * n
        self.stop = threading.Event()
        self.connects = 0
        self.thread = threading.Thread(target=self._run, daemon=True)

    def _open(self, i):
        try:
            self.socks[i] = connect(self.port, 2.0)
            self.socks[i].sendall(b"P 1")  # a command begun, whose argument never ends
            self.connects += 1
        except OSError:
            self.socks[i] = None

    def _run(self):
        for i in range(self.n):
            self._open(i)
        while not self.stop.wait(1.0):
            for i, s in enumerate(self.socks):
                if s is None:
                    if self.reconnect:
                        self._open(i)
                    continue
                try:
                    s.sendall(b"1")  # one byte a second, never a newline
                except OSError:
                    s.close()
                    self.socks[i] = None
                    if self.reconnect:
                        self._open(i)

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.stop.set()
        self.thread.join(10)
        for s in self.socks:
            if s is not None:
                s.close()


@pytest.fixture
def srv(profile):
    cfg = ServerConfig.from_profile(profile, port=0, command_timeout_s=4.0)
    with ServerThread(Positioner(profile), cfg, speed=20) as s:
        yield s


@pytest.mark.parametrize("reconnect", [False, True], ids=["stay", "reconnect"])
def test_a_normal_client_is_served_while_100_slow_clients_are_connected(srv, reconnect):
    with Tricklers(srv.port, 100, reconnect) as slow:
        deadline = time.monotonic() + 10
        while slow.connects < 100 and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(2.5)  # past evict_after_s: the slow clients hold slots without commands
        t0 = time.monotonic()
        c = connect(srv.port)
        assert ask(c, b"p\n") == P_REPLY
        assert time.monotonic() - t0 < 2.0
        # it keeps its slot while it works, through the churn of the abusers
        for _ in range(6):
            time.sleep(0.5)
            assert ask(c, b"p\n") == P_REPLY
        c.close()
        clients = srv.call(lambda: srv.server.clients)
        assert clients <= srv.server.config.max_clients
        stats = srv.call(lambda: dict(srv.server.stats))
        assert stats.get("evicted", 0) >= 1


def test_a_command_trickled_without_newline_is_dropped_at_its_deadline(srv):
    s = connect(srv.port)
    s.sendall(b"P 1")
    t0 = time.monotonic()
    closed_at = None
    s.settimeout(0.5)
    while time.monotonic() - t0 < 10:
        try:
            s.sendall(b"1")  # an argument that never ends: a byte every 0.3 s resets nothing
        except OSError:
            closed_at = time.monotonic()
            break
        try:
            if s.recv(10) == b"":
                closed_at = time.monotonic()
                break
        except TimeoutError:
            pass
        time.sleep(0.3)
    assert closed_at is not None
    assert 3.5 < closed_at - t0 < 7.0  # command_timeout_s = 4


def test_working_clients_keep_their_slots_and_the_newcomer_is_refused(profile):
    cfg = ServerConfig.from_profile(profile, port=0, max_clients=3)
    with ServerThread(Positioner(profile), cfg, speed=20) as srv:
        workers = [connect(srv.port) for _ in range(3)]
        for w in workers:
            assert ask(w, b"p\n") == P_REPLY
        late = connect(srv.port)
        late.settimeout(2.0)
        assert late.recv(10) == b""  # closed: every slot completed a command just now
        for w in workers:
            assert ask(w, b"p\n") == P_REPLY
            w.close()
        late.close()


def test_a_silent_client_yields_its_slot_to_a_newcomer(profile):
    cfg = ServerConfig.from_profile(profile, port=0, max_clients=2)
    with ServerThread(Positioner(profile), cfg, speed=20) as srv:
        silent = connect(srv.port)
        worker = connect(srv.port)
        assert ask(worker, b"p\n") == P_REPLY
        time.sleep(2.3)
        assert ask(worker, b"p\n") == P_REPLY  # the worker stays recent
        newcomer = connect(srv.port)
        assert ask(newcomer, b"p\n") == P_REPLY
        silent.settimeout(2.0)
        assert silent.recv(10) == b""  # the silent one was dropped for it
        assert ask(worker, b"p\n") == P_REPLY
        for s in (worker, newcomer, silent):
            s.close()
