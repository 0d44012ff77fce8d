"""The latency proxy (mazebot.backends.ev3.proxy) that stands in for Wi-Fi: delayed, in
order, intact, and silent once cut; in-process (`LatencyProxy`) and as a process."""

from __future__ import annotations

import os
import random
import selectors
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator

import pytest
from mazebot.backends.ev3.proxy import LatencyProxy, main

Address = tuple[str, int]
DEADLINE_S = 120.0  # far above any start-up or transfer, however busy the machine
SILENCE_S = 0.5  # how long an end listens to hear nothing: many times the delays here


class EchoServer:
    """A loopback server that sends back whatever each connection sends it."""

    def __init__(self) -> None:
        self.listener = socket.create_server(("127.0.0.1", 0))
        self.address: Address = self.listener.getsockname()[:2]
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self) -> None:
        while True:
            try:
                sock, _ = self.listener.accept()
            except OSError:
                return
            threading.Thread(target=self._echo, args=(sock,), daemon=True).start()

    @staticmethod
    def _echo(sock: socket.socket) -> None:
        with sock:
            while data := sock.recv(65536):
                sock.sendall(data)

    def close(self) -> None:
        self.listener.close()


@pytest.fixture
def echo() -> Iterator[EchoServer]:
    server = EchoServer()
    yield server
    server.close()


def connect(address: Address) -> socket.socket:
    sock = socket.create_connection(address, timeout=DEADLINE_S)
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    return sock


def receive(sock: socket.socket, size: int) -> bytes:
    """Exactly `size` bytes (fewer only if the connection closes)."""
    data = b""
    while len(data) < size and (chunk := sock.recv(size - len(data))):
        data += chunk
    return data


def round_trip(sock: socket.socket, message: bytes) -> float:
    """Seconds from sending `message` to having it back."""
    began = time.monotonic()
    sock.sendall(message)
    assert receive(sock, len(message)) == message
    return time.monotonic() - began


def test_bytes_arrive_intact_and_in_order(echo: EchoServer) -> None:
    rng = random.Random(5)
    chunks = [rng.randbytes(rng.randint(1, 5000)) for _ in range(300)]
    sent = b"".join(chunks)
    with LatencyProxy(echo.address, delay_ms=4, jitter_ms=4, seed=1) as proxy:
        with connect(proxy.address) as sock:
            writer = threading.Thread(target=lambda: [sock.sendall(c) for c in chunks])
            writer.start()
            received = receive(sock, len(sent))
            writer.join()
        assert len(proxy.delays["0>"]) > 1  # it was chunked, and each chunk delayed anew
    assert received == sent


def test_each_round_trip_takes_at_least_twice_the_least_delay(echo: EchoServer) -> None:
    proxy = LatencyProxy(echo.address, delay_ms=30, jitter_ms=10, seed=2)
    with proxy, connect(proxy.address) as sock:
        times = [round_trip(sock, b"tick %d" % n) for n in range(5)]
    assert min(times) >= 2 * (0.030 - 0.010)


def test_the_jitter_is_seeded(echo: EchoServer) -> None:
    def delays(seed: int) -> list[float]:
        with LatencyProxy(echo.address, delay_ms=20, jitter_ms=5, seed=seed) as proxy:
            with connect(proxy.address) as sock:
                for n in range(8):  # one chunk at a time, each way
                    round_trip(sock, b"request %d" % n)
            return proxy.delays["0>"][:8] + proxy.delays["0<"][:8]

    first = delays(11)
    assert delays(11) == first
    assert delays(12) != first
    assert all(0.015 <= d <= 0.025 for d in first) and len(set(first)) == len(first)


@pytest.fixture
def pair() -> Iterator[tuple[socket.socket, socket.socket, LatencyProxy]]:
    """A client and the server end of its connection through a proxy (3 ms +- 1 ms)."""
    with socket.create_server(("127.0.0.1", 0)) as listener:
        listener.settimeout(DEADLINE_S)
        proxy = LatencyProxy(listener.getsockname()[:2], delay_ms=3, jitter_ms=1)
        with proxy, connect(proxy.address) as client:
            server, _ = listener.accept()
            with server:
                yield client, server, proxy


def hears_nothing(sock: socket.socket) -> bool:
    """The socket stays silent for SILENCE_S: a recv times out (a closed connection would
    return at once)."""
    sock.settimeout(SILENCE_S)
    try:
        data = sock.recv(100)
    except TimeoutError:
        return True
    raise AssertionError(f"heard {data!r}")


def closed(sock: socket.socket) -> bool:
    """The other end has closed: a recv returns nothing, or finds the connection reset
    (the proxy closed with what it had not read)."""
    sock.settimeout(DEADLINE_S)
    try:
        return sock.recv(100) == b""
    except ConnectionResetError:
        return True


def test_a_cut_link_is_silent_both_ways_and_not_closed(
    pair: tuple[socket.socket, socket.socket, LatencyProxy],
) -> None:
    client, server, proxy = pair
    client.sendall(b"hello")
    assert receive(server, 5) == b"hello"
    server.sendall(b"hi")
    assert receive(client, 2) == b"hi"
    proxy.cut()
    client.sendall(b"ping")
    server.sendall(b"pong")
    assert hears_nothing(server) and hears_nothing(client)
    client.sendall(b"still there?")  # no reset: the sockets are open
    assert hears_nothing(server)


def test_bad_flags_are_a_clear_error_with_status_2(capsys: pytest.CaptureFixture[str]) -> None:
    cases = [
        (["--to", "ev3dev:"], "--to 'ev3dev:': expected HOST or HOST:PORT"),
        (["--to", "127.0.0.1"], "--to '127.0.0.1': give the port too"),
        (["--to", "127.0.0.1:0"], "port 0 is no port"),
        (["--to", "127.0.0.1:9", "--listen", "127.0.0.1:99999"], "--listen '127.0.0.1:99999'"),
        (["--to", "127.0.0.1:9", "--delay-ms", "-1"], "--delay-ms -1: expected a number"),
        (["--to", "127.0.0.1:9", "--delay-ms", "10", "--jitter-ms", "20"], "is more than"),
    ]
    for flags, message in cases:
        assert main(flags) == 2, flags
        err = capsys.readouterr().err
        assert err.startswith("python -m mazebot.backends.ev3.proxy: error: ") and message in err
    with pytest.raises(SystemExit) as exited:
        main(["--delay-ms", "5"])
    assert exited.value.code == 2 and "--to" in capsys.readouterr().err


# -- the process


class Lines:
    """A process's stdout, line by line, each waited for up to DEADLINE_S."""

    def __init__(self, process: subprocess.Popen[bytes]) -> None:
        assert process.stdout is not None
        self.process, self.stdout, self.text = process, process.stdout, b""

    def next(self) -> str:
        deadline = time.monotonic() + DEADLINE_S
        with selectors.DefaultSelector() as selector:
            selector.register(self.stdout, selectors.EVENT_READ)
            while b"\n" not in self.text and time.monotonic() < deadline:
                if selector.select(deadline - time.monotonic()):
                    chunk = os.read(self.stdout.fileno(), 4096)
                    assert chunk, f"the proxy ended: {self.process.wait(60)}"
                    self.text += chunk
        line, _, self.text = self.text.partition(b"\n")
        return line.decode()


def test_the_process_delays_cuts_on_sigusr1_and_closes_on_sigterm(echo: EchoServer) -> None:
    to = "{}:{}".format(*echo.address)
    command = [sys.executable, "-m", "mazebot.backends.ev3.proxy", "--to", to]
    command += ["--delay-ms", "20", "--jitter-ms", "5", "--seed", "3"]
    process = subprocess.Popen(command, stdout=subprocess.PIPE)
    try:
        lines = Lines(process)
        line = lines.next()
        assert line.startswith("proxy on 127.0.0.1:")
        with connect(("127.0.0.1", int(line.rpartition(":")[2]))) as sock:
            assert round_trip(sock, b"through") >= 2 * 0.015
            process.send_signal(signal.SIGUSR1)
            assert lines.next() == "link cut"
            sock.sendall(b"anyone?")
            assert hears_nothing(sock)
            process.send_signal(signal.SIGTERM)
            assert process.wait(DEADLINE_S) == 0
            assert closed(sock)
    finally:
        if process.poll() is None:
            process.kill()
        process.wait(60)
