"""A TCP proxy that stands in for the Wi-Fi between the PC and a brick.

Each chunk read from one side is delivered to the other `delay_ms` plus or minus
`jitter_ms` later (uniform, from a seeded generator per direction), and never before the
chunk ahead of it, so the bytes keep their order. `cut` is the Wi-Fi going away: from then
on nothing is forwarded either way and the sockets stay open, so both ends see silence,
not a close. Standard library only, one thread per direction and connection:

    python -m mazebot.backends.ev3.proxy --to HOST:PORT [--listen HOST:PORT]
        [--delay-ms 15] [--jitter-ms 5] [--seed N]

prints `proxy on HOST:PORT` once it listens (--listen defaults to 127.0.0.1:0, any free
port); SIGUSR1 cuts the link (it prints `link cut`), SIGTERM or SIGINT closes everything.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import queue
import random
import signal
import socket
import sys
import threading
import time
from collections.abc import Sequence
from types import FrameType, TracebackType

from mazebot.address import address_problem, parse_address
from mazebot.errors import MazebotError

CHUNK = 65536
PROG = "python -m mazebot.backends.ev3.proxy"
Address = tuple[str, int]
_END = (math.inf, None)  # a writer's last item: stop


def check_delays(delay_ms: float, jitter_ms: float) -> None:
    """A delay and a jitter that never make a chunk arrive before it was sent."""
    for flag, value in (("--delay-ms", delay_ms), ("--jitter-ms", jitter_ms)):
        if not (math.isfinite(value) and value >= 0):
            raise MazebotError(f"{flag} {value:g}: expected a number of milliseconds, 0 or more")
    if jitter_ms > delay_ms:
        raise MazebotError(
            f"--jitter-ms {jitter_ms:g} is more than --delay-ms {delay_ms:g}: "
            "a chunk cannot arrive before it was sent"
        )


def endpoint(flag: str, text: str, any_port: bool = False) -> Address:
    """HOST:PORT of a flag, parsed with mazebot.address; `any_port` allows port 0 (any free
    one). MazebotError names the flag and what was expected."""
    wanted = text[:-2] if any_port and text.endswith(":0") else text
    if problem := address_problem(wanted):
        raise MazebotError(f"{flag} {text!r}: {problem}")
    host, port = parse_address(wanted, default_port=-1)
    if port == -1 and not any_port:
        raise MazebotError(f"{flag} {text!r}: give the port too, HOST:PORT")
    return host, max(port, 0)


def shown(address: Address) -> str:
    """host:port, an IPv6 host in brackets."""
    host, port = address
    return f"[{host}]:{port}" if ":" in host else f"{host}:{port}"


def _family(host: str) -> socket.AddressFamily:
    return socket.AF_INET6 if ":" in host else socket.AF_INET


def _close(sock: socket.socket) -> None:
    """Shut a socket down (which wakes a thread blocked reading it), then close it."""
    with contextlib.suppress(OSError):
        sock.shutdown(socket.SHUT_RDWR)
    sock.close()


class _Pipe:
    """One direction of one connection: a reader stamps each chunk with the time it is
    due, a writer delivers the chunks in order, each no sooner than it is due."""

    def __init__(
        self, connection: _Connection, source: socket.socket, sink: socket.socket, key: str
    ) -> None:
        self.connection, self.proxy = connection, connection.proxy
        self.source, self.sink, self.key = source, sink, key
        seed = self.proxy.seed
        self.rng = random.Random(f"{seed}/{key}") if seed is not None else random.Random()
        self.chunks: queue.Queue[tuple[float, bytes | None]] = queue.Queue()
        self._due = 0.0
        self.threads = [
            threading.Thread(target=self._read, name=f"proxy read {key}", daemon=True),
            threading.Thread(target=self._write, name=f"proxy write {key}", daemon=True),
        ]

    def start(self) -> None:
        for thread in self.threads:
            thread.start()

    def _draw_s(self) -> float:
        """This chunk's delay, in seconds; recorded in `proxy.delays`."""
        proxy = self.proxy
        delay_ms = self.rng.uniform(
            proxy.delay_ms - proxy.jitter_ms, proxy.delay_ms + proxy.jitter_ms
        )
        delay_s = max(0.0, delay_ms) / 1000.0
        proxy.delays.setdefault(self.key, []).append(delay_s)
        return delay_s

    def _read(self) -> None:
        """Read until the end, the cut (then stay silent) or the proxy's stop."""
        proxy = self.proxy
        while not proxy.is_cut:
            try:
                data = self.source.recv(CHUNK)
            except OSError:
                data = b""
            if proxy.is_cut or proxy.stopping.is_set():
                break
            self._due = max(time.monotonic() + self._draw_s(), self._due)
            self.chunks.put((self._due, data))
            if not data:
                return
        proxy.stopping.wait()  # cut: the socket stays open and unread

    def _write(self) -> None:
        """Deliver each chunk when it is due; an empty chunk passes the end on."""
        try:
            self._deliver()
        except OSError:  # the other end is gone: so is the connection
            self.connection.close()
        finally:
            self.connection.finished()

    def _deliver(self) -> None:
        stopping = self.proxy.stopping
        while True:
            due, data = self.chunks.get()
            if data is None:
                return
            while (left := due - time.monotonic()) > 0:
                if stopping.wait(left):
                    return
            if self.proxy.is_cut:
                continue  # lost on the way
            if not data:
                self.sink.shutdown(socket.SHUT_WR)
                return
            self.sink.sendall(data)


class _Connection:
    """A client and its connection to `to`, a pipe each way; closed when both ends have
    finished (or one fails)."""

    def __init__(
        self, proxy: LatencyProxy, client: socket.socket, upstream: socket.socket, number: int
    ) -> None:
        self.proxy, self.sockets = proxy, (client, upstream)
        self.pipes = (
            _Pipe(self, client, upstream, f"{number}>"),
            _Pipe(self, upstream, client, f"{number}<"),
        )
        self._running = len(self.pipes)
        self._lock = threading.Lock()

    def start(self) -> None:
        for pipe in self.pipes:
            pipe.start()

    def finished(self) -> None:
        """One pipe's writer is done; when both are, the sockets close."""
        with self._lock:
            self._running -= 1
            last = self._running == 0
        if last:
            self.close()
            self.proxy.forget(self)

    def close(self) -> None:
        for sock in self.sockets:
            _close(sock)


class LatencyProxy:
    """Forwards TCP connections from `listen` to `to` with delay +- jitter per chunk.

    `start` returns the address it listens on; `cut` silences every connection (and those
    made later); `stop` closes everything. `delays` holds the delays drawn (seconds), per
    direction, keyed `N>` (connection N, towards `to`) and `N<` (back)."""

    def __init__(
        self,
        to: Address,
        listen: Address = ("127.0.0.1", 0),
        delay_ms: float = 15.0,
        jitter_ms: float = 5.0,
        seed: int | None = None,
    ) -> None:
        check_delays(delay_ms, jitter_ms)
        self.to, self.listen = to, listen
        self.delay_ms, self.jitter_ms, self.seed = delay_ms, jitter_ms, seed
        self.delays: dict[str, list[float]] = {}
        self.stopping = threading.Event()
        self._cut = threading.Event()
        self._listener: socket.socket | None = None
        self._held: list[socket.socket] = []  # clients that came after the cut
        self._connections: list[_Connection] = []
        self._lock = threading.Lock()
        self._accepting = threading.Thread(target=self._accept, name="proxy accept", daemon=True)

    @property
    def is_cut(self) -> bool:
        return self._cut.is_set()

    @property
    def address(self) -> Address:
        """Where it listens (after `start`)."""
        assert self._listener is not None, "start the proxy first"
        host, port = self._listener.getsockname()[:2]
        return str(host), int(port)

    def start(self) -> Address:
        """Listen and accept connections in the background; OSError if it cannot bind."""
        host, port = self.listen
        listener = socket.socket(_family(host), socket.SOCK_STREAM)
        try:
            listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            listener.bind((host, port))
            listener.listen(8)
        except OSError:
            listener.close()
            raise
        listener.settimeout(0.1)  # so that the accepting thread sees `stop`
        self._listener = listener
        self._accepting.start()
        return self.address

    def cut(self) -> None:
        """The Wi-Fi goes away: nothing is forwarded from now on; the sockets stay open."""
        self._cut.set()

    def stop(self) -> None:
        """Close the listener and every connection, and end the threads."""
        self.stopping.set()
        if self._accepting.is_alive():
            self._accepting.join(5)
        with self._lock:
            held, connections = list(self._held), list(self._connections)
        for sock in held:
            _close(sock)
        for connection in connections:
            connection.close()
            for pipe in connection.pipes:
                pipe.chunks.put(_END)
        for connection in connections:
            for pipe in connection.pipes:
                for thread in pipe.threads:
                    thread.join(5)
        if self._listener is not None:
            self._listener.close()

    def forget(self, connection: _Connection) -> None:
        """A connection that has ended, and closed its sockets."""
        with self._lock:
            if connection in self._connections:
                self._connections.remove(connection)

    def __enter__(self) -> LatencyProxy:
        if self._listener is None:
            self.start()
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        self.stop()

    def _accept(self) -> None:
        assert self._listener is not None
        number = 0
        while not self.stopping.is_set():
            try:
                client, _ = self._listener.accept()
            except TimeoutError:
                continue
            except OSError:
                return
            client.setblocking(True)
            self._connect(client, number)
            number += 1

    def _connect(self, client: socket.socket, number: int) -> None:
        """Connect `client` through to `to`; a cut link only holds it, silent."""
        if self.is_cut:
            with self._lock:
                self._held.append(client)
            return
        try:
            upstream = socket.create_connection(self.to, timeout=10)
        except OSError:
            _close(client)  # nothing at `to`: the client sees its connection close
            return
        upstream.settimeout(None)
        connection = _Connection(self, client, upstream, number)
        with self._lock:
            self._connections.append(connection)
        connection.start()


# -- the process


class _Signals:
    """SIGUSR1 cuts the link; SIGTERM and SIGINT end the process."""

    def __init__(self, proxy: LatencyProxy) -> None:
        self.proxy = proxy
        self.ending = threading.Event()
        signal.signal(signal.SIGUSR1, self._cut)
        signal.signal(signal.SIGTERM, self._end)
        signal.signal(signal.SIGINT, self._end)

    def _cut(self, signum: int, frame: FrameType | None) -> None:
        self.proxy.cut()
        print("link cut", flush=True)

    def _end(self, signum: int, frame: FrameType | None) -> None:
        self.ending.set()


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=PROG, description="Forward TCP with Wi-Fi-like latency; SIGUSR1 cuts the link."
    )
    parser.add_argument("--to", required=True, metavar="HOST:PORT", help="where to forward")
    parser.add_argument(
        "--listen", default="127.0.0.1:0", metavar="HOST:PORT", help="port 0: any free one"
    )
    parser.add_argument("--delay-ms", type=float, default=15.0, help="mean one-way delay")
    parser.add_argument("--jitter-ms", type=float, default=5.0, help="delay +- this, uniform")
    parser.add_argument("--seed", type=int, help="seed of the jitter")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """The process: listen, say where, forward until SIGTERM/SIGINT. Exit 2 for bad input."""
    args = _parser().parse_args(argv)
    try:
        to = endpoint("--to", args.to)
        listen = endpoint("--listen", args.listen, any_port=True)
        proxy = LatencyProxy(to, listen, args.delay_ms, args.jitter_ms, args.seed)
        proxy.start()
    except MazebotError as error:
        for problem in error.problems:
            print(f"{PROG}: error: {problem}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"{PROG}: error: --listen {args.listen}: {exc.strerror}", file=sys.stderr)
        return 2
    signals = _Signals(proxy)
    print(f"proxy on {shown(proxy.address)}", flush=True)
    try:
        while not signals.ending.wait(0.2):
            pass
    finally:
        proxy.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
