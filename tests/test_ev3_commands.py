"""The motor commands the EV3 backend writes, through the real python-ev3dev2, to an
emulated sysfs (test_ev3_backend's FakeBrick and virtual clock), with ev3dev2 imported
here as on the brick.

A tick's command goes to the brick with the tick's one exchange, at `advance`: the last
one the tree gave. The backend drops a command equal to the one the motors run (each costs
two sysfs writes); a stop must clear that memory, or the next identical command after a
stop would be dropped and the robot would stay still while the tree believes it drives.
Wheel speeds 0 and 0 brake, as `stop` does; `stop` itself is sent at once.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import pytest
from mazebot.backends.ev3 import Ev3Backend, Ev3Robot, LocalChannel
from mazebot.backends.ev3.robot import WATCHDOG_S
from test_ev3_backend import FakeBrick, use_virtual_time

from mazebot.errors import MazebotError
from mazebot.profile import RobotProfile
from mazebot.robot import BackendOptions

PORTS = ("outB", "outC")  # left, right in robots/ev3_paper.yaml


@pytest.fixture
def brick(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> FakeBrick:
    import ev3dev2

    clock = use_virtual_time(monkeypatch)  # the backend's clock moves only when it sleeps
    brick = FakeBrick.paper(tmp_path / "class", clock.monotonic)
    monkeypatch.setattr(ev3dev2.Device, "DEVICE_ROOT_PATH", str(brick.root))
    return brick


@pytest.fixture
def robot(brick: FakeBrick, paper_robot: RobotProfile) -> Iterator[Ev3Robot]:
    made = Ev3Backend(BackendOptions(paper_robot))
    brick.step()  # the kernel takes the stop the robot starts with
    yield made
    made.close()


def tick(robot: Ev3Robot) -> None:
    """The end of a tick: the robot sends its command with the exchange."""
    robot.advance(robot.now() + 0.05)


def sent(brick: FakeBrick) -> dict[str, tuple[str, str]]:
    """What was written to each motor since the kernel's last turn: (command, speed_sp)."""
    return {port: (brick.read(port, "command"), brick.read(port, "speed_sp")) for port in PORTS}


def test_a_command_waits_for_the_ticks_exchange(robot: Ev3Robot, brick: FakeBrick) -> None:
    robot.set_wheel_speeds(100.0, 100.0)
    robot.set_wheel_speeds(300.0, 300.0)  # the tree changed its mind within the tick
    assert sent(brick) == {"outB": ("", ""), "outC": ("", "")}
    tick(robot)
    assert sent(brick) == {"outB": ("run-forever", "300"), "outC": ("run-forever", "300")}


@pytest.mark.parametrize("stop", ["stop", "zero speeds"])
def test_the_same_speed_after_a_stop_is_sent_again(
    robot: Ev3Robot, brick: FakeBrick, stop: str
) -> None:
    robot.set_wheel_speeds(300.0, 300.0)
    tick(robot)
    assert sent(brick) == {"outB": ("run-forever", "300"), "outC": ("run-forever", "300")}
    brick.step()
    if stop == "stop":
        robot.stop()
    else:
        robot.set_wheel_speeds(0.0, 0.0)  # how a tree stops the robot
        tick(robot)
    assert [brick.read(p, "stop_action") for p in PORTS] == ["brake", "brake"]
    brick.step()
    robot.set_wheel_speeds(300.0, 300.0)  # drive on after the stop, as DriveUntil does
    tick(robot)
    assert sent(brick) == {"outB": ("run-forever", "300"), "outC": ("run-forever", "300")}
    brick.step()
    assert all(brick.motors[port].running for port in PORTS)


def test_a_repeated_speed_is_not_written_again(robot: Ev3Robot, brick: FakeBrick) -> None:
    robot.set_wheel_speeds(200.0, -200.0)
    tick(robot)
    brick.step()
    robot.set_wheel_speeds(200.0, -200.0)
    tick(robot)
    assert sent(brick) == {"outB": ("", ""), "outC": ("", "")}
    robot.set_wheel_speeds(0.0, 0.0)
    robot.set_wheel_speeds(200.0, -200.0)  # back to what the motors run: nothing to send
    tick(robot)
    assert sent(brick) == {"outB": ("", ""), "outC": ("", "")}
    robot.set_wheel_speeds(200.0, -199.0)  # one wheel differs: both are written
    tick(robot)
    assert sent(brick) == {"outB": ("run-forever", "200"), "outC": ("run-forever", "-199")}


def test_a_stop_brakes_even_right_after_a_stop(robot: Ev3Robot, brick: FakeBrick) -> None:
    robot.stop()
    brick.step()
    robot.stop()  # the runner stops again at the end of a run: it must reach the motors
    for port in PORTS:
        assert (brick.read(port, "command"), brick.read(port, "stop_action")) == ("stop", "brake")
    brick.step()
    assert [brick.motors[p].commands for p in PORTS] == [["stop", "stop", "stop"]] * 2


@pytest.mark.parametrize(
    ("deg_s", "counts"),
    [(0.4, 0), (0.5, 0), (0.6, 1), (-0.6, -1), (1049.6, 1050), (1050.4, 1050), (-2000.0, -1050)],
)
def test_speeds_become_whole_tacho_counts_within_the_motors_limit(
    robot: Ev3Robot, brick: FakeBrick, deg_s: float, counts: int
) -> None:
    robot.set_wheel_speeds(deg_s, -deg_s)
    tick(robot)
    brick.step()
    assert (brick.motors["outB"].speed_sp, brick.motors["outC"].speed_sp) == (counts, -counts)


def test_the_profiles_speed_limit_applies_when_lower_than_the_motors(
    brick: FakeBrick, paper_robot: RobotProfile
) -> None:
    robot = Ev3Backend(BackendOptions(replace(paper_robot, max_wheel_speed_deg_s=500.0)))
    try:
        robot.set_wheel_speeds(500.4, -700.0)
        tick(robot)
        brick.step()
        assert (brick.motors["outB"].speed_sp, brick.motors["outC"].speed_sp) == (500, -500)
    finally:
        robot.close()


@pytest.mark.parametrize("bad", [float("inf"), float("-inf"), float("nan")])
def test_a_speed_that_is_not_finite_is_refused_before_anything_is_written(
    robot: Ev3Robot, brick: FakeBrick, bad: float
) -> None:
    with pytest.raises(MazebotError, match="wheel speeds must be finite"):
        robot.set_wheel_speeds(100.0, bad)
    with pytest.raises(MazebotError, match="wheel speeds must be finite"):
        robot.set_wheel_speeds(bad, 100.0)
    tick(robot)
    assert sent(brick) == {"outB": ("", ""), "outC": ("", "")}


def test_a_motor_that_fails_to_stop_does_not_keep_the_other_running(
    robot: Ev3Robot, brick: FakeBrick
) -> None:
    robot.set_wheel_speeds(300.0, 300.0)
    tick(robot)
    brick.step()
    brick.unplug("outB")  # the left motor's cable comes out: its sysfs directory goes
    device = robot.channel.brick.motors["left"]  # type: ignore[attr-defined]
    device._stop_action = device._command = None  # ev3dev2 must open them anew, and fails
    with pytest.raises(MazebotError, match=r"^stopping the left motor on outB: .* no longer"):
        robot.stop()
    assert (brick.read("outC", "command"), brick.read("outC", "stop_action")) == ("stop", "brake")


def test_a_stop_is_not_sent_again_by_a_trees_zero_speeds(robot: Ev3Robot, brick: FakeBrick) -> None:
    robot.stop()
    brick.step()
    robot.set_wheel_speeds(0.0, 0.0)  # the tree halts: the motors are stopped already
    tick(robot)
    assert sent(brick) == {"outB": ("", ""), "outC": ("", "")}


def test_a_reply_that_comes_early_is_waited_out_and_is_no_io_time(robot: Ev3Robot) -> None:
    """The tick ends when the clock reads its end, whether the brick waited for it (here
    on the same virtual clock: no I/O time) or answered at once (then the robot waits; a
    brick whose clock runs fast makes no negative I/O time)."""
    robot.advance(0.05)
    assert (robot.now(), robot.io_s) == (pytest.approx(0.05), pytest.approx(0.0, abs=1e-9))
    robot.channel.brick.sleep = lambda seconds: None  # type: ignore[attr-defined]
    robot.advance(0.10)
    assert (robot.now(), robot.io_s) == (pytest.approx(0.10), pytest.approx(0.0, abs=1e-9))


def test_the_hello_gives_the_brick_its_watchdog_limit_and_the_profiles_ports(
    brick: FakeBrick, paper_robot: RobotProfile
) -> None:
    channel = LocalChannel()
    said: list[dict[str, object]] = []
    answer = channel.request
    channel.request = lambda message: said.append(message) or answer(message)  # type: ignore[method-assign]
    Ev3Robot(paper_robot, channel).close()
    hello = said[0]
    assert hello["watchdog_s"] == WATCHDOG_S == 1.0
    assert hello["motors"] == {"left": "outB", "right": "outC"}
    assert hello["sensors"] == [["front", "in1"], ["left", "in2"], ["right", "in3"]]
    assert said[1] == {"stop": "brake"}  # then the run starts at rest
