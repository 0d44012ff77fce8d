"""The brick agent's server in this process: one client at a time, JSON lines each way, and
the brakes: when the client goes, falls silent past its watchdog limit, sends what is not
the protocol, or never says hello. The agent's `Agent` serves a socket pair here, its
`Brick` on the real python-ev3dev2 against the emulated sysfs; tests/test_ev3_faults.py
does the same with the agent in a process of its own."""

from __future__ import annotations

import json
import socket
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

import pytest
from mazebot.backends.ev3 import agent
from mazebot.backends.ev3.agent import PROTOCOL, Agent, Brick
from mazebot.backends.ev3.modules import Ev3dev2Modules
from test_brick_protocol import fake
from test_ev3_backend import FakeBrick

__all__ = ["fake"]  # test_brick_protocol's emulated brick, its fixture
WAIT_S = 60.0  # the bound only keeps a broken server from hanging the tests


class Log:
    """The agent's log lines, and a way to wait for one."""

    def __init__(self) -> None:
        self.lines: list[str] = []
        self.changed = threading.Condition()

    def __call__(self, line: str) -> None:
        with self.changed:
            self.lines.append(line)
            self.changed.notify_all()

    def wait_for(self, text: str) -> None:
        with self.changed:
            assert self.changed.wait_for(lambda: text in self.lines, WAIT_S), self.lines


@pytest.fixture
def log() -> Log:
    return Log()


@pytest.fixture
def server(fake: FakeBrick, log: Log) -> Agent:
    return Agent(Brick(Ev3dev2Modules.local()), log)


@pytest.fixture
def connect(server: Agent) -> Iterator[Callable[[], socket.socket]]:
    """A client's end of a new connection that the agent serves."""
    clients: list[socket.socket] = []

    def make() -> socket.socket:
        mine, theirs = socket.socketpair()
        mine.settimeout(WAIT_S)
        server.take(theirs)
        clients.append(mine)
        return mine

    yield make
    for client in clients:
        client.close()


def say(client: socket.socket, message: Any) -> dict[str, Any]:
    client.sendall(json.dumps(message).encode() + b"\n")
    reply = b""
    while not reply.endswith(b"\n"):
        chunk = client.recv(65536)
        assert chunk, "the agent closed the connection"
        reply += chunk
    return dict(json.loads(reply))


HELLO = {"hello": "mazebot", "protocol": PROTOCOL, "motors": {"left": "outB", "right": "outC"}}


def braked(fake: FakeBrick) -> bool:
    """Both motors told to stop with brake since the kernel's last turn."""
    return all(
        (fake.read(p, "command"), fake.read(p, "stop_action")) == ("stop", "brake")
        for p in ("outB", "outC")
    )


def drive(client: socket.socket, fake: FakeBrick, watchdog_s: float = 30.0) -> None:
    assert "found" in say(client, {**HELLO, "watchdog_s": watchdog_s})
    say(client, {"speeds": [100, 100]})
    fake.step()  # the kernel takes the command: the files are empty again
    assert all(fake.motors[p].running for p in ("outB", "outC"))


def test_requests_are_answered_line_by_line(
    connect: Callable[[], socket.socket], fake: FakeBrick
) -> None:
    client = connect()
    drive(client, fake)
    fake.motors["outB"].position = 42.0
    fake.step()
    assert say(client, {})["tachos"] == [42, 0]


def test_the_client_gone_brakes(
    connect: Callable[[], socket.socket], fake: FakeBrick, log: Log
) -> None:
    client = connect()
    drive(client, fake)
    client.close()  # mazebot killed: its socket closes
    log.wait_for("client gone: motors braked")
    assert braked(fake)


def test_a_silent_client_is_braked_after_its_limit_and_may_drive_again(
    connect: Callable[[], socket.socket], fake: FakeBrick, log: Log
) -> None:
    client = connect()
    start = time.monotonic()
    drive(client, fake, watchdog_s=0.3)
    log.wait_for("client silent: motors braked")
    assert time.monotonic() - start >= 0.3  # not before the limit it was given
    assert braked(fake)
    fake.step()
    say(client, {"speeds": [50, 50]})  # the PC is back: a new command drives again
    fake.step()
    assert fake.motors["outB"].running
    assert log.lines.count("client silent: motors braked") == 1


def test_a_client_that_says_no_hello_is_dropped(
    connect: Callable[[], socket.socket], monkeypatch: pytest.MonkeyPatch, log: Log
) -> None:
    monkeypatch.setattr(agent, "HELLO_WITHIN_S", 0.2)
    client = connect()
    log.wait_for("client said no hello: dropped")
    assert client.recv(1) == b""


def test_what_is_not_the_protocol_ends_the_connection_and_brakes(
    connect: Callable[[], socket.socket], fake: FakeBrick, log: Log
) -> None:
    client = connect()
    drive(client, fake)
    client.sendall(b"forward please\n")
    assert client.recv(1) == b""
    log.wait_for("client gone: motors braked")
    assert "client lost: Expecting value: line 1 column 1 (char 0)" in log.lines
    assert braked(fake)


def test_a_newer_client_takes_over_and_the_old_one_brakes_nothing(
    connect: Callable[[], socket.socket], fake: FakeBrick, log: Log
) -> None:
    old = connect()
    drive(old, fake)
    new = connect()
    assert old.recv(1) == b""  # the old connection is closed
    drive(new, fake)  # and the new client drives: the old one's ending braked nothing
    assert not any("motors braked" in line for line in log.lines)
    assert say(new, {})["tachos"] == [0, 0]


def replies(client: socket.socket, count: int) -> list[dict[str, Any]]:
    """The next `count` replies, however the lines arrive."""
    data = b""
    while data.count(b"\n") < count:
        chunk = client.recv(65536)
        assert chunk, f"the agent closed the connection after {data!r}"
        data += chunk
    return [json.loads(line) for line in data.splitlines()]


def test_requests_split_or_run_together_are_read_line_by_line(
    connect: Callable[[], socket.socket], fake: FakeBrick
) -> None:
    client = connect()
    hello = json.dumps({**HELLO, "watchdog_s": 30.0}).encode() + b"\n"
    client.sendall(hello + b'{"speeds": [1')  # a request, and the start of another
    assert "found" in replies(client, 1)[0]  # the hello was read: the rest is awaited
    client.sendall(b", 1]}\n{}\n{}\n")  # the rest, and two more requests with it
    ticks = replies(client, 3)
    assert [sorted(t) for t in ticks] == [["cm", "t", "tachos", "waited_s"]] * 3


def test_a_client_that_left_does_not_keep_the_next_one_out(
    connect: Callable[[], socket.socket], fake: FakeBrick, log: Log
) -> None:
    gone = connect()
    drive(gone, fake)
    gone.close()
    log.wait_for("client gone: motors braked")
    drive(connect(), fake)  # the old connection, closed, is not in the way


def test_a_hello_without_a_limit_gets_the_default_one(
    connect: Callable[[], socket.socket], fake: FakeBrick
) -> None:
    client = connect()
    assert "found" in say(client, HELLO)
    assert say(client, {})["tachos"] == [0, 0]


def test_only_a_hello_sets_the_watchdog(
    connect: Callable[[], socket.socket], fake: FakeBrick, log: Log
) -> None:
    client = connect()
    drive(client, fake, watchdog_s=0.2)
    say(client, {"speeds": [50, 50], "watchdog_s": 3600})  # a tick cannot lengthen it
    log.wait_for("client silent: motors braked")


def test_a_refused_hello_is_no_hello(
    connect: Callable[[], socket.socket], monkeypatch: pytest.MonkeyPatch, log: Log
) -> None:
    monkeypatch.setattr(agent, "HELLO_WITHIN_S", 0.2)
    client = connect()
    assert "error" in say(client, {**HELLO, "protocol": PROTOCOL + 1, "watchdog_s": 3600})
    log.wait_for("client said no hello: dropped")


def test_driving_again_after_a_silence_arms_the_watchdog_again(
    connect: Callable[[], socket.socket], fake: FakeBrick, log: Log
) -> None:
    client = connect()
    drive(client, fake, watchdog_s=0.2)
    log.wait_for("client silent: motors braked")
    say(client, {"speeds": [50, 50]})
    with log.changed:
        silences = lambda: log.lines.count("client silent: motors braked")  # noqa: E731
        assert log.changed.wait_for(lambda: silences() == 2, WAIT_S), log.lines
