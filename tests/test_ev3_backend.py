"""The EV3 backend on the real python-ev3dev2, against an emulated sysfs.

Each check runs three times: with ev3dev2 imported here (the local mode), with the brick
agent (backends/ev3/agent.py) in a process of its own on 127.0.0.1, and with the ev3dev2 of
a stock `rpyc_classic` server there, reached over a real RPyC connection. All point ev3dev2
at a `FakeBrick`: /sys/class/tacho-motor and /sys/class/lego-sensor laid out in a temporary
directory, with the kernel's part played while the robot sleeps between ticks. The robot's
clock is a `VirtualTime`: a run takes the same ticks on any machine, however busy.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import mazebot.backends.ev3.channel as ev3_channel
import mazebot.backends.ev3.robot as ev3_robot
import pytest
import rpyc
from mazebot.backends.ev3 import Ev3Backend, Ev3dev2Modules, Ev3Robot
from mazebot.backends.sim.brick import Sysfs, take

from mazebot.errors import MazebotError
from mazebot.kinematics import Kinematics
from mazebot.profile import RobotProfile, SensorMount
from mazebot.robot import BackendOptions, Robot, Verdict

ROOT = Path(__file__).resolve().parent.parent
HILL_CLIMB = ROOT / "trees" / "hill_climb.yaml"
AGENT = ROOT / "backends" / "ev3" / "agent.py"
FAST = {"speed_cm_s": 50, "turn_speed_deg_s": 480, "turn_deg": 10, "backoff_cm": 0.5}
FAST |= {"open_for_s": 0.05, "clear_cm": 0.5}  # the paper's tree at a test's pace
SERVER_PYTHON = os.environ.get("MAZEBOT_EV3_SERVER_PYTHON", sys.executable)
"""The Python of the test servers: point it at one like the brick's (3.7, rpyc 6.0.0)."""


# -- the emulated brick and its clock


class VirtualTime:
    """The `time` of the EV3 backend here: its clock moves only when the robot sleeps (or a
    test moves it), so how long a run takes does not depend on how fast the machine is."""

    def __init__(self, start_s: float = 1000.0) -> None:
        self.now_s = start_s
        self.sleeps: list[float] = []  # every sleep the robot asked for
        self.while_asleep: list[Callable[[], None]] = []  # the kernel's turn, for one

    def monotonic(self) -> float:
        return self.now_s

    def sleep(self, seconds: float) -> None:
        """The kernel takes its turn as the sleep starts (what was written before it) and
        as it ends (the motors moved meanwhile, the sensors read anew)."""
        self.sleeps.append(seconds)
        for turn in self.while_asleep:
            turn()
        self.now_s += seconds
        for turn in self.while_asleep:
            turn()


def use_virtual_time(monkeypatch: pytest.MonkeyPatch) -> VirtualTime:
    """Give the EV3 backend a VirtualTime instead of the wall clock and real sleeps."""
    clock = VirtualTime()
    monkeypatch.setattr(ev3_robot, "time", clock)
    monkeypatch.setattr(ev3_channel, "time", clock)  # the local mode's wait for the readings
    return clock


@pytest.fixture(autouse=True)
def virtual_time(monkeypatch: pytest.MonkeyPatch) -> VirtualTime:
    return use_virtual_time(monkeypatch)


@dataclass
class FakeMotor:
    """A tacho motor as the kernel sees it: what was written to it, and where it is."""

    path: Path
    max_speed: int
    position: float = 0.0
    speed_sp: int = 0
    stop_action: str = "coast"
    running: bool = False
    commands: list[str] = field(default_factory=list)


@dataclass
class FakeSensor:
    path: Path
    cm: float = 100.0  # what it measures; value0 holds tenths of a cm in US-DIST-CM


class FakeBrick:
    """The sysfs of an EV3 in a directory (laid out by the emulated brick's `Sysfs`, which
    numbers the devices as they come), and the kernel that serves it.

    ev3dev2 keeps each attribute file open and writes at its start without truncating: on
    sysfs a write is a message, in a plain file it would leave the tail of a longer value.
    So `step` takes what was written to each motor (speed_sp, stop_action, command), empties
    those files, turns the wheels at speed_sp while they run (for the time `clock` says has
    passed), and writes value0 of every sensor from `world` (or its fixed `cm`). The tests
    call it between the robot's calls.
    """

    def __init__(self, root: Path, clock: Callable[[], float]) -> None:
        self.root = root
        self.clock = clock
        self.motors: dict[str, FakeMotor] = {}
        self.sensors: dict[str, FakeSensor] = {}
        self.world: Callable[[FakeBrick], dict[str, float]] | None = None
        self.sysfs = Sysfs(root)
        self._last_s = clock()

    @classmethod
    def paper(cls, root: Path, clock: Callable[[], float]) -> FakeBrick:
        """The paper's robot, its devices listed in another order than their ports."""
        brick = cls(root, clock)
        brick.add_motor("outC")
        brick.add_motor("outB")
        brick.add_sensor("in3", 20.0)
        brick.add_sensor("in1", 100.0)
        brick.add_sensor("in2", 40.0, mode="US-LISTEN")  # as another program left it
        return brick

    def add_motor(
        self, port: str, driver: str = "lego-ev3-l-motor", max_speed: int = 1050
    ) -> FakeMotor:
        path = self.sysfs.add_motor(port, driver, max_speed)  # command is write-only, as there
        self.motors[port] = FakeMotor(path, max_speed)
        return self.motors[port]

    def add_sensor(
        self, port: str, cm: float = 100.0, driver: str = "lego-ev3-us", mode: str = "US-DIST-CM"
    ) -> FakeSensor:
        path = self.sysfs.add_sensor(port, round(cm * 10), driver, mode)
        self.sensors[port] = FakeSensor(path, cm)
        return self.sensors[port]

    def unplug(self, port: str) -> None:
        device = self.motors.pop(port, None) or self.sensors.pop(port)
        shutil.rmtree(device.path)

    def read(self, port: str, attribute: str) -> str:
        """An attribute file as it is now (before `step` takes what was written)."""
        device = self.motors.get(port) or self.sensors[port]
        return (device.path / attribute).read_text()

    def step(self) -> None:
        """The kernel's turn: take the motors' commands, move them, refresh the sensors."""
        now = self.clock()
        dt, self._last_s = now - self._last_s, now
        for motor in self.motors.values():
            if motor.running:
                motor.position += motor.speed_sp * dt
            if speed := take(motor.path / "speed_sp"):
                motor.speed_sp = int(speed)
                assert abs(motor.speed_sp) <= motor.max_speed  # the driver's EINVAL
            if action := take(motor.path / "stop_action"):
                motor.stop_action = action
            if command := take(motor.path / "command"):
                motor.commands.append(command)
                motor.running = command == "run-forever"
            (motor.path / "position").write_text(str(round(motor.position)))
        readings = self.world(self) if self.world else {}
        for port, sensor in self.sensors.items():
            cm = readings.get(port, sensor.cm)
            in_cm = (sensor.path / "mode").read_text() == "US-DIST-CM"
            (sensor.path / "value0").write_text(str(round(cm * 10) if in_cm else 0))


class Stepped:
    """A robot with the emulated kernel taking its turn after each call (and `hooks` too)."""

    def __init__(self, robot: Ev3Robot, brick: FakeBrick) -> None:
        self.robot, self.brick = robot, brick
        self.sensor_names = robot.sensor_names
        self.calls = 0
        self.hooks: dict[int, Callable[[], None]] = {}  # call number -> what to do then

    def __getattr__(self, name: str) -> Any:
        method = getattr(self.robot, name)

        def call(*args: Any) -> Any:
            try:
                return method(*args)
            finally:
                self.brick.step()
                self.calls += 1
                if hook := self.hooks.pop(self.calls, None):
                    hook()

        return call


# -- the two ways to reach ev3dev2


def start_server(command: list[str], log: Path) -> tuple[subprocess.Popen[bytes], int]:
    """A server process on 127.0.0.1 and the port it says it listens on."""
    with log.open("wb") as out:
        server = subprocess.Popen(
            command, stdout=out, stderr=out, env={**os.environ, "FAKE_SYS": "1"}
        )
    # Wait for the line that names the port; the bound only keeps a broken server from
    # hanging the tests, so it is far above any start-up, however busy the machine.
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and server.poll() is None:
        if found := re.search(rb" on \[?127\.0\.0\.1\]?:(\d+)", log.read_bytes()):
            return server, int(found[1])
        time.sleep(0.02)
    server.kill()
    raise RuntimeError(f"{command} did not start: {log.read_text()}")


def start_rpyc_classic(log: Path) -> tuple[subprocess.Popen[bytes], int]:
    """The stock RPyC server that ev3dev runs, `rpyc_classic.py`, on 127.0.0.1, a free port."""
    script = Path(SERVER_PYTHON).parent / "rpyc_classic.py"
    command = [SERVER_PYTHON, str(script)]
    if not script.exists():
        command = [SERVER_PYTHON, "-c", "from rpyc.cli.rpyc_classic import main; main()"]
    return start_server([*command, "--host", "127.0.0.1", "--port", "0"], log)


def point_server_at(port: int, root: Path) -> None:
    """Make the server's ev3dev2 look for devices under `root` instead of /sys/class."""
    connection = rpyc.classic.connect("127.0.0.1", port)
    try:
        connection.modules["ev3dev2"].Device.DEVICE_ROOT_PATH = str(root)
    finally:
        connection.close()


@pytest.fixture(scope="module")
def rpyc_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[int]:
    server, port = start_rpyc_classic(tmp_path_factory.mktemp("rpyc") / "server.log")
    yield port
    server.kill()
    server.wait(60)


def start_agent(
    root: Path, log: Path, python: str = SERVER_PYTHON
) -> tuple[subprocess.Popen[bytes], int]:
    """The brick agent on 127.0.0.1, a free port, its ev3dev2 on the sysfs at `root`."""
    command = [python, str(AGENT), "--host", "127.0.0.1", "--port", "0"]
    return start_server([*command, "--sys-class", str(root)], log)


@pytest.fixture(params=["local", "agent", "rpyc"])
def mode(request: pytest.FixtureRequest) -> str:
    return str(request.param)


@pytest.fixture
def brick(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    mode: str,
    request: Any,
    virtual_time: VirtualTime,
) -> FakeBrick:
    """The paper's brick, where this test's ev3dev2 looks for devices."""
    brick = FakeBrick.paper(tmp_path / "class", virtual_time.monotonic)
    virtual_time.while_asleep.append(brick.step)
    if mode == "local":
        import ev3dev2

        monkeypatch.setattr(ev3dev2.Device, "DEVICE_ROOT_PATH", str(brick.root))
    elif mode == "rpyc":
        point_server_at(request.getfixturevalue("rpyc_server"), brick.root)
    return brick


@pytest.fixture
def agent_port(brick: FakeBrick, tmp_path: Path) -> Iterator[int]:
    """A brick agent of this test's own, on the test's brick."""
    agent, port = start_agent(brick.root, tmp_path / "agent.log")
    yield port
    agent.terminate()
    agent.wait(60)


@pytest.fixture
def connect(
    brick: FakeBrick, mode: str, request: Any, paper_robot: RobotProfile
) -> Iterator[Callable[..., Ev3Robot]]:
    """Make an Ev3Robot as the backend entry point does, then let the kernel take its turn."""
    made: list[Ev3Robot] = []

    def make(profile: RobotProfile = paper_robot) -> Ev3Robot:
        address = None
        if mode != "local":
            server = "rpyc_server" if mode == "rpyc" else "agent_port"
            address = f"127.0.0.1:{request.getfixturevalue(server)}"
        robot = Ev3Backend(BackendOptions(profile, address=address, link=mode))
        made.append(robot)
        brick.step()
        return robot

    yield make
    for robot in made:
        robot.close()


def tick(robot: Ev3Robot) -> None:
    """The end of a tick: the robot sleeps (the kernel takes its turn), then exchanges the
    tick's command for the readings."""
    robot.advance(robot.now() + 0.05)


# -- finding the devices


def test_finds_each_device_by_its_port(connect: Callable[..., Ev3Robot], brick: FakeBrick) -> None:
    robot = connect()  # through the entry point, as `mazebot run --backend ev3` does
    assert isinstance(robot, Robot)
    assert (
        robot.verdict() is None
        and robot.final_verdict(Verdict("escaped")) is None
        and robot.pose() is None
    )
    assert (robot.distance_cm("front"), robot.distance_cm("left")) == (100.0, 40.0)
    assert robot.distance_cm("right") == 20.0
    assert brick.read("in2", "mode") == "US-DIST-CM"
    for port in ("outB", "outC"):  # at rest to begin with, braking
        assert brick.motors[port].commands == ["stop"]
        assert brick.motors[port].stop_action == "brake"


def test_missing_devices_are_named_with_their_ports_and_roles(
    connect: Callable[..., Ev3Robot], brick: FakeBrick
) -> None:
    brick.unplug("outC")
    brick.add_motor("outC", driver="lego-ev3-m-motor")
    brick.unplug("in2")
    brick.add_sensor("in2", driver="lego-ev3-touch")
    brick.unplug("in3")
    with pytest.raises(MazebotError) as caught:
        connect()
    profile = ROOT / "robots" / "ev3_paper.yaml"
    assert [p.message for p in caught.value.problems] == [
        f"no large motor on outC (the right wheel in {profile}): "
        "a lego-ev3-m-motor is plugged in there",
        f"no ultrasonic sensor on in2 (sensor 'left' in {profile}): "
        "a lego-ev3-touch is plugged in there",
        f"no ultrasonic sensor on in3 (sensor 'right' in {profile}): nothing is plugged in there",
    ]


def test_a_machine_without_devices_is_told_about_address(
    connect: Callable[..., Ev3Robot], brick: FakeBrick, mode: str
) -> None:
    for port in [*brick.motors, *brick.sensors]:
        brick.unplug(port)
    with pytest.raises(MazebotError) as caught:
        connect()
    hint = "no EV3 device here at all; to drive a brick from this machine, give its address"
    assert (hint in str(caught.value)) == (mode == "local")


def test_a_port_that_the_platform_lacks_is_named(
    connect: Callable[..., Ev3Robot], paper_robot: RobotProfile
) -> None:
    profile = replace(paper_robot, right_motor_port="outE")
    with pytest.raises(MazebotError, match=r"port outE \(the right wheel in .*\) does not exist"):
        connect(profile)


def test_ports_may_be_given_as_ev3dev2_addresses(
    connect: Callable[..., Ev3Robot], paper_robot: RobotProfile
) -> None:
    sensors = {"front": SensorMount("front", "ev3-ports:in1", 4, 0, 0)}
    profile = replace(paper_robot, left_motor_port="ev3-ports:outB", sensors=sensors)
    assert connect(profile).distance_cm("front") == 100.0


# -- motors


def test_wheel_speeds_go_to_the_right_motors_as_speed_sp_and_run_forever(
    connect: Callable[..., Ev3Robot], brick: FakeBrick
) -> None:
    robot = connect()
    robot.set_wheel_speeds(-120.4, 250.0)
    tick(robot)  # the kernel has taken what was written, while the robot slept
    left, right = brick.motors["outB"], brick.motors["outC"]
    assert (left.speed_sp, left.commands[-1]) == (-120, "run-forever")
    assert (right.speed_sp, right.commands[-1]) == (250, "run-forever")
    written = len(left.commands)
    robot.set_wheel_speeds(-120.2, 250.0)  # the same speed_sp: nothing to send
    tick(robot)
    assert len(left.commands) == written and left.running


def test_wheel_speeds_are_clamped_to_the_profile_and_the_motor(
    connect: Callable[..., Ev3Robot], brick: FakeBrick, paper_robot: RobotProfile
) -> None:
    fast = connect()
    fast.set_wheel_speeds(5000.0, -5000.0)
    tick(fast)
    brick.step()
    assert (brick.motors["outB"].speed_sp, brick.motors["outC"].speed_sp) == (1050, -1050)
    slow = connect(replace(paper_robot, max_wheel_speed_deg_s=600.0))
    slow.set_wheel_speeds(-700.0, 599.6)
    tick(slow)
    brick.step()
    assert (brick.motors["outB"].speed_sp, brick.motors["outC"].speed_sp) == (-600, 600)
    with pytest.raises(MazebotError, match="finite"):
        slow.set_wheel_speeds(float("nan"), 0.0)


def test_wheel_positions_are_tacho_degrees_from_the_start(
    connect: Callable[..., Ev3Robot], brick: FakeBrick
) -> None:
    brick.motors["outB"].position, brick.motors["outC"].position = 100.0, -30.0
    brick.step()
    robot = connect()
    brick.motors["outB"].position, brick.motors["outC"].position = 460.0, -750.0
    brick.step()  # the kernel's turn: then a tick's exchange reads it, in every mode
    tick(robot)
    assert robot.wheel_positions() == (360.0, -720.0)


def test_stop_brakes_both_motors(connect: Callable[..., Ev3Robot], brick: FakeBrick) -> None:
    robot = connect()
    robot.set_wheel_speeds(300.0, 300.0)
    tick(robot)
    brick.step()
    robot.stop()  # at once, not at the end of the tick
    for port in ("outB", "outC"):
        assert (brick.read(port, "command"), brick.read(port, "stop_action")) == ("stop", "brake")


# -- sensors


def test_distances_are_value0_in_tenths_of_a_cm(
    connect: Callable[..., Ev3Robot], brick: FakeBrick
) -> None:
    robot = connect()
    brick.sensors["in1"].cm, brick.sensors["in2"].cm = 12.3, 255.0  # 123 and 2550
    brick.step()  # the kernel's turn: then a tick's exchange reads it, in every mode
    tick(robot)
    assert (robot.distance_cm("front"), robot.distance_cm("left")) == (12.3, 255.0)
    with pytest.raises(MazebotError, match="unknown sensor 'back'"):
        robot.distance_cm("back")


def test_a_bad_reading_is_a_clear_error(connect: Callable[..., Ev3Robot], brick: FakeBrick) -> None:
    robot = connect()
    brick.sensors["in3"].cm = 300.0
    brick.step()  # the kernel's turn: then a tick's exchange reads it, in every mode
    tick(robot)
    with pytest.raises(MazebotError, match=r"sensor 'right' gave 300\.0 cm; a reading must be"):
        robot.distance_cm("right")


def test_an_unplugged_sensor_is_a_clear_error(
    connect: Callable[..., Ev3Robot], brick: FakeBrick
) -> None:
    robot = connect()
    brick.unplug("in2")
    with pytest.raises(MazebotError, match=r"reading sensor 'left' on in2: .* no longer connected"):
        tick(robot)


# -- time


def test_the_clock_starts_with_the_run_and_advance_sleeps_to_the_deadline(
    connect: Callable[..., Ev3Robot], virtual_time: VirtualTime
) -> None:
    first = connect()
    assert first.now() == 0.0
    virtual_time.now_s += 3.0  # time passes without the robot sleeping: a run's work
    second = connect()
    assert (first.now(), second.now()) == (3.0, 0.0)
    virtual_time.now_s += 0.0625  # a tick's work
    second.advance(0.25)
    assert virtual_time.sleeps == [0.1875] and second.now() == 0.25  # to the deadline
    second.advance(0.15)  # late: returns at once
    assert virtual_time.sleeps == [0.1875]


# -- whole runs: every ending stops the motors


def corner(brick: FakeBrick) -> dict[str, float]:
    """A wall 14 cm ahead, open to the left; once turned left 10 degrees, out of the maze."""
    k = Kinematics(5.6, 12.0)  # robots/ev3_paper.yaml
    left, right = brick.motors["outB"].position, brick.motors["outC"].position
    if k.heading_change_deg(left, right) > 9.5:
        return {"in1": 255.0, "in2": 255.0, "in3": 255.0}
    return {"in1": max(14.0 - k.travelled_cm(left, right), 3.0), "in2": 40.0, "in3": 20.0}


def braked(brick: FakeBrick) -> bool:
    return all(m.commands[-1] == "stop" and m.stop_action == "brake" for m in brick.motors.values())


def test_the_paper_tree_escapes_and_the_motors_stop(
    connect: Callable[..., Ev3Robot], brick: FakeBrick, make_tree: Any, run_tree: Any
) -> None:
    brick.world = corner
    robot = Stepped(connect(), brick)
    outcome = run_tree(make_tree(HILL_CLIMB, **FAST), robot, tick_s=0.02, time_limit_s=5.0)
    assert (outcome.outcome, outcome.turns) == ("escaped", 1)
    assert "run-forever" in brick.motors["outB"].commands and braked(brick)
    assert brick.motors["outB"].position < brick.motors["outC"].position  # it turned left


@pytest.mark.parametrize("ending", ["timeout", "SIGTERM", "error"])
def test_every_other_ending_stops_the_motors_too(
    ending: str, connect: Callable[..., Ev3Robot], brick: FakeBrick, make_tree: Any, run_tree: Any
) -> None:
    robot = Stepped(connect(), brick)  # a long corridor: DriveUntil drives on
    if ending == "SIGTERM":
        robot.hooks[20] = lambda: signal.raise_signal(signal.SIGTERM)
    if ending == "error":
        robot.hooks[20] = lambda: setattr(brick.sensors["in1"], "cm", 300.0)
    tree = make_tree(HILL_CLIMB, **FAST)
    if ending == "error":
        with pytest.raises(MazebotError, match=r"sensor 'front' gave 300\.0 cm"):
            run_tree(tree, robot, tick_s=0.02)
    else:
        limit_s = 0.15 if ending == "timeout" else 5.0
        outcome = run_tree(tree, robot, tick_s=0.02, time_limit_s=limit_s)
        assert outcome.outcome == {"timeout": "timeout", "SIGTERM": "interrupted"}[ending]
    # the runner's stop goes at once; the halted tree's zero speeds are what the motors do
    assert brick.motors["outB"].commands[-2:] == ["run-forever", "stop"]
    assert braked(brick)


def test_the_modules_are_found_here_on_the_brick() -> None:
    import ev3dev2.motor

    assert Ev3dev2Modules.local().motor is ev3dev2.motor
