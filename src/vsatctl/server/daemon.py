"""The TCP side of ``vsatctl serve``: an asyncio rotctld server in front of a positioner.

Every connection is independent (its own parser, its own rate limit) and drives the one shared
:class:`~vsatctl.server.positioner.Positioner`, which a :class:`RealTimeDriver` task advances in
real time.  Policies (all documented in the README):

* **No banner, nothing unsolicited**: the server only answers commands, one write per reply.
* **Unknown commands get no reply**, as in Hamlib (the connection stays open).
* **Disconnects**: what a client commanded stays commanded.  A client that disconnects, is
  dropped or times out leaves the antenna moving to the last target it was given (rotctl
  itself sends ``P`` and disconnects at once); only ``S`` (or a new target) stops it.  A
  command that was completely received before the end of the connection is executed (as
  rotctld answers what it has read before an EOF); a partial one is discarded.
* **Limits per client**: more than ``max_pending_bytes`` of input that does not complete a
  command (a line longer than 1 KiB, an argument that never ends) drops the client; a
  command begun but not completed within ``command_timeout_s`` (a client trickling bytes
  without a newline) drops it; no input for ``idle_timeout_s`` drops it; commands beyond
  ``rate_limit_per_s`` (after a burst of ``rate_burst``) are delayed, not refused, and the
  client is not read meanwhile.
* **Slots go to clients that complete commands**: ``max_clients`` connections are served.
  Beyond them a newcomer is admitted on probation (up to ``probation_factor`` (4) times
  ``max_clients`` of them, at most 512; when that pool is full the oldest probationer
  makes way, unless it arrived less than ``probation_protect_s`` (0.5 s) before).  A
  probationer must complete a command within ``first_command_grace_s`` (1 s) or is
  dropped; when it does, it takes the slot of a served client that has completed no
  command in its first second (the longest connected), else of the one longest without a
  command if over ``evict_after_s`` (2 s), and its command is answered; if every served
  client is at work, it is closed unanswered.  Slow, silent or reconnecting clients thus
  churn on probation and cannot hold a slot against a client that completes commands.
"""

from __future__ import annotations

import asyncio
import contextlib
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, fields, replace

from ..profile import Profile, Server
from . import rotctld as proto
from .positioner import Positioner, PositionerBackend, RealTimeDriver
from .telemetry import Telemetry

#: the ``[server]`` defaults (those of the built-in profile), the one place they are written
_SERVER = Server()


@dataclass(frozen=True)
class ServerConfig:
    """Where to listen and the per-client limits (defaults: the profile's ``[server]``)."""

    host: str = "127.0.0.1"
    port: int = proto.DEFAULT_PORT
    max_clients: int = _SERVER.max_clients
    idle_timeout_s: float = _SERVER.idle_timeout_s
    rate_limit_per_s: float = _SERVER.rate_limit_per_s
    rate_burst: int = _SERVER.rate_burst
    max_pending_bytes: int = _SERVER.max_pending_bytes
    read_chunk_bytes: int = 1024
    max_pause_s: float = 10.0
    command_timeout_s: float = _SERVER.command_timeout_s
    evict_after_s: float = 2.0
    first_command_grace_s: float = 1.0
    probation_protect_s: float = 0.5
    probation_factor: int = 4

    @classmethod
    def from_profile(cls, profile: Profile, **overrides) -> ServerConfig:
        # the limits the profile's [server] sets (its trajectory_* keys are the stops')
        s, mine = profile.server, (f.name for f in fields(cls))
        base = cls(**{k: getattr(s, k) for k in mine if k in type(s).model_fields})
        return replace(base, **{k: v for k, v in overrides.items() if v is not None})


# the commands that act on the antenna: each one is a telemetry event
_LOGGED = frozenset(("set_pos", "stop", "park", "move", "reset", "set_level"))


class TokenBucket:
    """``rate`` events per second after a burst of ``burst``; :meth:`acquire` waits its turn."""

    def __init__(self, rate: float, burst: int, clock: Callable[[], float] = time.monotonic):
        self.rate, self.burst, self.clock = float(rate), float(burst), clock
        self.tokens = float(burst)
        self._last = clock()
        self.delayed = 0

    def _refill(self) -> None:
        now = self.clock()
        self.tokens = min(self.burst, self.tokens + (now - self._last) * self.rate)
        self._last = now

    async def acquire(self) -> None:
        self._refill()
        if self.tokens < 1.0:
            self.delayed += 1
            await asyncio.sleep((1.0 - self.tokens) / self.rate)
            self._refill()
        self.tokens -= 1.0


@dataclass
class _Client:
    name: str
    writer: asyncio.StreamWriter
    task: asyncio.Task | None
    last_command: float = 0.0  # monotonic time of the last completed command (or connect)
    commands: int = 0
    evicted: bool = False
    connected: float = 0.0
    probation: bool = False  # admitted beyond max_clients: must complete a command first


def _peer_name(writer: asyncio.StreamWriter) -> str:
    peer = writer.get_extra_info("peername")
    if isinstance(peer, tuple) and len(peer) >= 2:
        host, port = peer[0], peer[1]
        return f"[{host}]:{port}" if ":" in str(host) else f"{host}:{port}"
    return str(peer)


class PositionerServer:
    """A rotctld server (Hamlib 4.5 protocol) driving ``positioner`` in real time.

    ``async with PositionerServer(...) as srv:`` starts listening and the real-time task;
    :attr:`port` is the bound port (ask for port 0 to get a free one).  ``log`` receives one
    line per notable incident (a refused or dropped client).
    """

    def __init__(
        self,
        positioner: Positioner,
        config: ServerConfig | None = None,
        *,
        speed: float = 1.0,
        telemetry: Telemetry | None = None,
        log: Callable[[str], None] | None = None,
        after_step: Callable[[], None] | None = None,
    ):
        self.positioner = positioner
        self.config = config or ServerConfig.from_profile(positioner.profile)
        self.telemetry = telemetry
        self.log = log
        hooks = [h for h in (telemetry.after_step if telemetry else None, after_step) if h]
        if len(hooks) > 1:

            def each_step() -> None:
                for h in hooks:
                    h()

        else:
            each_step = hooks[0] if hooks else None
        self.driver = RealTimeDriver(positioner, speed, after_step=each_step)
        self.options = proto.Options(max_pause_s=self.config.max_pause_s)
        self._clients: dict[int, _Client] = {}
        self._probation: dict[int, _Client] = {}
        self._server: asyncio.Server | None = None
        self._stop = asyncio.Event()
        self._driver_task: asyncio.Task | None = None
        self.addresses: list[tuple] = []
        self.stats = {"connections": 0, "refused": 0, "dropped": 0, "commands": 0}

    # --- lifecycle ------------------------------------------------------------------------
    async def start(self) -> None:
        cfg = self.config
        self._server = await asyncio.start_server(
            self._handle, cfg.host, cfg.port, reuse_address=True
        )
        self.addresses = [s.getsockname() for s in self._server.sockets]
        self._driver_task = asyncio.create_task(self.driver.run(self._stop))
        self._driver_task.add_done_callback(self._driver_done)
        if self.telemetry is not None:
            self.telemetry.event(
                "start",
                listen=self.listen_text,
                speed=self.driver.speed,
                profile=self.positioner.profile.name,
            )
            self.telemetry.sample()

    def _driver_done(self, task: asyncio.Task) -> None:
        if not task.cancelled() and task.exception() is not None:
            err = task.exception()
            self.stats["driver_error"] = f"{type(err).__name__}: {err}"
            self._note(f"the real-time loop stopped: {type(err).__name__}: {err}")

    @property
    def port(self) -> int:
        return self.addresses[0][1]

    @property
    def listen_text(self) -> str:
        parts = []
        for a in self.addresses:
            host, port = a[0], a[1]
            parts.append(f"[{host}]:{port}" if ":" in str(host) else f"{host}:{port}")
        return ", ".join(parts)

    @property
    def clients(self) -> int:
        return len(self._clients)

    async def close(self) -> None:
        """Stop listening, close every client, stop the real-time task."""
        if self._server is not None:
            self._server.close()
        everyone = [*self._clients.values(), *self._probation.values()]
        tasks = [c.task for c in everyone if c.task is not None]
        for c in everyone:
            c.writer.close()
        for t in tasks:
            t.cancel()
        await asyncio.gather(*tasks, return_exceptions=True)
        self._stop.set()
        if self._driver_task is not None:
            with contextlib.suppress(Exception):  # already reported by _driver_done
                await self._driver_task
            self._driver_task = None
        if self._server is not None:
            await self._server.wait_closed()
            self._server = None

    async def __aenter__(self) -> PositionerServer:
        await self.start()
        return self

    async def __aexit__(self, *exc) -> None:
        await self.close()

    # --- connections ----------------------------------------------------------------------
    def _note(self, text: str) -> None:
        if self.log is not None:
            self.log(text)

    def _event(self, client: str, name: str, fields: dict) -> None:
        if self.telemetry is not None:
            self.telemetry.event(name, client=client, **fields)

    async def _handle(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        name = _peer_name(writer)
        cfg = self.config
        now = time.monotonic()
        key = id(writer)
        client = _Client(name, writer, asyncio.current_task(), now, connected=now)
        if len(self._clients) < cfg.max_clients:
            self._clients[key] = client
        elif self._admit_on_probation(client):
            client.probation = True
            self._probation[key] = client
        else:
            self.stats["refused"] += 1
            self._note(f"refused {name}: {cfg.max_clients} clients already connected")
            self._event(name, "refuse", {"reason": "max_clients"})
            writer.close()
            with contextlib.suppress(Exception):
                await writer.wait_closed()
            return
        self.stats["connections"] += 1
        self._event(name, "connect", {})
        reason = "closed"
        try:
            reason = await self._session(client, reader, writer)
        except asyncio.CancelledError:
            # close() and eviction cancel a client; ending quietly keeps asyncio's stream
            # callback from reporting the cancelled task as an error
            reason = "evicted" if client.evicted else "server shutdown"
        except (ConnectionError, OSError, TimeoutError) as err:
            reason = f"connection error ({type(err).__name__})"
        except Exception as err:  # a bug must cost this client its connection, not the server
            reason = f"internal error ({type(err).__name__}: {err})"
            self._note(f"dropped {name}: {reason}")
        finally:
            self._clients.pop(key, None)
            self._probation.pop(key, None)
            writer.close()
            self._event(name, "disconnect", {"reason": reason})
        with contextlib.suppress(Exception, asyncio.CancelledError):
            await asyncio.wait_for(writer.wait_closed(), 1.0)

    def _admit_on_probation(self, client: _Client) -> bool:
        """Room for one more unproven client beyond max_clients (the oldest unprotected
        probationer makes way when the pool is full)."""
        cfg = self.config
        # at most 512 on probation: file descriptors stay well inside the usual 1024 limit
        if len(self._probation) < min(cfg.probation_factor * cfg.max_clients, 512):
            return True
        oldest = min(self._probation.values(), key=lambda c: c.connected)
        if client.connected - oldest.connected < cfg.probation_protect_s:
            return False
        self._drop(oldest, f"dropped {oldest.name}: no command yet, its place goes to a newcomer")
        return True

    def _drop(self, victim: _Client, note: str) -> None:
        victim.evicted = True
        self.stats["evicted"] = self.stats.get("evicted", 0) + 1
        self._note(note)
        for pool in (self._clients, self._probation):
            for key, c in list(pool.items()):
                if c is victim:
                    pool.pop(key)  # the place is free now, not when the task ends
        victim.writer.close()
        if victim.task is not None:
            victim.task.cancel()

    def _promote(self, client: _Client) -> bool:
        """Give a probationer that completed a command a slot: a free one, else that of an
        established client without any command after its grace (the longest connected), else
        that of the client longest without a command if over ``evict_after_s``."""
        cfg = self.config
        if len(self._clients) >= cfg.max_clients:
            now = time.monotonic()
            live = [c for c in self._clients.values() if not c.evicted]
            never = [
                c
                for c in live
                if c.commands == 0 and now - c.connected >= cfg.first_command_grace_s
            ]
            stale = [c for c in live if now - c.last_command >= cfg.evict_after_s]
            pool = never or stale
            if not pool:
                return False
            victim = min(pool, key=lambda c: c.last_command)
            self._drop(
                victim,
                f"dropped {victim.name}: no complete command for "
                f"{now - victim.last_command:.1f} s, its slot goes to {client.name}",
            )
        for key, c in list(self._probation.items()):
            if c is client:
                self._probation.pop(key)
                self._clients[key] = client
        client.probation = False
        return True

    async def _session(
        self, client: _Client, reader: asyncio.StreamReader, writer: asyncio.StreamWriter
    ) -> str:
        cfg = self.config
        name = client.name
        parser = proto.RotctldParser()
        bucket = TokenBucket(cfg.rate_limit_per_s, cfg.rate_burst)
        backend = PositionerBackend(self.positioner)
        begun: float | None = None  # when the pending, incomplete command began
        while True:
            if begun is not None:
                timeout = begun + cfg.command_timeout_s - time.monotonic()
            else:
                timeout = cfg.idle_timeout_s
            if client.probation:
                timeout = min(
                    timeout, client.connected + cfg.first_command_grace_s - time.monotonic()
                )
            try:
                if timeout <= 0:
                    raise TimeoutError
                data = await asyncio.wait_for(reader.read(cfg.read_chunk_bytes), timeout)
            except TimeoutError:
                self.stats["dropped"] += 1
                if client.probation:
                    self._note(
                        f"dropped {name}: no command within {cfg.first_command_grace_s:g} s "
                        f"while {cfg.max_clients} clients are connected"
                    )
                    return "no command on probation"
                if begun is not None:
                    self._note(
                        f"dropped {name}: a command not completed within "
                        f"{cfg.command_timeout_s:g} s"
                    )
                    return "command timeout"
                self._note(f"dropped {name}: no input for {cfg.idle_timeout_s:g} s")
                return "idle timeout"
            if data:
                parser.feed(data)
            else:
                parser.feed_eof()
            while (event := parser.next()) is not None:
                if isinstance(event, proto.Blank):
                    continue
                if isinstance(event, proto.End):
                    return "end of input"
                await bucket.acquire()
                if isinstance(event, proto.Quit):
                    return "quit"
                if isinstance(event, proto.Unknown):
                    continue  # as rotctld: no reply at all
                if client.probation and not self._promote(client):
                    self.stats["refused"] += 1
                    self._note(f"refused {name}: {cfg.max_clients} clients already at work")
                    return "refused"
                client.last_command = time.monotonic()  # a known command holds the slot
                client.commands += 1
                self.stats["commands"] += 1
                reply = proto.execute(event, backend, self.options)
                if isinstance(event, proto.Command) and event.entry.name in _LOGGED:
                    args = [a for a in event.args if a is not None]
                    self._event(name, event.entry.name, {"args": args, "result": reply.code})
                if reply.delay_s:
                    await asyncio.sleep(reply.delay_s)
                if reply.data:
                    writer.write(reply.data)  # one reply, one write (Gpredict reads once)
                    await asyncio.wait_for(writer.drain(), cfg.idle_timeout_s)
            if not data:
                return "end of input"
            if not parser.partial_command:
                begun = None
            elif begun is None:
                begun = time.monotonic()
            if parser.pending > cfg.max_pending_bytes:
                self.stats["dropped"] += 1
                self._note(
                    f"dropped {name}: more than {cfg.max_pending_bytes} bytes without a "
                    "complete command"
                )
                return "input too long"
            await asyncio.sleep(0)  # let the real-time task and other clients run


class ServerThread:
    """A :class:`PositionerServer` on its own event loop in a background thread.

    For tests and scripts that talk to the digital twin with ordinary blocking sockets (or
    ``rotctl``)::

        with ServerThread(Positioner(), ServerConfig(port=0), speed=20) as srv:
            sock = socket.create_connection(("127.0.0.1", srv.port))
            ...
            el = srv.call(lambda: srv.positioner.elevation_deg)  # read in the loop's thread

    Leaving the ``with`` block closes the clients and the server and joins the thread.
    """

    def __init__(self, positioner: Positioner, config: ServerConfig | None = None, **kwargs):
        self.positioner = positioner
        self._args = (positioner, config)
        self._kwargs = kwargs
        self._ready = threading.Event()
        self._loop: asyncio.AbstractEventLoop | None = None
        self._stop: asyncio.Event | None = None
        self._error: BaseException | None = None
        self.server: PositionerServer | None = None
        self._thread = threading.Thread(target=self._main, name="vsatctl-serve", daemon=True)

    def _main(self) -> None:
        async def run() -> None:
            self._loop = asyncio.get_running_loop()
            self._stop = asyncio.Event()
            self.server = PositionerServer(*self._args, **self._kwargs)
            try:
                await self.server.start()
            except BaseException as err:  # reported to the starting thread
                self._error = err
                self._ready.set()
                return
            self._ready.set()
            try:
                await self._stop.wait()
            finally:
                await self.server.close()

        asyncio.run(run())

    def start(self) -> ServerThread:
        self._thread.start()
        self._ready.wait(10.0)
        if self._error is not None:
            raise self._error
        return self

    def stop(self) -> None:
        if self._loop is not None and self._stop is not None and self._thread.is_alive():
            self._loop.call_soon_threadsafe(self._stop.set)
        self._thread.join(10.0)

    def __enter__(self) -> ServerThread:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    @property
    def port(self) -> int:
        return self.server.port

    @property
    def alive(self) -> bool:
        return self._thread.is_alive()

    def call(self, fn: Callable[[], object], timeout: float = 10.0):
        """Run ``fn()`` in the server's thread (between periods) and return its result."""

        async def wrapper():
            return fn()

        return asyncio.run_coroutine_threadsafe(wrapper(), self._loop).result(timeout)


__all__ = ["PositionerServer", "ServerConfig", "ServerThread", "TokenBucket"]
