"""The emulated brick (mazebot.backends.sim.brick): the simulator plays an EV3's kernel.

The real python-ev3dev2 reads and writes the sysfs the brick lays out; `SimBrick.step`
takes what it wrote and moves the simulated robot. In-process the tests give the brick its
time; as a process it keeps real time, and the tests wait for what it prints and logs.
"""

from __future__ import annotations

import json
import os
import selectors
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import replace
from pathlib import Path
from typing import Any

import ev3dev2
import pytest
from ev3dev2.motor import LargeMotor
from ev3dev2.power import PowerSupply
from ev3dev2.sensor.lego import UltrasonicSensor
from mazebot.backends.sim.backend import SimRobot
from mazebot.backends.sim.brick import SimBrick, main, true_profile
from test_referee_verdicts import box
from test_sim_referee import EXIT_MAZE

from mazebot.kinematics import Kinematics
from mazebot.maze import Maze, Pose, parse_maze
from mazebot.profile import RobotProfile

"""Two cells east of the start, an exit: driving straight escapes (as in test_sim_referee)."""

# How long to wait for a process to say something: far above any start-up or run, however
# busy the machine, so that only a broken brick fails it.
DEADLINE_S = 120.0


def open_field() -> Maze:
    """A 240 cm square box, the robot in the middle facing east: nothing near."""
    return replace(box(8, 8), start=Pose(120, 120, 0))


@pytest.fixture
def root(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Where this test's ev3dev2 looks for devices (instead of /sys/class)."""
    root = tmp_path / "class"
    monkeypatch.setattr(ev3dev2.Device, "DEVICE_ROOT_PATH", str(root))
    return root


@pytest.fixture
def brick(root: Path, paper_robot: RobotProfile) -> SimBrick:
    return SimBrick(root, open_field(), paper_robot)


def motors() -> tuple[LargeMotor, LargeMotor]:
    return LargeMotor("outB"), LargeMotor("outC")


def run(brick: SimBrick, from_s: float, to_s: float, tick_s: float = 0.02) -> float:
    """The brick's steps from `from_s` to `to_s` (its own clock); returns `to_s`."""
    for n in range(1, round((to_s - from_s) / tick_s) + 1):
        brick.step(from_s + n * tick_s)
    return to_s


# -- devices


def test_ev3dev2_finds_every_device_by_its_port(
    brick: SimBrick, root: Path, paper_robot: RobotProfile
) -> None:
    left, right = motors()
    assert (left.address, right.address) == ("ev3-ports:outB", "ev3-ports:outC")
    assert (left.driver_name, left.count_per_rot, left.max_speed) == ("lego-ev3-l-motor", 360, 1050)
    assert "run-forever" in left.commands and set(left.stop_actions) == {"coast", "brake", "hold"}
    listed = [(root / "tacho-motor" / d / "address").read_text() for d in ("motor0", "motor1")]
    assert listed == ["ev3-ports:outC", "ev3-ports:outB"]  # not in the order of their ports
    for mount in paper_robot.sensors.values():
        sensor = UltrasonicSensor(mount.port)
        assert (sensor.address, sensor.driver_name) == (f"ev3-ports:{mount.port}", "lego-ev3-us")
        assert (sensor.decimals, sensor.units) == (1, "cm")
    assert (root / "lego-sensor" / "sensor0" / "address").read_text() == "ev3-ports:in3"
    battery = PowerSupply()
    assert (battery.measured_volts, battery.technology, battery.type) == (7.8, "Unknown", "Battery")
    assert battery.measured_amps > 0


# -- motors


def test_run_forever_drives_forward_and_the_tachos_count_speed_times_time(
    brick: SimBrick, paper_robot: RobotProfile
) -> None:
    left, right = motors()
    x0, y0, _ = brick.pose()
    left.run_forever(speed_sp=360)
    right.run_forever(speed_sp=360)
    t = run(brick, 100.0, 101.0)
    assert left.state == ["running"] and right.is_running
    at_1s = (left.position, right.position)
    run(brick, t, 102.0)
    assert left.position - at_1s[0] == pytest.approx(360, abs=2)  # 360 counts/s for 1 s
    assert right.position - at_1s[1] == pytest.approx(360, abs=2)
    assert (left.position, right.position) == tuple(round(p) for p in brick.robot.wheel_positions())
    x, y, heading = brick.pose()
    travelled = Kinematics.of(paper_robot).travelled_cm(left.position, right.position)
    assert x - x0 == pytest.approx(travelled, abs=0.5) and travelled > 30
    assert y == pytest.approx(y0, abs=0.5) and heading == pytest.approx(0, abs=1)


def test_a_stop_brakes_the_wheels_and_is_the_last_command(brick: SimBrick) -> None:
    left, right = motors()
    left.run_forever(speed_sp=400)
    right.run_forever(speed_sp=400)
    t = run(brick, 0.0, 1.0)
    left.stop(stop_action="brake")
    right.stop(stop_action="hold")  # written over "coast": the kernel reads "hold"
    t = run(brick, t, 1.5)
    assert (left.state, right.state) == ([], [])
    last = brick.last_commands()
    assert last["outB"] is not None and last["outC"] is not None
    assert (last["outB"].command, last["outB"].stop_action) == ("stop", "brake")
    assert (last["outC"].command, last["outC"].stop_action) == ("stop", "hold")
    assert last["outB"].t == pytest.approx(1.0, abs=0.03)
    settled, pose = (left.position, right.position), brick.pose()
    run(brick, t, 3.0)
    assert (left.position, right.position) == settled
    assert brick.pose() == pytest.approx(pose, abs=0.01)
    assert brick.command_count == 4


def test_a_wider_true_track_turns_the_body_less_than_the_profile_predicts(
    root: Path, paper_robot: RobotProfile
) -> None:
    truth = true_profile(paper_robot, wheel=1.03, track=1.08)
    brick = SimBrick(root, open_field(), truth)
    left, right = motors()
    left.run_forever(speed_sp=-150)
    right.run_forever(speed_sp=150)
    t = run(brick, 0.0, 2.0)
    left.stop(stop_action="brake")
    right.stop(stop_action="brake")
    run(brick, t, 3.0)
    believed = Kinematics.of(paper_robot).heading_change_deg(left.position, right.position)
    turned = brick.pose()[2]  # from heading 0
    assert 90 < turned < believed
    assert turned / believed == pytest.approx(1.03 / 1.08, rel=0.004)


# -- sensors


def test_distances_are_the_simulators_readings(brick: SimBrick, paper_robot: RobotProfile) -> None:
    sensors = {name: UltrasonicSensor(m.port) for name, m in paper_robot.sensors.items()}
    left, right = motors()
    left.run_forever(speed_sp=300)
    right.run_forever(speed_sp=300)
    t = 0.0
    seen = set()
    for _ in range(5):
        t = run(brick, t, t + 0.5)
        for name, sensor in sensors.items():
            cm = brick.robot.distance_cm(name)
            assert sensor.distance_centimeters == pytest.approx(cm, abs=0.05)
            seen.add(cm)
    assert len(seen) > 5 and max(seen) < 255  # they change as the robot drives on


def test_value0_is_0_in_another_mode_and_a_shorter_mode_is_read_whole(
    brick: SimBrick, root: Path
) -> None:
    front = UltrasonicSensor("in1")
    front.mode = "US-SI-CM"  # written over US-DIST-CM without truncating: US-SI-CMCM
    brick.step(0.0)
    assert front.mode == "US-SI-CM" and front.value(0) == 0
    front.mode = "US-DIST-CM"
    brick.step(0.0)
    assert front.distance_centimeters == pytest.approx(brick.robot.distance_cm("front"), abs=0.05)
    assert front.distance_centimeters > 50


def test_an_unplugged_sensor_is_skipped(brick: SimBrick) -> None:
    front = UltrasonicSensor("in1")
    shutil.rmtree(brick.layout.sensors["left"])
    left, right = motors()
    left.run_forever(speed_sp=500)
    right.run_forever(speed_sp=500)
    before = front.distance_centimeters
    run(brick, 0.0, 1.0)
    assert front.distance_centimeters == pytest.approx(brick.robot.distance_cm("front"), abs=0.05)
    assert front.distance_centimeters < before - 10  # still read while the robot drives on
    assert left.position > 400


# -- time


def test_the_sim_clock_starts_at_the_first_run_command(brick: SimBrick) -> None:
    left, right = motors()
    pose = brick.pose()
    brick.step(50.0)
    left.stop(stop_action="brake")  # a stop is no start
    brick.step(60.0)
    assert (brick.now(), brick.origin_s, brick.pose()) == (0.0, None, pose)
    left.run_forever(speed_sp=200)
    right.run_forever(speed_sp=200)
    brick.step(70.0)
    assert (brick.now(), brick.origin_s) == (0.0, 70.0)
    brick.step(71.5)
    assert brick.now() == pytest.approx(1.5)
    left.stop()
    brick.step(72.0)
    times = [(c.command, c.t) for c in brick.commands["outB"]]
    assert times == [("stop", 0.0), ("run-forever", 0.0), ("stop", pytest.approx(2.0))]


# -- the process


def start(args: list[str], **kwargs: Any) -> subprocess.Popen[bytes]:
    command = [sys.executable, "-m", "mazebot.backends.sim.brick", *args]
    return subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, **kwargs)


def first_line(process: subprocess.Popen[bytes]) -> str:
    """The first line the process prints, waited for up to DEADLINE_S."""
    assert process.stdout is not None
    text = b""
    with selectors.DefaultSelector() as selector:
        selector.register(process.stdout, selectors.EVENT_READ)
        deadline = time.monotonic() + DEADLINE_S
        while b"\n" not in text and time.monotonic() < deadline:
            if selector.select(deadline - time.monotonic()):
                chunk = os.read(process.stdout.fileno(), 4096)
                assert chunk, process.stderr.read().decode() if process.stderr else ""
                text += chunk
    return text.decode().partition("\n")[0]


def log_lines(log: Path, until: Callable[[list[dict[str, Any]]], bool]) -> list[dict[str, Any]]:
    """The log's JSON lines once `until` says they are all there, waited for up to
    DEADLINE_S."""
    deadline = time.monotonic() + DEADLINE_S
    while time.monotonic() < deadline:
        text = log.read_text() if log.exists() else ""
        lines = [json.loads(line) for line in text.splitlines(keepends=True) if line.endswith("\n")]
        if until(lines):
            return lines
        time.sleep(0.02)
    raise AssertionError(f"the log {log} is not there yet: {text}")


def judged(lines: list[dict[str, Any]]) -> bool:
    return any("verdict" in line for line in lines)


def commanded(n: int) -> Callable[[list[dict[str, Any]]], bool]:
    return lambda lines: len([line for line in lines if "command" in line]) >= n


@pytest.fixture
def exit_maze(tmp_path: Path) -> Path:
    path = tmp_path / "exit.yaml"
    path.write_text(EXIT_MAZE, encoding="utf-8")
    return path


@pytest.fixture
def process(
    tmp_path: Path, root: Path, exit_maze: Path
) -> Iterator[tuple[subprocess.Popen[bytes], Path]]:
    log = tmp_path / "brick.jsonl"
    args = ["--root", str(root), "--maze", str(exit_maze), "--log", str(log), "--seed", "3"]
    brick = start([*args, "--true-scale", "wheel=1.03", "--true-scale", "track=1.08"])
    try:
        yield brick, log
    finally:
        if brick.poll() is None:
            brick.kill()
        brick.wait(60)


def test_as_a_process_it_serves_a_run_to_the_verdict_and_ends_on_sigterm(
    process: tuple[subprocess.Popen[bytes], Path], root: Path, exit_maze: Path, paper_robot: Any
) -> None:
    brick, log = process
    assert first_line(brick) == f"emulated brick at {root}"
    left, right = motors()
    left.speed_sp = right.speed_sp = 500
    left.run_forever()
    right.run_forever()
    lines = log_lines(log, judged)
    (verdict,) = [line["verdict"] for line in lines if "verdict" in line]
    assert (verdict["outcome"], verdict["turn"]) == ("escaped", 0)
    truth = true_profile(paper_robot, wheel=1.03, track=1.08)
    alone = SimRobot(truth, parse_maze(EXIT_MAZE, "exit.yaml"), seed=3)  # the `sim` backend's
    alone.set_wheel_speeds(500, 500)
    while alone.verdict() is None:
        alone.advance(alone.now() + 0.05)
    assert verdict["time_s"] >= alone.now() - 1e-9  # the sim clock began with the commands
    commands = [line for line in lines if "command" in line]
    assert {(c["port"], c["command"], c["speed_sp"]) for c in commands} == {
        ("outB", "run-forever", 500),
        ("outC", "run-forever", 500),
    }
    left.stop(stop_action="brake")
    right.stop(stop_action="brake")
    log_lines(log, commanded(4))  # the brick has taken both stops
    brick.send_signal(signal.SIGTERM)
    assert brick.wait(DEADLINE_S) == 0
    end = json.loads(log.read_text().splitlines()[-1])["end"]
    assert end["pose"]["x_cm"] > 60 and end["commands"] == 4
    assert {port: (c["command"], c["stop_action"]) for port, c in end["last"].items()} == {
        "outB": ("stop", "brake"),
        "outC": ("stop", "brake"),
    }


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--maze", "nowhere.yaml"], "nowhere.yaml"),
        (["--true-scale", "whel=1.03"], "expected wheel=FACTOR or track=FACTOR"),
        (["--true-scale", "whel=1.03"], "did you mean 'wheel'"),
        (["--true-scale", "track=wide"], "expected a number, got 'wide'"),
        (["--true-scale", "track=3"], "a factor must be from 0.5 to 2"),
        (["--preset", "sloppy"], "unknown preset 'sloppy'"),
        (["--robot", "nobody.yaml"], "nobody.yaml"),
        (["--cell-cm", "-3"], "cell_cm"),
    ],
)
def test_bad_input_is_a_clear_error_with_status_2(
    flags: list[str],
    message: str,
    tmp_path: Path,
    exit_maze: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    root = tmp_path / "class"
    assert main(["--root", str(root), "--maze", str(exit_maze), *flags]) == 2
    err = capsys.readouterr().err
    assert err.startswith("python -m mazebot.backends.sim.brick: error: ") and message in err
    assert "Traceback" not in err and not (root.exists() and any(root.iterdir()))


def test_a_missing_flag_is_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exited:
        main(["--root", "somewhere"])
    assert exited.value.code == 2 and "--maze" in capsys.readouterr().err
