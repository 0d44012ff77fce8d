"""The RPyC link to the brick: addresses, an unreachable server, and a link lost mid-run.

The server is ev3dev's stock `rpyc_classic` on 127.0.0.1, in a process of its own, with
its ev3dev2 pointed at an emulated sysfs (`FakeBrick`, from test_ev3_backend).
"""

from __future__ import annotations

import ast
import os
import re
import signal
import socket
import struct
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from importlib.metadata import version
from pathlib import Path
from typing import Any

import pytest
from mazebot.backends.ev3 import Ev3Backend, Ev3Robot, RpycChannel, parse_address
from mazebot.backends.ev3.link import CONNECT_TIMEOUT_S, REQUEST_TIMEOUT_S, RESCUE_TIMEOUT_S
from rpyc.core.channel import Channel
from test_ev3_backend import (
    FAST,
    HILL_CLIMB,
    ROOT,
    SERVER_PYTHON,
    FakeBrick,
    Stepped,
    VirtualTime,
    braked,
    point_server_at,
    start_rpyc_classic,
    start_server,
    use_virtual_time,
)

from mazebot.cli import main
from mazebot.errors import MazebotError
from mazebot.profile import RobotProfile
from mazebot.robot import BackendOptions

BRICK_SERVER = ROOT / "backends" / "ev3" / "brick_server.py"
LOST_HERE = "lost the connection to the EV3 at 127.0.0.1:{port} while {what}"
EXCHANGING = "exchanging the tick's command and readings"
STILL = VirtualTime().monotonic  # the bricks' clock here: no test looks at where wheels are


@pytest.mark.parametrize(
    ("address", "expected"),
    [
        ("ev3dev.local", ("ev3dev.local", 18812)),
        ("192.168.1.20:1234", ("192.168.1.20", 1234)),
        ("[::1]:5000", ("::1", 5000)),
    ],
)
def test_an_address_is_a_host_and_maybe_a_port(address: str, expected: tuple[str, int]) -> None:
    assert parse_address(address) == expected


@pytest.mark.parametrize("address", ["", "ev3dev:port", "ev3dev:99999", "ev3dev/x", ":18812"])
def test_a_bad_address_is_bad_input(address: str) -> None:
    with pytest.raises(MazebotError, match="expected HOST or HOST:PORT"):
        parse_address(address)


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def test_no_server_is_a_clear_error(paper_robot: RobotProfile) -> None:
    port = free_port()
    with pytest.raises(MazebotError, match=f"cannot reach an RPyC server at 127.0.0.1:{port}"):
        Ev3Backend(BackendOptions(paper_robot, address=f"127.0.0.1:{port}", link="rpyc"))


# How long a failure to connect may take beyond the documented timeout (docs/ev3.md:
# connecting gives up after 3 s, a request after 3 s): the bound is the behaviour under
# test, its margin covers a busy machine's scheduling, not a second wait.
MARGIN_S = 2.0


@contextmanager
def loopback_server(answer: Callable[[socket.socket], None]) -> Iterator[int]:
    """A TCP server on 127.0.0.1 that accepts one connection and hands it to `answer`;
    its port. The accepted socket stays open until the test is done with the server."""
    with socket.socket() as listener:
        listener.bind(("127.0.0.1", 0))
        listener.listen(1)
        accepted: list[socket.socket] = []

        def serve() -> None:
            sock, _ = listener.accept()
            accepted.append(sock)
            answer(sock)

        thread = threading.Thread(target=serve, daemon=True)
        thread.start()
        try:
            yield listener.getsockname()[1]
        finally:
            thread.join(60)
            for sock in accepted:
                sock.close()


def silent(sock: socket.socket) -> None:
    """Accept, and never answer."""


def reset(sock: socket.socket) -> None:
    """Hang up with a TCP reset (SO_LINGER 0), at once."""
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
    sock.close()


def hang_up(sock: socket.socket) -> None:
    """Hang up politely (FIN), at once; the socket stays open, so no reset follows."""
    sock.shutdown(socket.SHUT_WR)


def another_protocol(sock: socket.socket) -> None:
    """Answer with a well-framed RPyC packet of a message type this rpyc does not know, as
    a server of another rpyc version does."""
    payload = bytes([18]) + b"?"
    sock.sendall(Channel.FRAME_HEADER.pack(len(payload), 0) + payload + Channel.FLUSHER)


def connect_to(port: int, paper_robot: RobotProfile) -> tuple[str, float]:
    """The error of connecting to the backend at 127.0.0.1:port, and how long it took."""
    start = time.monotonic()
    with pytest.raises(MazebotError) as caught:
        Ev3Backend(BackendOptions(paper_robot, address=f"127.0.0.1:{port}", link="rpyc"))
    return str(caught.value), time.monotonic() - start


def test_a_silent_server_fails_within_the_connect_timeout(paper_robot: RobotProfile) -> None:
    assert CONNECT_TIMEOUT_S == 3.0  # as docs/ev3.md says
    with loopback_server(silent) as port:
        message, took = connect_to(port, paper_robot)
    assert message.startswith(f"the server at 127.0.0.1:{port} did not answer within 3 s; ")
    assert "is an RPyC server running there" in message and "rpyc 6" not in message
    assert CONNECT_TIMEOUT_S - 0.1 <= took < CONNECT_TIMEOUT_S + MARGIN_S


def test_a_server_that_resets_at_once_is_a_reset_not_a_version(paper_robot: RobotProfile) -> None:
    with loopback_server(reset) as port:
        message, took = connect_to(port, paper_robot)
    assert message.startswith(
        f"the connection to 127.0.0.1:{port} was reset by the server before it answered; "
    )
    assert "version" not in message and "rpyc 6" not in message
    assert took < CONNECT_TIMEOUT_S + MARGIN_S


def test_a_server_that_hangs_up_at_once_is_a_clear_error(paper_robot: RobotProfile) -> None:
    with loopback_server(hang_up) as port:
        message, _ = connect_to(port, paper_robot)
    assert message.startswith(
        f"the server at 127.0.0.1:{port} closed the connection before it answered; "
    )
    assert "rpyc 6" not in message


def test_a_server_of_another_rpyc_is_a_version_mismatch(paper_robot: RobotProfile) -> None:
    with loopback_server(another_protocol) as port:
        message, _ = connect_to(port, paper_robot)
    mine = version("rpyc")
    assert message == (
        f"the RPyC server at 127.0.0.1:{port} does not answer as rpyc {mine} does (invalid "
        f"message type: 18); the brick needs rpyc {mine.split('.')[0]} too (docs/ev3.md)"
    )


@pytest.fixture
def server(tmp_path: Path) -> Iterator[tuple[Any, int, FakeBrick]]:
    """A server of this test's own (it may be killed), its ev3dev2 on the paper's brick."""
    process, port = start_rpyc_classic(tmp_path / "server.log")
    brick = FakeBrick.paper(tmp_path / "class", STILL)
    point_server_at(port, brick.root)
    yield process, port, brick
    process.kill()
    process.wait(60)


def test_a_lost_link_stops_the_motors_through_a_new_connection(
    server: tuple[Any, int, FakeBrick],
    paper_robot: RobotProfile,
    make_tree: Any,
    run_tree: Any,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    _, port, brick = server
    use_virtual_time(monkeypatch)  # the time limit counts ticks, not the machine's speed
    ev3 = Ev3Backend(BackendOptions(paper_robot, address=f"127.0.0.1:{port}", link="rpyc"))
    channel = ev3.channel
    assert isinstance(channel, RpycChannel)
    robot = Stepped(ev3, brick)
    robot.hooks[20] = channel.connection.close  # as a broken socket would, mid-run
    with pytest.raises(MazebotError) as caught:
        run_tree(make_tree(HILL_CLIMB, **FAST), robot, tick_s=0.02, time_limit_s=5.0)
    message = str(caught.value)
    assert message.startswith(LOST_HERE.format(port=port, what=""))
    assert "(EOFError: stream has been closed)" in message
    assert message.endswith("the motors were stopped through a new connection")
    assert "run-forever" in brick.motors["outB"].commands and braked(brick)
    ev3.close()  # reported already: nothing more to say


def wait_until_stopped(pid: int) -> None:
    """Until the child process has stopped (a signal lands a moment after kill() returns)."""
    _, status = os.waitpid(pid, os.WUNTRACED)
    assert os.WIFSTOPPED(status), status


def test_a_brick_that_falls_silent_mid_run_fails_within_the_request_timeout(
    server: tuple[Any, int, FakeBrick], paper_robot: RobotProfile
) -> None:
    process, port, _ = server
    robot = Ev3Backend(BackendOptions(paper_robot, address=f"127.0.0.1:{port}", link="rpyc"))
    os.kill(process.pid, signal.SIGSTOP)  # the brick hangs: its TCP stack still accepts
    try:
        wait_until_stopped(process.pid)
        start = time.monotonic()
        robot.set_wheel_speeds(200.0, 200.0)
        with pytest.raises(MazebotError) as caught:
            robot.advance(robot.now())  # the tick's exchange
        took = time.monotonic() - start
    finally:
        os.kill(process.pid, signal.SIGCONT)
    message = str(caught.value)
    assert message.startswith(LOST_HERE.format(port=port, what=f"{EXCHANGING} (TimeoutError"))
    assert (
        f"(cannot reconnect: the server at 127.0.0.1:{port} did not answer within 2 s)" in message
    )
    # the request's 3 s, then the new connection's 2 s: the bound is the behaviour
    assert took < REQUEST_TIMEOUT_S + RESCUE_TIMEOUT_S + MARGIN_S
    robot.close()


def test_a_link_lost_at_the_last_stop_is_raised_by_close(
    server: tuple[Any, int, FakeBrick], paper_robot: RobotProfile
) -> None:
    _, port, brick = server
    robot: Ev3Robot = Ev3Backend(
        BackendOptions(paper_robot, address=f"127.0.0.1:{port}", link="rpyc")
    )
    robot.set_wheel_speeds(200.0, 200.0)
    robot.advance(robot.now())
    brick.step()
    assert isinstance(robot.channel, RpycChannel)
    robot.channel.connection.close()
    with pytest.raises(MazebotError, match="while stopping the motors") as caught:
        robot.stop()  # the runner mutes this one, so that the first error is the one shown
    brick.step()
    assert braked(brick)
    with pytest.raises(MazebotError) as again:
        robot.close()
    assert again.value is caught.value


def test_the_cli_ends_with_a_clear_error_when_the_brick_dies_mid_run(
    server: tuple[Any, int, FakeBrick], capsys: pytest.CaptureFixture[str]
) -> None:
    process, port, brick = server

    def kill_once_driving() -> None:
        # the bound only keeps a run that never drives from hanging the tests
        deadline = time.monotonic() + 120
        while brick.read("outB", "command") != "run-forever" and time.monotonic() < deadline:
            time.sleep(0.01)
        process.kill()

    killer = threading.Thread(target=kill_once_driving)
    killer.start()
    args = ["run", str(HILL_CLIMB), "--backend", "ev3", "--address", f"127.0.0.1:{port}"]
    args += ["--link", "rpyc"]
    code = main([*args, "--time-limit-s", "120"])  # the kill ends the run, long before this
    killer.join()
    err = capsys.readouterr().err
    assert code == 3  # a fault of the world, not of the input: a message, no traceback
    # the kill lands during a tick's exchange: the one request a tick makes
    during = re.escape(EXCHANGING) + r" \("
    lost_here = re.escape("mazebot: error: " + LOST_HERE.format(port=port, what=""))
    assert re.match(lost_here + during, err), err
    assert "the motors could not be stopped (cannot reconnect: " in err
    assert "otherwise they keep their last command" in err and "Traceback" not in err
    assert brick.read("outB", "command") == "run-forever"  # and so they do


# How long a brick server may take to brake: the bound is the behaviour under test (it does
# brake), and generous, so that a busy machine cannot fail it; 10 s is still far below the
# --quiet-s of the server that must brake when the PC goes away rather than quiet.
BRAKES_WITHIN_S = 10.0


def wait_for_stop(brick: FakeBrick, port: str = "outB") -> float:
    """The time.monotonic() at which `stop` is seen written to the motor on `port`."""
    deadline = time.monotonic() + BRAKES_WITHIN_S
    while brick.read(port, "command") != "stop":
        assert time.monotonic() < deadline, f"the motor on {port} was not stopped"
        time.sleep(0.01)
    return time.monotonic()


def wait_for_brakes(brick: FakeBrick) -> None:
    """Until `stop` is seen on every motor: the server brakes them one after another, and a
    busy machine may run the test between the two."""
    for port in brick.motors:
        wait_for_stop(brick, port)


@pytest.fixture
def brick_server(tmp_path: Path, request: pytest.FixtureRequest) -> Iterator[tuple[int, FakeBrick]]:
    """backends/ev3/brick_server.py with --quiet-s from the test's parameter, on the paper's
    brick; the client that points it there leaves at once, and so all motors brake."""
    command = [SERVER_PYTHON, str(BRICK_SERVER), "--host", "127.0.0.1", "--port", "0"]
    process, port = start_server([*command, "--quiet-s", str(request.param)], tmp_path / "log")
    try:
        brick = FakeBrick.paper(tmp_path / "class", STILL)
        point_server_at(port, brick.root)
        wait_for_brakes(brick)
        brick.step()
        yield port, brick
    finally:
        process.kill()
        process.wait(60)


# 1 s: the test must take a request's command off the brick (`step`) before the brake is
# written over it, so the quiet is far longer than those few file operations, however busy
# the machine.
@pytest.mark.parametrize("brick_server", [1.0], indirect=True)
def test_the_brick_server_brakes_when_the_pc_goes_quiet(
    brick_server: tuple[int, FakeBrick], paper_robot: RobotProfile
) -> None:
    port, brick = brick_server
    robot = Ev3Backend(BackendOptions(paper_robot, address=f"127.0.0.1:{port}", link="rpyc"))
    before = time.monotonic()  # before the last request: the server's quiet starts after it
    robot.set_wheel_speeds(300.0, 300.0)
    robot.advance(robot.now())
    brick.step()
    assert brick.motors["outB"].running
    assert wait_for_stop(brick) - before >= 0.99  # 1 s of quiet (less its timer's rounding)
    wait_for_brakes(brick)
    brick.step()
    assert braked(brick)
    robot.set_wheel_speeds(200.0, 200.0)  # a request: the motors run again
    robot.advance(robot.now())
    brick.step()
    assert brick.motors["outC"].running
    wait_for_stop(brick, "outC")  # and brake again once it is quiet again
    robot.close()


@pytest.mark.parametrize("brick_server", [600.0], indirect=True)
def test_the_brick_server_brakes_when_the_pc_goes_away(
    brick_server: tuple[int, FakeBrick], paper_robot: RobotProfile
) -> None:
    port, brick = brick_server
    robot = Ev3Backend(BackendOptions(paper_robot, address=f"127.0.0.1:{port}", link="rpyc"))
    robot.set_wheel_speeds(200.0, 200.0)
    robot.advance(robot.now())
    brick.step()
    assert brick.motors["outC"].running
    robot.channel.close()  # as when mazebot is killed: the socket closes
    wait_for_brakes(brick)  # within BRAKES_WITHIN_S: long before 600 s of quiet
    brick.step()
    assert braked(brick)


def test_the_brick_server_runs_on_the_bricks_python_3_7() -> None:
    ast.parse(BRICK_SERVER.read_text(), feature_version=(3, 7))  # ev3dev-buster: no walrus
