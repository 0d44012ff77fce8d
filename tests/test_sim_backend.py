"""SimRobot as a backend: the Robot interface, the entry point, presets, determinism."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from mazebot.backends.sim import DEFAULT_MAZE, SimBackend, SimRobot

from mazebot.errors import MazebotError
from mazebot.maze import load_maze
from mazebot.profile import load_profile
from mazebot.robot import BackendOptions, Robot

ROOT = Path(__file__).resolve().parents[1]
PROFILE = load_profile(ROOT / "robots" / "ev3_paper.yaml")

# Drives around the paper maze for 20 s, reacting to its sensors (so a different reading
# takes a different path), with misreads and slipping turns; prints every tick's readings
# and pose exactly.
DRIVE = textwrap.dedent(
    """
    import sys
    from mazebot.backends.sim import SimBackend
    from mazebot.profile import load_profile
    from mazebot.robot import BackendOptions

    profile = load_profile("robots/ev3_paper.yaml")
    robot = SimBackend(BackendOptions(profile, seed=int(sys.argv[1]), preset="paper"))
    turning = False
    for tick in range(1, 401):
        front, left, right = (robot.distance_cm(s) for s in ("front", "left", "right"))
        if not turning and front < 15:
            turning = True
            robot.set_wheel_speeds(*((-150, 150) if left > right else (150, -150)))
        elif turning and front > 40:
            turning = False
        if not turning:
            robot.set_wheel_speeds(300, 300)
        robot.advance(tick * 0.05)
        print(repr((front, left, right, robot.pose(), robot.wheel_positions())))
    print(repr(robot.verdict()))
    """
)


def drive(seed: int) -> str:
    result = subprocess.run(
        [sys.executable, "-c", DRIVE, str(seed)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
        timeout=60,
    )
    return result.stdout


def test_the_same_seed_gives_the_same_run_in_a_fresh_process() -> None:
    first, again, other = drive(7), drive(7), drive(8)
    assert len(first.splitlines()) == 401
    assert first == again
    assert first != other
    poses = [line.split("(", 2)[2] for line in first.splitlines()[:-1]]
    assert len(set(poses)) > 100  # it did drive around


def test_how_advance_is_chunked_does_not_change_the_run() -> None:
    maze = load_maze(DEFAULT_MAZE)
    one, many = SimRobot(PROFILE, maze, seed=3), SimRobot(PROFILE, maze, seed=3)
    for robot in (one, many):
        robot.set_wheel_speeds(300, 280)
    one.advance(2.0)
    for i in range(1, 41):
        many.advance(i * 0.05)
    assert one.pose() == many.pose()
    assert one.distance_cm("left") == many.distance_cm("left")


def test_the_backend_entry_point_builds_a_robot_at_the_maze_start() -> None:
    robot = SimBackend(BackendOptions(PROFILE))
    assert isinstance(robot, Robot)
    start = load_maze(DEFAULT_MAZE).start
    assert robot.pose() == pytest.approx((start.x_cm, start.y_cm, start.heading_deg))
    assert robot.sensor_names == ("front", "left", "right")
    assert robot.now() == 0.0
    assert robot.wheel_positions() == (0.0, 0.0)
    assert robot.verdict() is None


def test_the_backend_reads_the_maze_file_of_the_options(tmp_path: Path) -> None:
    maze = tmp_path / "corridor.yaml"
    maze.write_text(
        "cell_cm: 30\ngoal: exit\nmap: |\n  o---o---o\n  | S      \n  o---o---o\n",
        encoding="utf-8",
    )
    robot = SimBackend(BackendOptions(PROFILE, maze=str(maze)))
    assert robot.pose() == pytest.approx((15.0, 15.0, 0.0))
    assert robot.maze.width_cm == 60


def test_a_preset_changes_the_models() -> None:
    maze = load_maze(DEFAULT_MAZE)
    paper = SimRobot(PROFILE, maze, preset="paper")
    plain = SimRobot(PROFILE, maze)
    assert paper.profile.ultrasonic_model.misread_probability > 0
    assert paper.profile.motor_model.turn_slip_probability > 0
    assert plain.profile.ultrasonic_model.misread_probability == 0
    assert plain.profile.motor_model.turn_slip_probability == 0
    with pytest.raises(MazebotError, match="did you mean 'paper'"):
        SimRobot(PROFILE, maze, preset="papr")


def test_stop_brings_the_wheels_to_rest() -> None:
    robot = SimRobot(PROFILE, load_maze(DEFAULT_MAZE))
    robot.set_wheel_speeds(400, 400)
    robot.advance(0.5)
    robot.stop()
    robot.advance(1.0)
    before = robot.wheel_positions()
    robot.advance(2.0)
    assert robot.wheel_positions() == before


def test_bad_wheel_speeds_are_a_clear_error() -> None:
    robot = SimRobot(PROFILE, load_maze(DEFAULT_MAZE))
    with pytest.raises(MazebotError, match="wheel speeds"):
        robot.set_wheel_speeds(float("nan"), 0.0)
