"""The EV3 backend finding its devices, converting units, and saying what went wrong, on
the real python-ev3dev2 against an emulated sysfs (test_ev3_backend's FakeBrick, with a
virtual clock): ports through the platform's names, tacho counts per degree that are not
one, every failure named by what was being done, and a link lost at the worst moments
(through a real RPyC server on 127.0.0.1 that the test kills).
"""

from __future__ import annotations

import types
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest
from mazebot.backends.ev3 import Ev3Backend, Ev3dev2Modules, Ev3Robot, LocalChannel, RpycChannel
from test_ev3_backend import (
    FAST,
    HILL_CLIMB,
    FakeBrick,
    Stepped,
    point_server_at,
    start_rpyc_classic,
    use_virtual_time,
)

from mazebot.errors import MazebotError
from mazebot.profile import RobotProfile, SensorMount
from mazebot.robot import BackendOptions

PROFILE_FILE = Path(__file__).resolve().parent.parent / "robots" / "ev3_paper.yaml"


@pytest.fixture
def brick(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> FakeBrick:
    import ev3dev2

    clock = use_virtual_time(monkeypatch)
    brick = FakeBrick.paper(tmp_path / "class", clock.monotonic)
    monkeypatch.setattr(ev3dev2.Device, "DEVICE_ROOT_PATH", str(brick.root))
    return brick


@pytest.fixture
def made() -> Iterator[list[Ev3Robot]]:
    robots: list[Ev3Robot] = []
    yield robots
    for robot in robots:
        robot.close()


def connect(made: list[Ev3Robot], profile: RobotProfile, brick: FakeBrick) -> Ev3Robot:
    robot = Ev3Backend(BackendOptions(profile))
    made.append(robot)
    brick.step()
    return robot


def tick(robot: Ev3Robot) -> None:
    """The end of a tick: the command goes out, the readings come back."""
    robot.advance(robot.now() + 0.05)


def problems_of(error: MazebotError) -> list[str]:
    return [p.message for p in error.problems]


# -- units


def test_tacho_counts_per_degree_come_from_the_motor(brick, made, paper_robot) -> None:
    for port in ("outB", "outC"):  # a motor that counts half degrees
        (brick.motors[port].path / "count_per_rot").write_text("720")
    robot = connect(made, replace(paper_robot, max_wheel_speed_deg_s=500.0), brick)
    robot.set_wheel_speeds(100.0, -50.0)
    tick(robot)
    brick.step()
    assert (brick.motors["outB"].speed_sp, brick.motors["outC"].speed_sp) == (200, -100)
    robot.set_wheel_speeds(600.0, -600.0)  # over the profile's 500 deg/s: 1000 counts/s
    tick(robot)
    brick.step()
    assert (brick.motors["outB"].speed_sp, brick.motors["outC"].speed_sp) == (1000, -1000)
    robot.stop()
    brick.step()
    brick.motors["outB"].position, brick.motors["outC"].position = 720.0, -360.0
    brick.step()
    tick(robot)
    assert robot.wheel_positions() == (360.0, -180.0)


# -- finding the devices


def test_the_profiles_ports_are_the_platforms_names_for_them(brick, made, paper_robot) -> None:
    """On a BrickPi3 the ports are spi0.1:MB, spi0.1:S1 ...: the profile's outB and in1 are
    found through the platform's OUTPUT_B and INPUT_1, not by their names."""
    import ev3dev2.motor
    import ev3dev2.sensor
    import ev3dev2.sensor.lego

    addresses = {"outB": "spi0.1:MB", "outC": "spi0.1:MC", "in1": "spi0.1:S1"}
    addresses |= {"in2": "spi0.1:S2", "in3": "spi0.1:S3"}
    for port, address in addresses.items():
        device = brick.motors.get(port) or brick.sensors[port]
        (device.path / "address").write_text(address)
    motor = types.SimpleNamespace(**{**vars(ev3dev2.motor), "OUTPUT_B": "spi0.1:MB"})
    motor.OUTPUT_C = "spi0.1:MC"
    sensor = types.SimpleNamespace(**vars(ev3dev2.sensor))
    sensor.INPUT_1, sensor.INPUT_2, sensor.INPUT_3 = "spi0.1:S1", "spi0.1:S2", "spi0.1:S3"
    channel = LocalChannel(Ev3dev2Modules(motor, sensor, ev3dev2.sensor.lego))
    robot = Ev3Robot(paper_robot, channel)
    made.append(robot)
    brick.sensors["in1"].cm = 42.0
    brick.step()
    tick(robot)
    assert robot.distance_cm("front") == 42.0
    wheels = channel.brick.motors
    assert (wheels["left"].address, wheels["right"].address) == ("spi0.1:MB", "spi0.1:MC")


def test_a_port_the_platform_lacks_is_one_problem(brick, made, paper_robot) -> None:
    sensors = dict(paper_robot.sensors)
    sensors["front"] = SensorMount("front", "in9", 4, 0, 0)
    profile = replace(paper_robot, right_motor_port="outE", sensors=sensors)
    with pytest.raises(MazebotError) as caught:
        connect(made, profile, brick)
    assert problems_of(caught.value) == [
        f"port outE (the right wheel in {PROFILE_FILE}) does not exist on this platform",
        f"port in9 (sensor 'front' in {PROFILE_FILE}) does not exist on this platform",
    ]


def test_a_machine_without_devices_is_told_to_give_an_address(brick, made, paper_robot) -> None:
    for port in [*brick.motors, *brick.sensors]:
        brick.unplug(port)
    with pytest.raises(MazebotError) as caught:
        connect(made, paper_robot, brick)
    assert problems_of(caught.value)[-1] == (
        "no EV3 device here at all; to drive a brick from this machine, give its address: "
        "--address HOST (docs/ev3.md)"
    )


def test_a_sensor_that_fails_while_being_set_up_is_named(brick, made, paper_robot) -> None:
    (brick.sensors["in2"].path / "mode").unlink()  # its driver lost the attribute
    with pytest.raises(MazebotError, match=r"^setting sensor 'left' on in2 to US-DIST-CM: "):
        connect(made, paper_robot, brick)


# -- failures while running


def test_failures_while_running_say_what_was_being_done(brick, made, paper_robot) -> None:
    robot = connect(made, paper_robot, brick)
    robot.set_wheel_speeds(100.0, 100.0)
    tick(robot)
    brick.step()
    brick.unplug("outB")  # the cable comes out; ev3dev2 finds out when it opens a file anew
    left = robot.channel.brick.motors["left"]  # type: ignore[attr-defined]
    left._position = left._speed_sp = left._command = None
    with pytest.raises(MazebotError, match=r"^reading the wheel positions: .* no longer connected"):
        tick(robot)
    robot.set_wheel_speeds(200.0, 200.0)
    with pytest.raises(MazebotError, match=r"^driving the motors: .* no longer connected"):
        tick(robot)


# -- the link lost, through a real server that the test kills


@pytest.fixture
def server(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[dict[str, Any]]:
    """A server of this test's own, its ev3dev2 on the paper's brick."""
    clock = use_virtual_time(monkeypatch)
    process, port = start_rpyc_classic(tmp_path / "server.log")
    brick = FakeBrick.paper(tmp_path / "class", clock.monotonic)
    point_server_at(port, brick.root)

    def kill() -> None:
        process.kill()
        process.wait(5)

    yield {"port": port, "brick": brick, "kill": kill}
    kill()


def test_a_link_lost_before_any_motor_was_found_says_so(server, paper_robot) -> None:
    channel = RpycChannel.open(f"127.0.0.1:{server['port']}")
    server["kill"]()
    with pytest.raises(MazebotError) as caught:
        Ev3Robot(paper_robot, channel)
    message = str(caught.value)
    assert message.startswith(
        f"lost the connection to the EV3 at 127.0.0.1:{server['port']} while saying hello "
        "to the brick ("
    )
    assert message.endswith("; no motor had been found yet")


def test_a_link_lost_for_good_says_the_motors_keep_their_command(
    server, paper_robot, make_tree, run_tree
) -> None:
    ev3 = Ev3Backend(
        BackendOptions(paper_robot, address=f"127.0.0.1:{server['port']}", link="rpyc")
    )
    robot = Stepped(ev3, server["brick"])
    robot.hooks[20] = server["kill"]  # the brick goes away mid-run: no new connection either
    with pytest.raises(MazebotError) as caught:
        run_tree(make_tree(HILL_CLIMB, **FAST), robot, tick_s=0.02, time_limit_s=5.0)
    message = str(caught.value)
    assert "; the motors could not be stopped (cannot reconnect: " in message
    assert message.endswith(
        "): the agent's watchdog brakes them if it still runs; otherwise they keep their "
        "last command, so stop the robot by hand (see docs/ev3.md, Safety)"
    )
    ev3.close()
